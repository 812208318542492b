#include "xd/planners/inspection_flight.h"

#include <math.h>
#include <string.h>

#include "numeric.h"
#include "xd/rtcore/check.h"
#include "xd/planners/denoiser_layout.h"

namespace xd::planners {
namespace {

constexpr uint32_t kPositionDim = 3;

float distance3(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return sqrtf(dx * dx + dy * dy + dz * dz);
}

// Whether `vertex` is in group g (members ascending within a group: mission file rule).
bool in_group(const VertexGroups& groups, uint32_t g, uint32_t vertex) {
  uint32_t lo = groups.offsets[g], hi = groups.offsets[g + 1];
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo) / 2;
    if (groups.members[mid] < vertex) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo < groups.offsets[g + 1] && groups.members[lo] == vertex;
}

uint32_t window_capacity(const FlightLimits& limits) {
  return InspectionFlight::horizon_env_steps(limits.max_window_segments) /
             limits.min_waypoint_interval_env_steps +
         2;
}

}  // namespace

uint32_t InspectionFlight::horizon_env_steps(uint32_t segments) {
  return (segments - 1) * denoiser::kStrideEnvSteps + denoiser::kSegmentEnvSteps -
         denoiser::kKnotStrideEnvSteps;
}

size_t InspectionFlight::arena_bytes(const FlightLimits& limits) {
  const size_t points = 1 + 2 * size_t{limits.max_walk_vertices};
  return (points + window_capacity(limits)) * sizeof(Waypoint) + points * sizeof(float) + limits.max_groups +
         4 * 16;
}

Status InspectionFlight::configure(const FlightLimits& limits, Arena& arena) {
  if (limits.max_walk_vertices < 2 || limits.max_groups == 0 || limits.max_window_segments == 0 ||
      limits.min_waypoint_interval_env_steps == 0) {
    return Status::kInvalidArgument;
  }
  const size_t points = 1 + 2 * size_t{limits.max_walk_vertices};
  XD_RETURN_IF_ERROR(arena.persistent_array(points, &points_));
  XD_RETURN_IF_ERROR(arena.persistent_array(points, &along_m_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_groups, &covered_));
  XD_RETURN_IF_ERROR(arena.persistent_array(window_capacity(limits), &window_));
  limits_ = limits;
  count_ = dwells_ = 0;
  configured_ = true;
  return Status::kOk;
}

bool InspectionFlight::push(const Waypoint& w) {
  if (count_ >= points_.size()) return false;
  points_[count_++] = w;
  return true;
}

Status InspectionFlight::schedule(const GraphView& graph, const VertexGroups& groups, const TourResult& tour,
                                  const float* start_xyz, const FlightParams& p) {
  if (!configured_) return Status::kNotConfigured;
  count_ = dwells_ = 0;
  if (start_xyz == nullptr || graph.state_dim != kFlightStateDim || tour.walk.empty() ||
      tour.cumulative_cost.size() != tour.walk.size() || !(p.pace_env_steps_per_tdr > 0.0f) ||
      !(p.env_step_s > 0.0f) || !(p.lead_in_speed_mps > 0.0f) || p.window_segments == 0 ||
      p.window_segments > limits_.max_window_segments || p.execute_env_steps == 0 ||
      p.waypoint_interval_env_steps < limits_.min_waypoint_interval_env_steps ||
      groups.offsets.size() != size_t{groups.group_count} + 1) {
    return Status::kInvalidArgument;
  }
  for (uint32_t d = 0; d < kPositionDim; ++d) {
    if (!detail::is_finite(start_xyz[d])) return Status::kInvalidArgument;
  }
  for (uint32_t v : tour.walk) {
    if (v >= graph.vertex_count) return Status::kInvalidArgument;
  }
  if (tour.walk.size() > limits_.max_walk_vertices || groups.group_count > limits_.max_groups) {
    return Status::kCapacityExceeded;
  }
  params_ = p;
  Waypoint first{};
  memcpy(first.state, start_xyz, sizeof(float) * kPositionDim);
  push(first);
  const float lead_in =
      distance3(start_xyz, graph.state(tour.walk[0])) / (p.lead_in_speed_mps * p.env_step_s);
  memset(covered_.data(), 0, groups.group_count);
  float dwell_total = 0.0f;
  for (size_t i = 0; i < tour.walk.size(); ++i) {
    const uint32_t v = tour.walk[i];
    Waypoint w{};
    memcpy(w.state, graph.state(v), sizeof(float) * kFlightStateDim);
    w.time_tdr = tour.cumulative_cost[i];
    w.time_env_steps = lead_in + dwell_total + tour.cumulative_cost[i] * p.pace_env_steps_per_tdr;
    if (w.time_env_steps > points_[count_ - 1].time_env_steps) push(w);  // skip zero-cost repeats
    bool first_cover = false;
    for (uint32_t g = 0; g < groups.group_count; ++g) {
      if (covered_[g] != 0 || !in_group(groups, g, v)) continue;
      first_cover = true;
      covered_[g] = 1;
    }
    if (first_cover && p.dwell_env_steps > 0) {
      dwell_total += static_cast<float>(p.dwell_env_steps);
      w.time_env_steps += static_cast<float>(p.dwell_env_steps);
      push(w);
      ++dwells_;
    }
  }
  // Velocities: central differences of the timed positions (one-sided at the ends).
  for (uint32_t i = 0; i < count_; ++i) {
    const Waypoint& a = points_[i > 0 ? i - 1 : 0];
    const Waypoint& b = points_[i + 1 < count_ ? i + 1 : i];
    const float span_s = (b.time_env_steps - a.time_env_steps) * p.env_step_s;
    for (uint32_t d = 0; d < kPositionDim; ++d) {
      points_[i].state[kPositionDim + d] = span_s > 0.0f ? (b.state[d] - a.state[d]) / span_s : 0.0f;
    }
  }
  for (uint32_t d = kPositionDim; d < kFlightStateDim; ++d) points_[count_ - 1].state[d] = 0.0f;  // at rest
  along_m_[0] = 0.0f;
  for (uint32_t i = 1; i < count_; ++i) {
    along_m_[i] = along_m_[i - 1] + distance3(points_[i - 1].state, points_[i].state);
  }
  return Status::kOk;
}

void InspectionFlight::state_at(float t, float* out) const {
  XD_CHECK(count_ > 0);
  if (t <= points_[0].time_env_steps) {
    memcpy(out, points_[0].state, sizeof(float) * kFlightStateDim);
    return;
  }
  for (uint32_t i = 1; i < count_; ++i) {
    if (t <= points_[i].time_env_steps) {
      const float t0 = points_[i - 1].time_env_steps, t1 = points_[i].time_env_steps;
      const float u = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0f;
      for (uint32_t d = 0; d < kFlightStateDim; ++d) {
        out[d] = points_[i - 1].state[d] + u * (points_[i].state[d] - points_[i - 1].state[d]);
      }
      return;
    }
  }
  memcpy(out, points_[count_ - 1].state, sizeof(float) * kFlightStateDim);
}

bool InspectionFlight::reaches_dwells(float t0, const float* knots, uint32_t count, size_t stride,
                                      float reach_m) const {
  if (knots == nullptr || count == 0) return true;
  const float t_end = t0 + static_cast<float>(count);
  for (uint32_t i = 1; i < count_; ++i) {
    const Waypoint& w = points_[i];
    if (!(w.time_env_steps > t0 && w.time_env_steps <= t_end)) continue;
    const float* before = points_[i - 1].state;
    if (w.state[0] != before[0] || w.state[1] != before[1] || w.state[2] != before[2]) continue;  // not a dwell
    bool reached = false;
    for (uint32_t k = 0; k < count && !reached; ++k)
      reached = distance3(knots + k * stride, w.state) <= reach_m;
    if (!reached) return false;
  }
  return true;
}

float InspectionFlight::remaining_m(float t) const {
  if (count_ == 0) return 0.0f;
  const float total = along_m_[count_ - 1];
  for (uint32_t i = 1; i < count_; ++i) {
    if (t <= points_[i].time_env_steps) {
      const float t0 = points_[i - 1].time_env_steps, t1 = points_[i].time_env_steps;
      const float u = t <= t0 ? 0.0f : (t1 > t0 ? (t - t0) / (t1 - t0) : 1.0f);
      return total - (along_m_[i - 1] + u * (along_m_[i] - along_m_[i - 1]));
    }
  }
  return 0.0f;
}

Status InspectionFlight::window(float t0, const float* here, PlanRequest* request, FlightWindow* out) {
  if (count_ == 0) return Status::kNotConfigured;
  if (here == nullptr || request == nullptr || out == nullptr || !detail::is_finite(t0)) {
    return Status::kInvalidArgument;
  }
  for (uint32_t d = 0; d < kFlightStateDim; ++d) {
    if (!detail::is_finite(here[d])) return Status::kInvalidArgument;
  }
  const float end = end_env_steps();
  const float horizon = static_cast<float>(horizon_env_steps(params_.window_segments));
  const bool last = t0 + horizon >= end;
  const float t_end = last ? end : t0 + horizon;
  const float interval = static_cast<float>(params_.waypoint_interval_env_steps);
  uint32_t n = 0;
  Waypoint now{};
  memcpy(now.state, here, sizeof(float) * kFlightStateDim);
  window_[n++] = now;
  // Dense guidance: each knot's window sees its own stretch of tour, so the plan follows the
  // tour's corners instead of averaging them.
  for (float t = interval; t < t_end - t0; t += interval) {
    if (n + 1 >= window_.size()) return Status::kCapacityExceeded;
    Waypoint w{};
    state_at(t0 + t, w.state);
    w.time_env_steps = t;
    window_[n++] = w;
  }
  Waypoint goal{};
  state_at(t_end, goal.state);
  goal.time_env_steps = t_end - t0;
  window_[n++] = goal;
  memcpy(request->start, here, sizeof(float) * kFlightStateDim);
  memcpy(request->goal, goal.state, sizeof(float) * kFlightStateDim);
  request->segments = last ? 0 : params_.window_segments;
  out->waypoints = Span<const Waypoint>(window_.data(), n);
  out->last = last;
  out->end_env_steps = t_end;
  return Status::kOk;
}

Status ViewpointCoverage::configure(uint32_t max_groups, Arena& arena) {
  if (max_groups == 0) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(arena.persistent_array(max_groups, &seen_));
  groups_ = VertexGroups{};
  covered_count_ = 0;
  return Status::kOk;
}

Status ViewpointCoverage::reset(const GraphView& graph, const VertexGroups& groups, float radius_m) {
  if (!(radius_m > 0.0f) || graph.state_dim < kPositionDim) return Status::kInvalidArgument;
  if (groups.group_count > seen_.size()) return Status::kCapacityExceeded;
  graph_ = graph;
  groups_ = groups;
  radius_sq_ = radius_m * radius_m;
  memset(seen_.data(), 0, seen_.size());
  covered_count_ = 0;
  return Status::kOk;
}

uint32_t ViewpointCoverage::observe(const float* xyz) {
  uint32_t newly = 0;
  for (uint32_t g = 0; g < groups_.group_count; ++g) {
    if (seen_[g] != 0) continue;
    for (uint32_t k = groups_.offsets[g]; k < groups_.offsets[g + 1]; ++k) {
      const float* s = graph_.state(groups_.members[k]);
      const float dx = s[0] - xyz[0], dy = s[1] - xyz[1], dz = s[2] - xyz[2];
      if (dx * dx + dy * dy + dz * dz <= radius_sq_) {
        seen_[g] = 1;
        ++newly;
        break;
      }
    }
  }
  covered_count_ += newly;
  return newly;
}

}  // namespace xd::planners
