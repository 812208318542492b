#include "xd/planners/inspection_flight.h"

#include <math.h>
#include <string.h>

#include "numeric.h"
#include "xd/rtcore/check.h"
#include "xd/planners/denoiser_layout.h"

namespace xd::planners {
namespace {

constexpr uint32_t kPositionDim = 3;
constexpr float kMinSegmentM = 1e-4f;  // shorter: a hold (a dwell), not a segment to fly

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
  return (points + window_capacity(limits)) * sizeof(Waypoint) + 3 * points * sizeof(float) +
         limits.max_groups + 6 * 16;
}

Status InspectionFlight::configure(const FlightLimits& limits, Arena& arena) {
  if (limits.max_walk_vertices < 2 || limits.max_groups == 0 || limits.max_window_segments == 0 ||
      limits.min_waypoint_interval_env_steps == 0) {
    return Status::kInvalidArgument;
  }
  const size_t points = 1 + 2 * size_t{limits.max_walk_vertices};
  XD_RETURN_IF_ERROR(arena.persistent_array(points, &points_));
  XD_RETURN_IF_ERROR(arena.persistent_array(points, &along_m_));
  XD_RETURN_IF_ERROR(arena.persistent_array(points, &speed_mps_));
  XD_RETURN_IF_ERROR(arena.persistent_array(points, &peak_mps_));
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
      groups.offsets.size() != size_t{groups.group_count} + 1 || !(p.max_accel_mps2 >= 0.0f) ||
      !detail::is_finite(p.max_accel_mps2)) {
    return Status::kInvalidArgument;
  }
  if (p.max_accel_mps2 > 0.0f &&
      (!(p.corner_speed_change_mps > 0.0f) || !detail::is_finite(p.corner_speed_change_mps) ||
       !(p.max_speed_mps > 0.0f) || !detail::is_finite(p.max_speed_mps))) {
    return Status::kInvalidArgument;
  }
  for (uint32_t d = 0; d < kPositionDim; ++d) {
    if (!detail::is_finite(start_xyz[d])) return Status::kInvalidArgument;
  }
  for (uint32_t v : tour.walk) {
    if (v >= graph.vertex_count) return Status::kInvalidArgument;
  }
  // The times are built from these costs: a NaN or a step back in them would give a segment no
  // positive duration, and the speed profile a cruise speed of 0 to divide by.
  float previous_cost = 0.0f;
  for (float c : tour.cumulative_cost) {
    if (!detail::is_finite(c) || !(c >= previous_cost)) return Status::kInvalidArgument;
    previous_cost = c;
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
  along_m_[0] = 0.0f;
  for (uint32_t i = 1; i < count_; ++i) {
    along_m_[i] = along_m_[i - 1] + distance3(points_[i - 1].state, points_[i].state);
  }
  if (p.max_accel_mps2 > 0.0f) {
    shape_speeds();
    return Status::kOk;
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
  return Status::kOk;
}

void InspectionFlight::shape_speeds() {
  const float a = params_.max_accel_mps2;
  const float dt = params_.env_step_s;
  const auto length = [&](uint32_t i) { return along_m_[i] - along_m_[i - 1]; };
  // Nominal cruise per segment (its timed length over its timed duration), capped.
  peak_mps_[0] = 0.0f;
  for (uint32_t i = 1; i < count_; ++i) {
    const float span_s = (points_[i].time_env_steps - points_[i - 1].time_env_steps) * dt;
    peak_mps_[i] =
        length(i) > kMinSegmentM && span_s > 0.0f ? fminf(length(i) / span_s, params_.max_speed_mps) : 0.0f;
  }
  // Speed through each point: at rest at the ends and next to a hold (a dwell: a segment of no
  // length); no faster than either segment's cruise; and cut so that a corner turns the
  // velocity vector by at most corner_speed_change_mps.
  speed_mps_[0] = 0.0f;
  speed_mps_[count_ - 1] = 0.0f;
  for (uint32_t j = 1; j + 1 < count_; ++j) {
    const float in = length(j), out = length(j + 1);
    if (!(in > kMinSegmentM) || !(out > kMinSegmentM)) {
      speed_mps_[j] = 0.0f;
      continue;
    }
    float turn_sq = 0.0f;  // |dir_out - dir_in|^2
    for (uint32_t d = 0; d < kPositionDim; ++d) {
      const float diff = (points_[j + 1].state[d] - points_[j].state[d]) / out -
                         (points_[j].state[d] - points_[j - 1].state[d]) / in;
      turn_sq += diff * diff;
    }
    float c = fminf(peak_mps_[j], peak_mps_[j + 1]);
    if (turn_sq > 0.0f) c = fminf(c, params_.corner_speed_change_mps / sqrtf(turn_sq));
    speed_mps_[j] = c;
  }
  // Braking and acceleration within a_max along each segment: backward, then forward.
  for (uint32_t j = count_ - 1; j-- > 0;) {
    speed_mps_[j] =
        fminf(speed_mps_[j], sqrtf(speed_mps_[j + 1] * speed_mps_[j + 1] + 2.0f * a * length(j + 1)));
  }
  for (uint32_t j = 1; j < count_; ++j) {
    speed_mps_[j] = fminf(speed_mps_[j], sqrtf(speed_mps_[j - 1] * speed_mps_[j - 1] + 2.0f * a * length(j)));
  }
  // New times: a trapezoid per segment (a triangle when it is too short to reach its cruise);
  // a hold keeps its nominal duration.
  float t = points_[0].time_env_steps;
  float nominal_before = points_[0].time_env_steps;
  for (uint32_t i = 1; i < count_; ++i) {
    const float nominal = points_[i].time_env_steps - nominal_before;
    nominal_before = points_[i].time_env_steps;
    const float len = length(i);
    if (!(len > kMinSegmentM)) {
      peak_mps_[i] = 0.0f;
      t += nominal;
    } else {
      const float u = speed_mps_[i - 1], w = speed_mps_[i];
      const float reach = sqrtf(0.5f * (2.0f * a * len + u * u + w * w));
      const float peak = fmaxf(fmaxf(u, w), fminf(peak_mps_[i], reach));
      peak_mps_[i] = peak;
      const float d_up = (peak * peak - u * u) / (2.0f * a), d_down = (peak * peak - w * w) / (2.0f * a);
      const float cruise = fmaxf(0.0f, len - d_up - d_down);
      const float seconds = (peak - u) / a + (peak - w) / a + cruise / peak;
      t += seconds / dt;
    }
    points_[i].time_env_steps = t;
  }
  // Each point's velocity: its speed along the segment that arrives there (what state_at gives).
  for (uint32_t d = kPositionDim; d < kFlightStateDim; ++d) points_[0].state[d] = 0.0f;
  for (uint32_t i = 1; i < count_; ++i) {
    const float len = length(i);
    for (uint32_t d = 0; d < kPositionDim; ++d) {
      points_[i].state[kPositionDim + d] =
          len > kMinSegmentM ? speed_mps_[i] * (points_[i].state[d] - points_[i - 1].state[d]) / len : 0.0f;
    }
  }
}

void InspectionFlight::along_segment(uint32_t i, float t, float* s_m, float* speed_mps) const {
  const float len = along_m_[i] - along_m_[i - 1];
  const float t0 = points_[i - 1].time_env_steps, t1 = points_[i].time_env_steps;
  if (params_.max_accel_mps2 <= 0.0f) {  // nominal times, linear
    const float u = t <= t0 ? 0.0f : (t1 > t0 ? (t - t0) / (t1 - t0) : 1.0f);
    *s_m = u * len;
    *speed_mps = t1 > t0 ? len / ((t1 - t0) * params_.env_step_s) : 0.0f;
    return;
  }
  if (!(len > kMinSegmentM) || !(peak_mps_[i] > 0.0f)) {
    *s_m = 0.0f;
    *speed_mps = 0.0f;
    return;
  }
  const float a = params_.max_accel_mps2;
  const float u = speed_mps_[i - 1], w = speed_mps_[i], peak = peak_mps_[i];
  const float t_up = (peak - u) / a, d_up = (peak * peak - u * u) / (2.0f * a);
  const float d_down = (peak * peak - w * w) / (2.0f * a);
  const float t_cruise = fmaxf(0.0f, len - d_up - d_down) / peak;
  const float tau = fmaxf(0.0f, (t - t0) * params_.env_step_s);
  float s, v;
  if (tau < t_up) {
    s = u * tau + 0.5f * a * tau * tau;
    v = u + a * tau;
  } else if (tau < t_up + t_cruise) {
    s = d_up + peak * (tau - t_up);
    v = peak;
  } else {
    const float td = fminf(tau - t_up - t_cruise, (peak - w) / a);
    s = len - d_down + peak * td - 0.5f * a * td * td;
    v = peak - a * td;
  }
  *s_m = fminf(fmaxf(s, 0.0f), len);
  *speed_mps = fmaxf(v, 0.0f);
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
      if (params_.max_accel_mps2 <= 0.0f) {
        const float u = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0f;
        for (uint32_t d = 0; d < kFlightStateDim; ++d) {
          out[d] = points_[i - 1].state[d] + u * (points_[i].state[d] - points_[i - 1].state[d]);
        }
        return;
      }
      float s_m, speed_mps;
      along_segment(i, t, &s_m, &speed_mps);
      const float len = along_m_[i] - along_m_[i - 1];
      for (uint32_t d = 0; d < kPositionDim; ++d) {
        const float delta = points_[i].state[d] - points_[i - 1].state[d];
        out[d] = points_[i - 1].state[d] + (len > kMinSegmentM ? s_m / len : 0.0f) * delta;
        out[kPositionDim + d] = len > kMinSegmentM ? speed_mps * delta / len : 0.0f;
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
  if (t <= points_[0].time_env_steps) return total;
  for (uint32_t i = 1; i < count_; ++i) {
    if (t <= points_[i].time_env_steps) {
      float s_m, speed_mps;
      along_segment(i, t, &s_m, &speed_mps);
      return total - (along_m_[i - 1] + s_m);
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
