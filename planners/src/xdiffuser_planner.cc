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

// PlanStats::execution_scale as the trajectory writers use it: (0, 1], anything else is 1.
float valid_execution_scale(float execution_scale) {
  return execution_scale > 0.0f && execution_scale < 1.0f ? execution_scale : 1.0f;
}

uint32_t plan_steps_for(const PackMeta& meta, uint32_t max_segments) {
  const uint32_t knots = CompositionalSampler::plan_knots(meta, max_segments);
  return (knots - 1) * meta.knot_stride_env_steps + 1;
}

// The limits of a configuration alone (configure checks them before it opens the pack).
Status check_limits(const PlannerConfig& config) {
  if (config.max_segments == 0 || config.max_segments > kMaxSegments || config.max_candidates == 0 ||
      config.max_waypoints < 2 || config.max_link_k == 0) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

// What configure refuses before it takes any memory; arena_bytes refuses the same, so that a
// size is never reported for a configuration that cannot be built.
Status check_config(const PlannerConfig& config, const PackMeta& m) {
  XD_RETURN_IF_ERROR(check_limits(config));
  if (config.required_env_prefix != nullptr &&
      strncmp(m.env, config.required_env_prefix, strlen(config.required_env_prefix)) != 0) {
    return Status::kInvalidArgument;
  }
  if (m.state_dim == 0 || m.state_dim > kMaxWaypointStateDim) return Status::kInvalidArgument;
  return Status::kOk;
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

const char* plan_source_name(PlanSource source) {
  switch (source) {
    case PlanSource::kNone: return "none";
    case PlanSource::kDenoiser: return "denoiser";
    case PlanSource::kRouteInterpolation: return "route_interpolation";
  }
  return "unknown";
}

const char* route_feedback_name(RouteFeedback feedback) {
  switch (feedback) {
    case RouteFeedback::kNone: return "none";
    case RouteFeedback::kNewMission: return "new_mission";
    case RouteFeedback::kBlockedAhead: return "blocked_ahead";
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
  XD_RETURN_IF_ERROR(check_config(config, m));
  size_t tdr = 0, denoiser = 0;
  XD_RETURN_IF_ERROR(QuantizedMlp::arena_bytes(pack.tdr_network(), 2, &tdr, config.float_from_int8));
  const uint32_t batch =
      CompositionalSampler::denoiser_batch(config.max_segments, config.max_candidates, config.batch_segments);
  XD_RETURN_IF_ERROR(QuantizedMlp::arena_bytes(pack.denoiser_network(), batch, &denoiser,
                                               config.float_from_int8, config.packed_weight_bytes_max));
  const uint32_t v = pack.graph().vertex_count;
  const size_t steps = plan_steps_for(m, config.max_segments);
  const size_t own = sizeof(float) * (2 * size_t{m.tdr_dim} + (size_t{v} + 2) * m.state_dim +
                                      size_t{CompositionalSampler::plan_knots(m, config.max_segments)} * m.state_dim +
                                      steps * m.state_dim + steps + v + (size_t{v} + 2)) +
                     2 * sizeof(Waypoint) * config.max_waypoints + 16 * 16;
  *bytes = tdr + denoiser + RouteSearch::arena_bytes(v, config.max_link_k) +
           EdgeBlocks::arena_bytes(pack.graph().edge_count()) +
           CompositionalSampler::arena_bytes(m, config.max_segments, config.max_candidates,
                                             config.batch_segments) +
           own;
  return Status::kOk;
}

Status Planner::configure(ByteSpan pack_bytes, Arena& arena, const PlannerConfig& config, const Clock* clock) {
  configured_ = false;
  XD_RETURN_IF_ERROR(check_limits(config));  // before opening the pack
  XD_RETURN_IF_ERROR(pack_.open(pack_bytes));
  const PackMeta& m = pack_.meta();
  XD_RETURN_IF_ERROR(check_config(config, m));
  config_ = config;
  clock_ = clock;
  arena_ = &arena;
  XD_RETURN_IF_ERROR(tdr_.configure(pack_.tdr_network(), arena, 2, config.float_from_int8));
  XD_RETURN_IF_ERROR(denoiser_.configure(
      pack_.denoiser_network(), arena,
      CompositionalSampler::denoiser_batch(config.max_segments, config.max_candidates, config.batch_segments),
      config.float_from_int8, config.packed_weight_bytes_max));
  denoiser_.set_stage_profiled(true);  // timing builds: the profile covers the denoise stage
  if (tdr_.input_dim() != m.state_dim || tdr_.output_dim() != m.tdr_dim || m.tdr_dim != pack_.graph().embed_dim) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(search_.configure(pack_.graph(), arena, config.max_link_k));
  XD_RETURN_IF_ERROR(blocks_.configure(pack_.graph(), arena));
  XD_RETURN_IF_ERROR(sampler_.configure(pack_, &denoiser_, arena, config.max_segments, config.max_candidates,
                                        config.batch_segments));

  const GraphView& g = pack_.graph();
  max_steps_ = plan_steps_for(m, config.max_segments);
  XD_RETURN_IF_ERROR(arena.persistent_array(2 * size_t{m.tdr_dim}, &embeddings_));
  XD_RETURN_IF_ERROR(arena.persistent_array((size_t{g.vertex_count} + 2) * m.state_dim, &route_states_));
  XD_RETURN_IF_ERROR(arena.persistent_array(size_t{g.vertex_count} + 2, &route_cost_));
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
  row_cost_ns_ = 0;
  measure_ddim_step_cost();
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

Status Planner::embed_state(const float* state, float* embedding, Precision precision) {
  if (!configured_) return Status::kNotConfigured;
  if (state == nullptr || embedding == nullptr) return Status::kInvalidArgument;
  const uint32_t dim = pack_.meta().state_dim;
  float pair[2 * kMaxStateDim];
  for (uint32_t d = 0; d < dim; ++d) {
    if (!is_finite(state[d])) return Status::kInvalidArgument;
    pair[d] = state[d];
    pair[dim + d] = state[d];
  }
  XD_RETURN_IF_ERROR(embed(pair, embeddings_.data(), precision));
  memcpy(embedding, embeddings_.data(), sizeof(float) * pack_.meta().tdr_dim);
  return Status::kOk;
}

// Normalised knots -> raw states at every executed env step, linear between knots. The knots
// lie `stride` plan env steps apart; executed step i is plan time i / execution_scale, so a
// scale below 1 runs the same path faster (adaptive horizon, waypoints.h). The last state is
// always the final knot.
Status Planner::write_trajectory(Span<const float> knots_norm, uint32_t knot_count, float execution_scale,
                                 Plan* plan) {
  const PackMeta& m = pack_.meta();
  const uint32_t dim = m.state_dim, stride = m.knot_stride_env_steps;
  const uint32_t plan_steps = (knot_count - 1) * stride;
  const float scale = valid_execution_scale(execution_scale);
  uint32_t steps = static_cast<uint32_t>(static_cast<float>(plan_steps) * scale);
  if (static_cast<float>(steps) < static_cast<float>(plan_steps) * scale) ++steps;  // ceil
  ++steps;
  if (steps > max_steps_) return Status::kCapacityExceeded;
  float a[kMaxStateDim], b[kMaxStateDim];
  const float knots_per_step = 1.0f / (scale * static_cast<float>(stride));
  for (uint32_t i = 0; i + 1 < steps; ++i) {
    const float knot_time = static_cast<float>(i) * knots_per_step;
    uint32_t j = static_cast<uint32_t>(knot_time);
    if (j + 1 >= knot_count) j = knot_count - 2;
    float u = knot_time - static_cast<float>(j);
    u = u < 0.0f ? 0.0f : (u > 1.0f ? 1.0f : u);
    pack_.denormalize(knots_norm.data() + size_t{j} * dim, a);
    pack_.denormalize(knots_norm.data() + size_t{j + 1} * dim, b);
    for (uint32_t d = 0; d < dim; ++d) trajectory_[size_t{i} * dim + d] = a[d] + u * (b[d] - a[d]);
  }
  pack_.denormalize(knots_norm.data() + size_t{knot_count - 1} * dim, a);
  for (uint32_t d = 0; d < dim; ++d) trajectory_[size_t{steps - 1} * dim + d] = a[d];
  for (uint32_t i = 0; i < steps; ++i) times_[i] = static_cast<float>(i) * kSecondsPerEnvStep;
  plan->steps = steps;
  return Status::kOk;
}

// The graph-only baseline: waypoints linearly interpolated in time, one state per env step.
Status Planner::write_linear(uint32_t waypoint_count, float execution_scale, Plan* plan) {
  const uint32_t dim = pack_.meta().state_dim;
  const float scale = valid_execution_scale(execution_scale);
  const float horizon = waypoints_[waypoint_count - 1].time_env_steps * scale;
  uint32_t steps = static_cast<uint32_t>(horizon);
  if (static_cast<float>(steps) < horizon) ++steps;  // ceil: the last state is the goal itself
  ++steps;
  if (steps > max_steps_) steps = max_steps_;
  uint32_t m = 0;
  for (uint32_t i = 0; i < steps; ++i) {
    const float t = static_cast<float>(i) / scale;  // plan time of executed step i
    while (m + 2 < waypoint_count && waypoints_[m + 1].time_env_steps <= t) ++m;
    const Waypoint& w0 = waypoints_[m];
    const Waypoint& w1 = waypoints_[m + 1 < waypoint_count ? m + 1 : m];
    const float span = w1.time_env_steps - w0.time_env_steps;
    float u = span > 0.0f ? (t - w0.time_env_steps) / span : 1.0f;
    u = u < 0.0f ? 0.0f : (u > 1.0f ? 1.0f : u);
    for (uint32_t d = 0; d < dim; ++d) trajectory_[size_t{i} * dim + d] = w0.state[d] + u * (w1.state[d] - w0.state[d]);
    times_[i] = static_cast<float>(i) * kSecondsPerEnvStep;
  }
  plan->steps = steps;
  return Status::kOk;
}

Status Planner::check_request(const PlanRequest& request) const {
  if (!configured_) return Status::kNotConfigured;
  const PackMeta& m = pack_.meta();
  const uint32_t segments = request.segments == 0 ? m.default_segments_k : request.segments;
  const uint32_t ddim_steps = request.ddim_steps == 0 ? m.default_ddim_steps : request.ddim_steps;
  if (segments == 0 || segments > config_.max_segments || request.candidates == 0 ||
      request.candidates > config_.max_candidates || ddim_steps == 0 || ddim_steps > m.diffusion_steps_t ||
      (pack_.sampler().fixed_schedule() && ddim_steps != pack_.sampler().step_count) ||
      !(request.waypoint_interval_tdr > 0.0f) ||
      !(request.guidance_scale == kPackGuidance ||
        (request.guidance_scale >= 0.0f && request.guidance_scale <= 1.0f)) ||
      !(request.guidance_radius_env_steps >= 0.0f && request.guidance_radius_env_steps <= 1024.0f) ||
      !(request.steps_per_tdr_unit >= 0.0f && request.steps_per_tdr_unit <= 100.0f) ||
      !(request.block_radius > 0.0f && request.block_radius <= 3.0e38f) ||
      static_cast<uint8_t>(request.feedback) > static_cast<uint8_t>(RouteFeedback::kBlockedAhead)) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

// Route feedback, before anything of the new plan overwrites the previous route. O(route x
// state_dim) to find the edge, then EdgeBlocks::block's O(V x state_dim).
void Planner::apply_feedback(const PlanRequest& request, PlanStats* stats) {
  if (request.feedback == RouteFeedback::kNewMission) blocks_.clear();
  if (request.feedback == RouteFeedback::kBlockedAhead && route_size_ >= 2) {
    const uint32_t dim = pack_.meta().state_dim;
    const float* route = route_states_.data();
    uint32_t nearest = 0;
    float nearest_m = 3.0e38f;
    for (uint32_t i = 0; i < route_size_; ++i) {
      const float d = detail::euclidean_distance(request.start, route + size_t{i} * dim, dim);
      if (d < nearest_m) {
        nearest_m = d;
        nearest = i;
      }
    }
    // The edge out of the vehicle's reach: it got to its tail, not to its head.
    for (uint32_t j = nearest + 1; j < route_size_; ++j) {
      if (detail::euclidean_distance(request.start, route + size_t{j} * dim, dim) > request.block_radius) {
        stats->block_added = blocks_.block(route + size_t{j - 1} * dim, route + size_t{j} * dim,
                                           request.block_radius, nullptr) == Status::kOk;
        break;
      }
    }
  }
  stats->blocks = blocks_.count();
}

uint64_t Planner::ddim_step_estimate_us(uint32_t segments, uint32_t candidates) const {
  return (row_cost_ns_ * segments * sampler_.rows_per_candidate() * candidates + 999) / 1000;
}

// One dry DDIM step (a student: its S steps) at the widest batch (K = 1, N = max_candidates)
// gives the first prediction of a step's cost. Runs after seal: it uses only the buffers configure() carved.
void Planner::measure_ddim_step_cost() {
  if (clock_ == nullptr) return;
  float zero[kMaxStateDim] = {};
  SamplerParams sp;
  sp.segments = 1;
  // A student runs only its own schedule: its whole (short) schedule is the dry run then; the
  // cost is learned per network row either way.
  sp.ddim_steps = pack_.sampler().fixed_schedule() ? pack_.sampler().step_count : 1;
  sp.cfg_weight = pack_.meta().cfg_weight;
  sp.candidates = config_.max_candidates;
  SampleStats stats;
  const uint64_t t0 = clock_->now_us();
  if (sampler_.sample(zero, zero, Span<const Waypoint>(), sp, Precision::kInt8, Budget{}, knots_, &stats) !=
      Status::kOk) {
    return;
  }
  learn_ddim_step_cost(clock_->now_us() - t0, stats.network_calls, sp.candidates);
}

// Follows the slowest recent plan: a slower observation replaces the prediction at once, a
// faster one pulls it down by a quarter of the difference.
void Planner::learn_ddim_step_cost(uint64_t elapsed_us, uint32_t network_calls, uint32_t candidates) {
  const uint64_t rows = uint64_t{network_calls} * sampler_.rows_per_candidate() * candidates;
  if (rows == 0) return;
  const uint64_t observed_ns = elapsed_us * 1000 / rows;
  row_cost_ns_ = observed_ns >= row_cost_ns_ ? observed_ns : (3 * row_cost_ns_ + observed_ns) / 4;
}

bool Planner::budget_stops(const Budget& budget) const {
  if (budget.cancel != nullptr && budget.cancel->load(std::memory_order_relaxed)) return true;
  return budget.clock != nullptr && budget.deadline.expired(budget.clock->now_us());
}

// Stage 1: start and goal must be states the data covers.
bool Planner::stage_validate(PlanContext& ctx, Plan* out) {
  const uint64_t t0 = now_us();
  out->outcome = check_state(ctx.request->start, true);
  if (out->outcome == PlanOutcome::kExact) out->outcome = check_state(ctx.request->goal, false);
  out->stats.validate_us = now_us() - t0;
  if (out->outcome != PlanOutcome::kExact) return false;
  pack_.normalize(ctx.request->start, ctx.start_norm);
  pack_.normalize(ctx.request->goal, ctx.goal_norm);
  return true;
}

// Stage 2: TDR embeddings of start and goal, into embeddings_.
bool Planner::stage_embed(PlanContext& ctx, Plan* out, Status* status) {
  if (budget_stops(*ctx.budget)) {
    out->outcome = PlanOutcome::kTimeout;
    out->cut_short = true;
    return false;
  }
  const uint64_t t0 = now_us();
  const uint32_t dim = pack_.meta().state_dim;
  float pair[2 * kMaxStateDim];
  memcpy(pair, ctx.request->start, sizeof(float) * dim);
  memcpy(pair + dim, ctx.request->goal, sizeof(float) * dim);
  *status = embed(pair, embeddings_.data(), ctx.request->precision);
  out->stats.insert_us = now_us() - t0;
  return *status == Status::kOk;
}

// Stage 3: kNN insertion and budgeted A*; the route's states into route_states_.
bool Planner::stage_search(PlanContext& ctx, Plan* out) {
  const uint64_t t0 = now_us();
  const PackMeta& m = pack_.meta();
  PlanStats& stats = out->stats;
  InsertionParams insertion;
  insertion.k = ctx.request->link_k;
  insertion.max_link_cost = ctx.request->link_max_cost > 0.0f ? ctx.request->link_max_cost : m.graph_alpha;
  Route route;
  SearchStats search_stats;
  SearchBlocks blocked;
  blocked.blocks = &blocks_;
  blocked.start_state = ctx.request->start;
  blocked.goal_state = ctx.request->goal;
  stats.search = search_.search(embeddings_.data(), embeddings_.data() + m.tdr_dim, insertion, *ctx.budget,
                                &route, &search_stats, blocked);
  stats.search_us = now_us() - t0;
  stats.expansions = search_stats.expansions;
  switch (stats.search) {
    case SearchOutcome::kExact: out->outcome = PlanOutcome::kExact; break;
    case SearchOutcome::kApproximate: out->outcome = PlanOutcome::kApproximate; break;
    case SearchOutcome::kUnreachable: out->outcome = PlanOutcome::kUnreachable; break;
    case SearchOutcome::kTimeout: out->outcome = PlanOutcome::kTimeout; break;
    case SearchOutcome::kInvalidStart: out->outcome = PlanOutcome::kInvalidStart; break;
    case SearchOutcome::kInvalidGoal: out->outcome = PlanOutcome::kInvalidGoal; break;
  }
  if (stats.search == SearchOutcome::kTimeout || stats.search == SearchOutcome::kApproximate) {
    out->cut_short = true;
  }
  if (route.size() == 0) return false;
  stats.route_vertices = route.size();
  stats.route_cost_tdr = route.total_cost();
  const GraphView& g = pack_.graph();
  const uint32_t dim = m.state_dim;
  for (uint32_t i = 0; i < route.size(); ++i) {
    const uint32_t v = route.vertices[i];
    const float* s = v == search_.start_id() ? ctx.request->start
                                             : (v == search_.goal_id() ? ctx.request->goal : g.state(v));
    memcpy(route_states_.data() + size_t{i} * dim, s, sizeof(float) * dim);
    route_cost_[i] = route.cumulative_cost[i];
  }
  route_size_ = route.size();
  return true;
}

// Stage 4: the route -> timed waypoints (raw states) in waypoints_.
bool Planner::stage_waypoints(PlanContext& ctx, Plan* out, Status* status) {
  const uint64_t t0 = now_us();
  const PackMeta& m = pack_.meta();
  const uint32_t dim = m.state_dim;
  WaypointParams wp;
  wp.interval_tdr = ctx.request->waypoint_interval_tdr;
  wp.mode = ctx.request->horizon;
  // A pack made before the paces were calibrated, asked for the adaptive horizon without a pace
  // of the caller's own, plans with the paper's fixed dilation: its TDR pace is unknown.
  if (wp.mode == HorizonMode::kAdaptive && ctx.request->steps_per_tdr_unit == 0.0f &&
      m.segment_env_steps_per_tdr_unit == 0.0f) {
    wp.mode = HorizonMode::kFixedSegments;
  }
  wp.segments = ctx.segments;
  wp.max_segments = config_.max_segments;
  // 0: the pack's calibrated pace (PackMeta::env_steps_per_tdr_unit), 1 in a pack without one.
  wp.steps_per_tdr_unit = ctx.request->steps_per_tdr_unit > 0.0f ? ctx.request->steps_per_tdr_unit
                          : m.env_steps_per_tdr_unit > 0.0f      ? m.env_steps_per_tdr_unit
                                                                 : 1.0f;
  wp.segment_steps_per_tdr_unit = m.segment_env_steps_per_tdr_unit;
  wp.segment_stride_env_steps = m.segment_env_steps - m.overlap_env_steps;
  wp.segment_last_env_step = (m.segment_knots - 1) * m.knot_stride_env_steps;
  WaypointPlan waypoint_plan;
  *status = make_waypoints(Span<const float>(route_states_.data(), size_t{route_size_} * dim),
                           Span<const float>(route_cost_.data(), route_size_), dim, wp, &waypoints_, &waypoint_plan);
  if (*status != Status::kOk) return false;  // kCapacityExceeded: max_waypoints too small for this route
  ctx.waypoint_count = static_cast<uint32_t>(waypoints_.size());
  out->stats.waypoints = ctx.waypoint_count;
  out->stats.segments = waypoint_plan.segments;
  out->stats.execution_scale = waypoint_plan.execution_scale;
  out->stats.dilation = waypoint_plan.dilation;
  out->route_states = Span<const float>(route_states_.data(), size_t{route_size_} * dim);
  out->route_cost_tdr = Span<const float>(route_cost_.data(), route_size_);
  out->waypoints = Span<const Waypoint>(waypoints_.data(), ctx.waypoint_count);
  // Approximate and unreachable routes end short of the goal: plan to where they end.
  pack_.normalize(waypoints_[ctx.waypoint_count - 1].state, ctx.goal_norm);
  out->stats.waypoints_us = now_us() - t0;
  return true;
}

// Stage 5: guided compositional DDIM into knots_, then the trajectory. A DDIM step starts only
// if its predicted cost fits before the deadline; a denoise cut short falls back to the route.
Status Planner::stage_denoise(PlanContext& ctx, Plan* out) {
  const uint64_t t0 = now_us();
  const PackMeta& m = pack_.meta();
  const PlanRequest& request = *ctx.request;
  PlanStats& stats = out->stats;
  for (uint32_t i = 0; i < ctx.waypoint_count; ++i) {
    Waypoint w = waypoints_[i];
    pack_.normalize(waypoints_[i].state, w.state);
    waypoint_norm_storage_[i] = w;
  }
  SamplerParams sp;
  sp.segments = stats.segments;
  sp.ddim_steps = ctx.ddim_steps;
  sp.cfg_weight = m.cfg_weight;
  sp.guidance_scale =
      request.method == Method::kXDiffuser ? effective_guidance_scale(request, pack_.sampler()) : 0.0f;
  sp.guidance_radius_env_steps = effective_guidance_radius_env_steps(request, m);
  sp.candidates = request.candidates;
  sp.seed = request.seed;
  sp.prev_chunk_updated = request.prev_chunk_updated;
  sp.batch_segments = config_.batch_segments && !request.prev_chunk_updated;
  // The sampler polls before every step but the first: move its deadline one predicted step
  // earlier, and check the first step here. The iteration cap is for search expansions only.
  const Budget& budget = *ctx.budget;
  Budget sampler_budget = budget;
  sampler_budget.max_iterations = UINT32_MAX;
  const uint64_t step_us = ddim_step_estimate_us(sp.segments, sp.candidates);
  if (budget.deadline.at_us != Deadline::kNever) {
    sampler_budget.deadline.at_us = budget.deadline.at_us > step_us ? budget.deadline.at_us - step_us : 0;
  }
  SampleStats sample_stats;
  if (!budget_stops(sampler_budget)) {
    const uint32_t knot_count = CompositionalSampler::plan_knots(m, sp.segments);
    XD_RETURN_IF_ERROR(sampler_.sample(ctx.start_norm, ctx.goal_norm,
                                       Span<const Waypoint>(waypoint_norm_storage_.data(), ctx.waypoint_count), sp,
                                       request.precision, sampler_budget, knots_, &sample_stats));
    stats.network_calls = sample_stats.network_calls;
    stats.ddim_steps_done = sample_stats.ddim_steps_done;
    stats.overlap_mse = sample_stats.overlap_mse;
    if (clock_ != nullptr) learn_ddim_step_cost(now_us() - t0, sample_stats.network_calls, sp.candidates);
    if (sample_stats.ddim_steps_done == ctx.ddim_steps) {
      XD_RETURN_IF_ERROR(write_trajectory(knots_, knot_count, stats.execution_scale, out));
      out->source = PlanSource::kDenoiser;
      stats.denoise_us = now_us() - t0;
      return Status::kOk;
    }
  }
  // Cut short: never the partial denoise. The route's interpolation, or no plan.
  stats.denoise_us = now_us() - t0;
  out->cut_short = true;
  if (ctx.waypoint_count < 2) {
    out->outcome = PlanOutcome::kTimeout;
    out->steps = 0;
    return Status::kOk;
  }
  if (out->outcome == PlanOutcome::kExact) out->outcome = PlanOutcome::kApproximate;
  return finish_route_interpolation(ctx, out);
}

Status Planner::finish_route_interpolation(PlanContext& ctx, Plan* out) {
  XD_RETURN_IF_ERROR(write_linear(ctx.waypoint_count, out->stats.execution_scale, out));
  out->source = PlanSource::kRouteInterpolation;
  return Status::kOk;
}

Status Planner::plan(const PlanRequest& request, const Budget& budget, Plan* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  *out = Plan{};
  XD_RETURN_IF_ERROR(check_request(request));
  const PackMeta& m = pack_.meta();
  PlanContext ctx;
  ctx.request = &request;
  ctx.budget = &budget;
  ctx.segments = request.segments == 0 ? m.default_segments_k : request.segments;
  ctx.ddim_steps = request.ddim_steps == 0 ? m.default_ddim_steps : request.ddim_steps;
  ctx.waypoint_count = 0;
  out->state_dim = m.state_dim;
  const uint64_t t_begin = now_us();
  apply_feedback(request, &out->stats);  // counts in total_us; needs the previous route
  route_size_ = 0;
  Status status = Status::kOk;

  if (stage_validate(ctx, out)) {
    bool planned = true;
    if (request.method == Method::kCompositionalDiffusion) {
      out->stats.segments = ctx.segments;
    } else {
      planned = stage_embed(ctx, out, &status) && stage_search(ctx, out) && stage_waypoints(ctx, out, &status);
    }
    if (planned) {
      status = request.method == Method::kGraphOnly ? finish_route_interpolation(ctx, out) : stage_denoise(ctx, out);
    }
  }
  if (status == Status::kOk && out->steps > 0) {
    out->states = Span<const float>(trajectory_.data(), size_t{out->steps} * m.state_dim);
    out->times_s = Span<const float>(times_.data(), out->steps);
  } else {
    out->steps = 0;
    out->source = PlanSource::kNone;
  }
  out->stats.total_us = now_us() - t_begin;
  return status;
}

}  // namespace xd::planners
