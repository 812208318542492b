#include "xd/planners/xdiffuser_planner.h"

#include "numeric.h"
#include <string.h>

#include <algorithm>

#include "xd/rtcore/det_math.h"

namespace xd::planners {
namespace {

constexpr float kMaxNormalisedMagnitude = 1.25f;  // 12.5 % of the data range beyond its edges
constexpr float kCoverageFactor = 2.0f;           // x the 99th percentile of vertex spacing
constexpr float kSecondsPerEnvStep = 0.1f;

using detail::euclidean_distance;
using detail::is_finite;

uint32_t max_plan_steps(const PackMeta& meta, uint32_t max_segments) {
  const uint32_t knots = CompositionalSampler::plan_knots(meta, max_segments);
  return (knots - 1) * meta.knot_stride_env_steps + 1;
}

}  // namespace

const char* method_name(Method method) {
  switch (method) {
    case Method::kXDiffuser: return "xdiffuser";
    case Method::kCompositionalDiffusion: return "cd";
    case Method::kGraphOnly: return "graph";
  }
  return "unknown";
}

const char* plan_outcome_name(PlanOutcome outcome) {
  switch (outcome) {
    case PlanOutcome::kExact: return "exact";
    case PlanOutcome::kApproximate: return "approximate";
    case PlanOutcome::kTimeout: return "timeout";
    case PlanOutcome::kUnreachable: return "unreachable";
    case PlanOutcome::kInvalidStart: return "invalid_start";
    case PlanOutcome::kInvalidGoal: return "invalid_goal";
  }
  return "unknown";
}

Status Planner::arena_bytes(ByteSpan pack_bytes, const PlannerConfig& config, size_t* bytes) {
  if (bytes == nullptr) return Status::kInvalidArgument;
  PlannerPack pack;
  XD_RETURN_IF_ERROR(pack.open(pack_bytes));
  const PackMeta& m = pack.meta();
  size_t tdr = 0, denoiser = 0;
  XD_RETURN_IF_ERROR(QuantizedMlp::arena_bytes(pack.tdr_network(), 2, &tdr, config.float_from_int8));
  const uint32_t batch =
      CompositionalSampler::denoiser_batch(config.max_segments, config.max_candidates, config.batch_segments);
  XD_RETURN_IF_ERROR(
      QuantizedMlp::arena_bytes(pack.denoiser_network(), batch, &denoiser, config.float_from_int8));
  const uint32_t v = pack.graph().vertex_count;
  const size_t steps = max_plan_steps(m, config.max_segments);
  const size_t own = sizeof(float) * (2 * size_t{m.tdr_dim} + (size_t{v} + 2) * m.state_dim +
                                      size_t{CompositionalSampler::plan_knots(m, config.max_segments)} * m.state_dim +
                                      steps * m.state_dim + steps + v) +
                     2 * sizeof(Waypoint) * config.max_waypoints + 16 * 16;
  *bytes = tdr + denoiser + RouteSearch::arena_bytes(v, config.max_link_k) +
           CompositionalSampler::arena_bytes(m, config.max_segments, config.max_candidates,
                                             config.batch_segments) +
           own;
  return Status::kOk;
}

Status Planner::configure(ByteSpan pack_bytes, Arena& arena, const PlannerConfig& config, const Clock* clock) {
  configured_ = false;
  if (config.max_segments == 0 || config.max_segments > kMaxSegments || config.max_candidates == 0 ||
      config.max_waypoints < 2 || config.max_link_k == 0) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(pack_.open(pack_bytes));
  const PackMeta& m = pack_.meta();
  if (config.required_env_prefix != nullptr &&
      strncmp(m.env, config.required_env_prefix, strlen(config.required_env_prefix)) != 0) {
    return Status::kInvalidArgument;
  }
  if (m.state_dim == 0 || m.state_dim > kMaxWaypointStateDim) return Status::kInvalidArgument;
  config_ = config;
  clock_ = clock;
  arena_ = &arena;
  XD_RETURN_IF_ERROR(tdr_.configure(pack_.tdr_network(), arena, 2, config.float_from_int8));
  XD_RETURN_IF_ERROR(denoiser_.configure(
      pack_.denoiser_network(), arena,
      CompositionalSampler::denoiser_batch(config.max_segments, config.max_candidates, config.batch_segments),
      config.float_from_int8));
  if (tdr_.input_dim() != m.state_dim || tdr_.output_dim() != m.tdr_dim || m.tdr_dim != pack_.graph().embed_dim) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(search_.configure(pack_.graph(), arena, config.max_link_k));
  XD_RETURN_IF_ERROR(sampler_.configure(pack_, &denoiser_, arena, config.max_segments, config.max_candidates,
                                        config.batch_segments));

  const GraphView& g = pack_.graph();
  max_steps_ = max_plan_steps(m, config.max_segments);
  XD_RETURN_IF_ERROR(arena.persistent_array(2 * size_t{m.tdr_dim}, &embeddings_));
  XD_RETURN_IF_ERROR(arena.persistent_array((size_t{g.vertex_count} + 2) * m.state_dim, &route_states_));
  XD_RETURN_IF_ERROR(
      arena.persistent_array(size_t{CompositionalSampler::plan_knots(m, config.max_segments)} * m.state_dim, &knots_));
  XD_RETURN_IF_ERROR(arena.persistent_array(size_t{max_steps_} * m.state_dim, &trajectory_));
  XD_RETURN_IF_ERROR(arena.persistent_array(max_steps_, &times_));
  XD_RETURN_IF_ERROR(arena.persistent_array(config.max_waypoints, &waypoint_storage_));
  XD_RETURN_IF_ERROR(arena.persistent_array(config.max_waypoints, &waypoint_norm_storage_));
  waypoints_.reset_storage(waypoint_storage_);

  // Coverage radius: how far from every graph vertex a valid state may lie. Derived from the
  // data alone: kCoverageFactor x the 99th percentile of the vertices' nearest-neighbour spacing.
  Span<float> spacing;
  const ScratchMark mark = arena.scratch_mark();
  XD_RETURN_IF_ERROR(arena.scratch_array(g.vertex_count, &spacing));
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    float nearest_sq = 3.0e38f;
    for (uint32_t j = 0; j < g.vertex_count; ++j) {
      if (j == i) continue;
      float d_sq = 0.0f;
      for (uint32_t d = 0; d < g.state_dim; ++d) {
        const float diff = g.state(i)[d] - g.state(j)[d];
        d_sq += diff * diff;
      }
      if (d_sq < nearest_sq) nearest_sq = d_sq;
    }
    spacing[i] = nearest_sq;
  }
  const uint32_t p99 = g.vertex_count > 1 ? (g.vertex_count - 1) * 99 / 100 : 0;
  std::nth_element(spacing.begin(), spacing.begin() + p99, spacing.end());
  coverage_radius_ =
      g.vertex_count > 1 ? kCoverageFactor * static_cast<float>(det_sqrt(spacing[p99])) : 3.0e38f;
  arena.release_scratch(mark);

  arena.seal();
  configured_ = true;
  return Status::kOk;
}

PlanOutcome Planner::check_state(const float* state, bool is_start) const {
  const PlanOutcome invalid = is_start ? PlanOutcome::kInvalidStart : PlanOutcome::kInvalidGoal;
  const PackMeta& m = pack_.meta();
  float normalized[kMaxStateDim];
  for (uint32_t d = 0; d < m.state_dim; ++d) {
    if (!is_finite(state[d])) return invalid;
  }
  pack_.normalize(state, normalized);
  for (uint32_t d = 0; d < m.state_dim; ++d) {
    if (!(normalized[d] >= -kMaxNormalisedMagnitude && normalized[d] <= kMaxNormalisedMagnitude)) return invalid;
  }
  const GraphView& g = pack_.graph();
  float nearest = 3.0e38f;
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    const float d = euclidean_distance(state, g.state(v), g.state_dim);
    if (d < nearest) nearest = d;
  }
  return nearest <= coverage_radius_ ? PlanOutcome::kExact : invalid;
}

Status Planner::embed(const float* state_pair, float* embeddings, Precision precision) {
  float normalized[2 * kMaxStateDim];
  const uint32_t dim = pack_.meta().state_dim;
  pack_.normalize(state_pair, normalized);
  pack_.normalize(state_pair + dim, normalized + dim);
  return tdr_.run(normalized, embeddings, 2, precision);
}

// Normalised knots -> raw states at every env step (linear between knots).
Status Planner::write_trajectory(Span<const float> knots_norm, uint32_t knot_count, Plan* plan) {
  const PackMeta& m = pack_.meta();
  const uint32_t dim = m.state_dim, stride = m.knot_stride_env_steps;
  const uint32_t steps = (knot_count - 1) * stride + 1;
  if (steps > max_steps_) return Status::kCapacityExceeded;
  float a[kMaxStateDim], b[kMaxStateDim];
  for (uint32_t j = 0; j + 1 < knot_count; ++j) {
    pack_.denormalize(knots_norm.data() + size_t{j} * dim, a);
    pack_.denormalize(knots_norm.data() + size_t{j + 1} * dim, b);
    for (uint32_t s = 0; s < stride; ++s) {
      const float u = static_cast<float>(s) / static_cast<float>(stride);
      for (uint32_t d = 0; d < dim; ++d) trajectory_[size_t{j * stride + s} * dim + d] = a[d] + u * (b[d] - a[d]);
    }
  }
  pack_.denormalize(knots_norm.data() + size_t{knot_count - 1} * dim, a);
  for (uint32_t d = 0; d < dim; ++d) trajectory_[size_t{steps - 1} * dim + d] = a[d];
  for (uint32_t i = 0; i < steps; ++i) times_[i] = static_cast<float>(i) * kSecondsPerEnvStep;
  plan->steps = steps;
  return Status::kOk;
}

// The graph-only baseline: waypoints linearly interpolated in time, one state per env step.
Status Planner::write_linear(uint32_t waypoint_count, Plan* plan) {
  const uint32_t dim = pack_.meta().state_dim;
  const float horizon = waypoints_[waypoint_count - 1].time_env_steps;
  uint32_t steps = static_cast<uint32_t>(horizon);
  if (static_cast<float>(steps) < horizon) ++steps;  // ceil: the last state is the goal itself
  ++steps;
  if (steps > max_steps_) steps = max_steps_;
  uint32_t m = 0;
  for (uint32_t i = 0; i < steps; ++i) {
    const float t = static_cast<float>(i);
    while (m + 2 < waypoint_count && waypoints_[m + 1].time_env_steps <= t) ++m;
    const Waypoint& w0 = waypoints_[m];
    const Waypoint& w1 = waypoints_[m + 1 < waypoint_count ? m + 1 : m];
    const float span = w1.time_env_steps - w0.time_env_steps;
    float u = span > 0.0f ? (t - w0.time_env_steps) / span : 1.0f;
    u = u < 0.0f ? 0.0f : (u > 1.0f ? 1.0f : u);
    for (uint32_t d = 0; d < dim; ++d) trajectory_[size_t{i} * dim + d] = w0.state[d] + u * (w1.state[d] - w0.state[d]);
    times_[i] = t * kSecondsPerEnvStep;
  }
  plan->steps = steps;
  return Status::kOk;
}

Status Planner::plan(const PlanRequest& request, const Budget& budget, Plan* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  *out = Plan{};
  if (!configured_) return Status::kNotConfigured;
  const PackMeta& m = pack_.meta();
  const uint32_t dim = m.state_dim;
  const uint32_t segments = request.segments == 0 ? m.default_segments_k : request.segments;
  const uint32_t ddim_steps = request.ddim_steps == 0 ? m.default_ddim_steps : request.ddim_steps;
  if (segments == 0 || segments > config_.max_segments || request.candidates == 0 ||
      request.candidates > config_.max_candidates || ddim_steps == 0 || ddim_steps > m.diffusion_steps_t ||
      !(request.waypoint_interval_tdr > 0.0f) || !(request.guidance_scale >= 0.0f)) {
    return Status::kInvalidArgument;
  }
  out->state_dim = dim;
  PlanStats& stats = out->stats;
  const uint64_t t_begin = now_us();

  out->outcome = check_state(request.start, true);
  if (out->outcome == PlanOutcome::kExact) out->outcome = check_state(request.goal, false);
  const uint64_t t_validated = now_us();
  stats.validate_us = t_validated - t_begin;
  if (out->outcome != PlanOutcome::kExact) {
    stats.total_us = stats.validate_us;
    return Status::kOk;
  }

  // The plan's goal: the requested goal, or the end of an approximate route.
  float start_norm[kMaxStateDim], goal_norm[kMaxStateDim];
  pack_.normalize(request.start, start_norm);
  pack_.normalize(request.goal, goal_norm);
  uint32_t waypoint_count = 0;

  if (request.method != Method::kCompositionalDiffusion) {
    float pair[2 * kMaxStateDim];
    memcpy(pair, request.start, sizeof(float) * dim);
    memcpy(pair + dim, request.goal, sizeof(float) * dim);
    XD_RETURN_IF_ERROR(embed(pair, embeddings_.data(), request.precision));
    const uint64_t t_embedded = now_us();
    stats.insert_us = t_embedded - t_validated;

    InsertionParams insertion;
    insertion.k = request.link_k;
    insertion.max_link_cost = request.link_max_cost > 0.0f ? request.link_max_cost : m.graph_alpha;
    Route route;
    SearchStats search_stats;
    stats.search = search_.search(embeddings_.data(), embeddings_.data() + m.tdr_dim, insertion, budget, &route,
                                  &search_stats);
    const uint64_t t_searched = now_us();
    stats.search_us = t_searched - t_embedded;
    stats.expansions = search_stats.expansions;
    switch (stats.search) {
      case SearchOutcome::kExact: out->outcome = PlanOutcome::kExact; break;
      case SearchOutcome::kApproximate: out->outcome = PlanOutcome::kApproximate; break;
      case SearchOutcome::kUnreachable: out->outcome = PlanOutcome::kUnreachable; break;
      case SearchOutcome::kTimeout: out->outcome = PlanOutcome::kTimeout; break;
      case SearchOutcome::kInvalidStart: out->outcome = PlanOutcome::kInvalidStart; break;
      case SearchOutcome::kInvalidGoal: out->outcome = PlanOutcome::kInvalidGoal; break;
    }
    if (route.size() == 0) {
      stats.total_us = now_us() - t_begin;
      return Status::kOk;
    }
    stats.route_vertices = route.size();
    stats.route_cost_tdr = route.total_cost();
    const GraphView& g = pack_.graph();
    for (uint32_t i = 0; i < route.size(); ++i) {
      const uint32_t v = route.vertices[i];
      const float* s = v == search_.start_id() ? request.start : (v == search_.goal_id() ? request.goal : g.state(v));
      memcpy(route_states_.data() + size_t{i} * dim, s, sizeof(float) * dim);
    }
    WaypointParams wp;
    wp.interval_tdr = request.waypoint_interval_tdr;
    wp.mode = request.horizon;
    wp.segments = segments;
    wp.max_segments = config_.max_segments;
    wp.steps_per_tdr_unit = request.steps_per_tdr_unit;
    wp.segment_stride_env_steps = m.segment_env_steps - m.overlap_env_steps;
    wp.segment_last_env_step = (m.segment_knots - 1) * m.knot_stride_env_steps;
    WaypointPlan waypoint_plan;
    const Status ws = make_waypoints(Span<const float>(route_states_.data(), size_t{route.size()} * dim),
                                     route.cumulative_cost, dim, wp, &waypoints_, &waypoint_plan);
    if (ws == Status::kCapacityExceeded) return ws;  // max_waypoints too small for this route
    XD_RETURN_IF_ERROR(ws);
    waypoint_count = static_cast<uint32_t>(waypoints_.size());
    stats.waypoints = waypoint_count;
    stats.segments = waypoint_plan.segments;
    out->waypoints = Span<const Waypoint>(waypoints_.data(), waypoint_count);
    // Approximate and unreachable routes end short of the goal: plan to where they end.
    pack_.normalize(waypoints_[waypoint_count - 1].state, goal_norm);
    stats.waypoints_us = now_us() - t_searched;
  } else {
    stats.segments = segments;
  }

  if (request.method == Method::kGraphOnly) {
    XD_RETURN_IF_ERROR(write_linear(waypoint_count, out));
  } else {
    const uint64_t t_denoise = now_us();
    for (uint32_t i = 0; i < waypoint_count; ++i) {
      Waypoint w = waypoints_[i];
      pack_.normalize(waypoints_[i].state, w.state);
      waypoint_norm_storage_[i] = w;
    }
    SamplerParams sp;
    sp.segments = stats.segments;
    sp.ddim_steps = ddim_steps;
    sp.cfg_weight = m.cfg_weight;
    sp.guidance_scale = request.method == Method::kXDiffuser ? request.guidance_scale : 0.0f;
    sp.guidance_radius_env_steps = static_cast<float>(m.overlap_env_steps);
    sp.candidates = request.candidates;
    sp.seed = request.seed;
    sp.prev_chunk_updated = request.prev_chunk_updated;
    sp.batch_segments = config_.batch_segments && !request.prev_chunk_updated;
    Budget sampler_budget = budget;  // the iteration cap is for search expansions only
    sampler_budget.max_iterations = UINT32_MAX;
    SampleStats sample_stats;
    const uint32_t knot_count = CompositionalSampler::plan_knots(m, sp.segments);
    XD_RETURN_IF_ERROR(sampler_.sample(start_norm, goal_norm,
                                       Span<const Waypoint>(waypoint_norm_storage_.data(), waypoint_count), sp,
                                       request.precision, sampler_budget, knots_, &sample_stats));
    stats.network_calls = sample_stats.network_calls;
    stats.ddim_steps_done = sample_stats.ddim_steps_done;
    stats.overlap_mse = sample_stats.overlap_mse;
    if (sample_stats.ddim_steps_done < ddim_steps && out->outcome == PlanOutcome::kExact) {
      out->outcome = PlanOutcome::kApproximate;
    }
    XD_RETURN_IF_ERROR(write_trajectory(knots_, knot_count, out));
    stats.denoise_us = now_us() - t_denoise;
  }
  out->states = Span<const float>(trajectory_.data(), size_t{out->steps} * dim);
  out->times_s = Span<const float>(times_.data(), out->steps);
  stats.total_us = now_us() - t_begin;
  return Status::kOk;
}

}  // namespace xd::planners
