// Planner: the XDiffuser plan call on one planner pack (paper §4), and its two baselines.
//
//   configure(pack bytes, arena, config)  validates the pack, carves every buffer from the
//                                         arena, then seals it. Not real-time.
//   plan(request, budget, &plan)          real-time: no heap, no exceptions, bounded by the
//                                         budget; reusable for any number of plans.
//
// One plan call, for Method::kXDiffuser, is five named stages (each timed in PlanStats):
//   1. validate    start/goal finite, inside the data's normaliser range, near graph vertices
//                  (O(V x state_dim), not preemptible)
//   2. embed       both through the int8 TDR encoder (one batch-2 network run, not preemptible)
//   3. search      kNN insertion + budgeted A* -> route (polls the budget once per expansion)
//   4. waypoints   cumulative TDR cost -> timed waypoints (every delta t, dilated to K segments)
//   5. denoise     guided compositional DDIM on the int8 denoiser (K segments, N candidates):
//                  ddim_steps x K network runs of batch 2N; the deadline is checked before
//                  every DDIM step against the step's predicted cost (see below)
//   then knots -> one state per env step (linear between knots), ready for the plan follower.
// Method::kCompositionalDiffusion skips 2-4 and guidance, with best-of-N (CompDiffuser);
// Method::kGraphOnly skips 5: the route's waypoints are linearly interpolated in time.
//
// The deadline is hard (within one non-preemptible unit): the budget is checked before every
// stage, and a DDIM step starts only if its predicted cost fits before the deadline. The
// prediction is the measured cost per denoiser row (timed with the configure() clock, first by
// one dry step at configure, then after every plan; it follows the slowest recent plan). Without
// a configure() clock the prediction is 0 and a step may overrun by its own length.
// docs/planner.md gives the measured worst overrun.
//
// A plan cut short is never handed out as if it were whole: when the deadline (or the cancel
// flag) stops diffusion before all its steps ran, the plan is the route's waypoints linearly
// interpolated in time (what Method::kGraphOnly flies: it follows graph edges, i.e. data), with
// outcome kApproximate, cut_short = true and source kRouteInterpolation. Without a route
// (kCompositionalDiffusion, or a search that found none) it is no plan: outcome kTimeout.
//
// Start/goal validity uses only data: the pack's normaliser range and a coverage radius derived
// at configure time from the graph's own vertex spacing. The planner never sees a map.
#pragma once
#include <stdint.h>

#include "xd/planners/compositional_sampler.h"
#include "xd/planners/planner_pack.h"
#include "xd/planners/quantized_mlp.h"
#include "xd/planners/route_search.h"
#include "xd/planners/waypoints.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/bounded_vector.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

enum class Method : uint8_t { kXDiffuser, kCompositionalDiffusion, kGraphOnly };
const char* method_name(Method method);

enum class PlanOutcome : uint8_t {
  kExact,         // a full plan from start to goal
  kApproximate,   // a plan toward the nearest reachable point (budget ran out in search), or
                  // the route's interpolation because the deadline cut the denoiser short
  kTimeout,       // the budget ran out before any route existed: no plan
  kUnreachable,   // the goal is not connected to the start in the graph: plan to the nearest vertex
  kInvalidStart,  // NaN/inf, outside the data range, or off the data (no graph vertex nearby)
  kInvalidGoal,
};
const char* plan_outcome_name(PlanOutcome outcome);

struct PlannerConfig {
  uint32_t max_segments = 12;      // K cap (giant uses 8)
  uint32_t max_candidates = 40;    // best-of-N cap (CompDiffuser samples 40)
  uint32_t max_waypoints = 512;
  uint32_t max_link_k = 64;        // kNN cap for start/goal insertion
  // When set, configure() refuses (kInvalidArgument) a pack whose env does not start with it,
  // e.g. "pointmaze-giant": a pack for another maze is never flown by mistake.
  const char* required_env_prefix = nullptr;
  // Host benchmarks: when the pack has no float weights, dequantize the int8 ones at configure
  // so that Precision::kFloat runs the same networks in float (4 bytes per parameter of arena).
  bool float_from_int8 = false;
  // One denoiser call per DDIM step for all K segments (SamplerParams::batch_segments; the same
  // plans, bit for bit) whenever prev_chunk_updated is false. The denoiser batch and its
  // buffers grow from 2N to 2NK rows (about 100 KB more arena for N = 1, K = 12).
  bool batch_segments = false;
  // Arena the denoiser may take for its weights in the int8 kernel's packed form (2 bytes per
  // weight; the Cortex-M DSP kernel runs about 3x faster from it; layers packed in order while
  // they fit). 0: none. Where no kernel uses packed weights (x86) it costs nothing. Same plans.
  size_t packed_weight_bytes_max = 0;
};

// What the vehicle found while following the previous plan (PlanFollower::next_request fills
// it). Only plan() reads it; plan_along() and the multi-agent planner ignore it.
enum class RouteFeedback : uint8_t {
  kNone,          // plan with the blocks in effect (a replan, or a caller without a follower)
  kNewMission,    // forget every block first
  kBlockedAhead,  // the vehicle, now at `start`, could not get away along the previous plan:
                  // block the previous route's edge it was stuck on (below), then plan
};
const char* route_feedback_name(RouteFeedback feedback);

// PlanRequest::guidance_scale: take the pack's (any other negative value is refused).
constexpr float kPackGuidance = -1.0f;

struct PlanRequest {
  Method method = Method::kXDiffuser;
  float start[kMaxStateDim] = {};  // raw state (metres for the point maze)
  float goal[kMaxStateDim] = {};
  uint64_t seed = 0;
  Precision precision = Precision::kInt8;
  // Search and waypoints.
  uint32_t link_k = 30;              // the graph's k by default
  float link_max_cost = 0.0f;        // 0: the pack's alpha
  float waypoint_interval_tdr = 12.0f;
  // kAdaptive (default): the plan's timing from the learned TDR (waypoints.h); kFixedSegments:
  // the paper's dilation over the pack's K segments. A pack without calibrated paces (made before
  // they existed) falls back to kFixedSegments unless steps_per_tdr_unit is given.
  HorizonMode horizon = HorizonMode::kAdaptive;
  uint32_t segments = 0;             // 0: the pack's default K (kFixedSegments, cd)
  // kAdaptive only: env steps per TDR unit of route; 0 takes the pack's calibrated pace
  // (PackMeta::env_steps_per_tdr_unit, or 1 in a pack without one).
  float steps_per_tdr_unit = 0.0f;
  // Sampler.
  uint32_t ddim_steps = 0;           // 0: the pack's default (a distilled pack accepts only its own count)
  // eta in [0, 1] of the waypoint guidance (xdiffuser only), or kPackGuidance: the value the
  // pack's sampler was tuned for (PackSampler::guidance_scale: 0.8 for the 20-step teachers).
  float guidance_scale = kPackGuidance;
  // Half-width r of each waypoint's triangular window, in env steps, 0 < r <= 1024; 0 takes
  // the pack's overlap (56), the paper's setting for sparse waypoints. Dense waypoints (one
  // every few env steps, as along an inspection tour) want a small r, or the windows average
  // neighbouring waypoints and the plan cuts the route's corners.
  float guidance_radius_env_steps = 0.0f;
  uint32_t candidates = 1;           // N (cd defaults to 40 in the tools)
  bool prev_chunk_updated = false;   // see SamplerParams
  // Route feedback (edge_blocks.h). kBlockedAhead finds, on the previous plan's route, the
  // vertex nearest `start`, then the first vertex after it farther than block_radius from
  // `start`, and blocks the edge into it: every edge and link between the balls of radius
  // min(block_radius, half the edge) around its two ends. Nothing is blocked when the previous plan had no
  // route (cd, a plan without a search, plan_along) or when EdgeBlocks::kMaxBlocks are in effect.
  RouteFeedback feedback = RouteFeedback::kNone;
  float block_radius = 1.0f;  // raw state units (metres for the point maze), > 0
};

// The guidance window half-width a request resolves to (see guidance_radius_env_steps).
inline float effective_guidance_radius_env_steps(const PlanRequest& request, const PackMeta& meta) {
  return request.guidance_radius_env_steps > 0.0f ? request.guidance_radius_env_steps
                                                  : static_cast<float>(meta.overlap_env_steps);
}

// The waypoint guidance eta a request resolves to (see guidance_scale).
inline float effective_guidance_scale(const PlanRequest& request, const PackSampler& sampler) {
  return request.guidance_scale == kPackGuidance ? sampler.guidance_scale : request.guidance_scale;
}

// Where a plan's states come from.
enum class PlanSource : uint8_t {
  kNone,                // no states (steps == 0)
  kDenoiser,            // every requested DDIM step ran
  kRouteInterpolation,  // the route's waypoints, linear in time (kGraphOnly, or a cut-short denoise)
};
const char* plan_source_name(PlanSource source);

struct PlanStats {
  // insert_us is the TDR embedding of start and goal (stage 2); kNN insertion counts in search_us.
  uint64_t validate_us = 0, insert_us = 0, search_us = 0, waypoints_us = 0, denoise_us = 0, total_us = 0;
  SearchOutcome search = SearchOutcome::kExact;
  uint32_t expansions = 0;
  uint32_t route_vertices = 0;
  float route_cost_tdr = 0.0f;
  uint32_t waypoints = 0;
  uint32_t segments = 0;
  float execution_scale = 1.0f;  // executed env steps per plan env step (waypoints.h)
  float dilation = 0.0f;         // plan env steps per TDR unit of route cost (waypoints.h)
  uint32_t network_calls = 0;
  uint32_t ddim_steps_done = 0;
  float overlap_mse = 0.0f;
  bool block_added = false;  // this request's kBlockedAhead added a block
  uint32_t blocks = 0;       // route blocks in effect for this plan (EdgeBlocks::count)
};

// A plan: one state per env step from the start (index 0) to the goal, with nominal times.
// Views into the planner's arena: valid until the next plan() call.
struct Plan {
  PlanOutcome outcome = PlanOutcome::kTimeout;
  PlanSource source = PlanSource::kNone;
  bool cut_short = false;              // the deadline or the cancel flag stopped a stage early
  uint32_t steps = 0;                  // states in the trajectory
  uint32_t state_dim = 0;
  Span<const float> states;            // steps x state_dim
  Span<const float> times_s;           // steps: nominal time of each state (0.1 s per env step)
  Span<const Waypoint> waypoints;      // the guidance waypoints (raw states)
  // The route the waypoints were sampled from: its states (raw; start, graph vertices, goal)
  // and their cumulative TDR cost (plan time = cost x stats.dilation). Empty without a search.
  Span<const float> route_states;    // route_vertices x state_dim
  Span<const float> route_cost_tdr;  // route_vertices
  PlanStats stats;
  const float* state(uint32_t i) const { return states.data() + size_t{i} * state_dim; }
};

class Planner {
 public:
  // Arena bytes configure() needs for this pack and config (size the caller's buffer with it).
  static Status arena_bytes(ByteSpan pack, const PlannerConfig& config, size_t* bytes);

  // pack: caller-owned, 4-byte aligned, must outlive the planner. The clock (nullable) times
  // the stages in PlanStats. Errors: the pack's own (kTruncated, kCorrupt, ...), kInvalidArgument,
  // kArenaFull (with the arena's shortfall), kArenaSealed.
  Status configure(ByteSpan pack, Arena& arena, const PlannerConfig& config, const Clock* clock = nullptr);

  // Always fills *plan (outcome and stats). Returns kOk when the outcome is determined, an error
  // only for misuse (kNotConfigured, a null plan, request parameters out of range: see
  // check_request), or kCapacityExceeded when a route needs more than max_waypoints.
  // Cost: see the stages above; the budget's deadline bounds it (hard, as described above),
  // its max_iterations caps search expansions only, its cancel flag stops at the next check.
  Status plan(const PlanRequest& request, const Budget& budget, Plan* plan);

  // Steps 4-5 only: denoises along caller-given timed waypoints instead of its own route (the
  // multi-agent planner's waypoints with waits). waypoints: raw states, time_env_steps on the
  // plan's axis (0 = start), non-decreasing, at most max_waypoints. K = request.segments, or
  // with 0 the fewest segments whose horizon covers the last waypoint (<= max_segments). Reads
  // start, goal, seed, precision, ddim_steps, guidance_scale, candidates and prev_chunk_updated
  // of the request; method is ignored (always guided). Outcomes and errors as plan(), plus
  // kCapacityExceeded for too many waypoints and kInvalidArgument for unordered times.
  // Implemented in xdiffuser_planner_along.cc. Real-time: no heap.
  Status plan_along(const PlanRequest& request, Span<const Waypoint> waypoints, const Budget& budget, Plan* plan);

  // kOk if plan() accepts the request's parameters (start/goal aside) under this planner's
  // configured caps; kInvalidArgument otherwise (segments > max_segments, candidates outside
  // 1..max_candidates, ddim_steps > the pack's T, non-positive waypoint interval, guidance
  // outside [0, 1] or NaN, steps_per_tdr_unit outside [0, 100], block_radius not a finite
  // value > 0, an unknown feedback; link_k is clamped to max_link_k).
  // kNotConfigured before configure(). Callers validate their flags with it at start-up.
  Status check_request(const PlanRequest& request) const;

  // The TDR embedding of one raw state (the pack's state_dim floats) into embed_dim floats of
  // *embedding, as plan() embeds a start (used to insert a mission's viewpoints). Real-time: no
  // heap; one batch-2 encoder run. kNotConfigured, kInvalidArgument (null, a state not finite).
  Status embed_state(const float* state, float* embedding, Precision precision = Precision::kInt8);

  // States in the longest plan this planner can return (size a copy of a plan with it).
  uint32_t max_plan_steps() const { return max_steps_; }
  const PlannerConfig& config() const { return config_; }
  // The predicted cost of one DDIM step of `segments` x `candidates` (0 without a clock).
  uint64_t ddim_step_estimate_us(uint32_t segments, uint32_t candidates) const;

  const PlannerPack& pack() const { return pack_; }
  // The route blocks of the current mission (RouteFeedback).
  const EdgeBlocks& route_blocks() const { return blocks_; }
  float coverage_radius() const { return coverage_radius_; }
  size_t arena_high_water_bytes() const { return arena_ == nullptr ? 0 : arena_->high_water_bytes(); }
  bool configured() const { return configured_; }

 private:
  // One plan call in flight: the request with its defaults resolved, and the budget.
  struct PlanContext {
    const PlanRequest* request;
    const Budget* budget;
    uint32_t segments;
    uint32_t ddim_steps;
    float start_norm[kMaxStateDim];
    float goal_norm[kMaxStateDim];  // the requested goal, or where an approximate route ends
    uint32_t waypoint_count;
  };
  // The request's route feedback, applied before the stages (it needs the previous route).
  void apply_feedback(const PlanRequest& request, PlanStats* stats);
  // The stages of plan(), in order. Each fills its part of *out (outcome, stats) and returns
  // false when the plan is finished (a final outcome) or an error in *status.
  bool stage_validate(PlanContext& ctx, Plan* out);
  bool stage_embed(PlanContext& ctx, Plan* out, Status* status);
  bool stage_search(PlanContext& ctx, Plan* out);
  bool stage_waypoints(PlanContext& ctx, Plan* out, Status* status);
  Status stage_denoise(PlanContext& ctx, Plan* out);
  Status finish_route_interpolation(PlanContext& ctx, Plan* out);
  bool budget_stops(const Budget& budget) const;

  PlanOutcome check_state(const float* state, bool is_start) const;
  Status embed(const float* state, float* embedding, Precision precision);
  Status write_trajectory(Span<const float> knots_norm, uint32_t knot_count, float execution_scale, Plan* plan);
  Status write_linear(uint32_t waypoint_count, float execution_scale, Plan* plan);
  void measure_ddim_step_cost();
  void learn_ddim_step_cost(uint64_t elapsed_us, uint32_t network_calls, uint32_t candidates);
  uint64_t now_us() const { return clock_ == nullptr ? 0 : clock_->now_us(); }

  PlannerPack pack_;
  QuantizedMlp tdr_;
  QuantizedMlp denoiser_;
  RouteSearch search_;
  EdgeBlocks blocks_;
  CompositionalSampler sampler_;
  PlannerConfig config_;
  const Clock* clock_ = nullptr;
  Arena* arena_ = nullptr;
  float coverage_radius_ = 0.0f;
  Span<float> embeddings_;      // 2 x tdr_dim
  Span<float> route_states_;    // (V + 2) x state_dim
  Span<float> route_cost_;      // V + 2: cumulative TDR cost along the route
  uint32_t route_size_ = 0;     // the last plan's route (kept for the next request's feedback)
  Span<float> knots_;           // plan knots x state_dim (normalised)
  Span<float> trajectory_;      // max steps x state_dim
  Span<float> times_;           // max steps
  Span<Waypoint> waypoint_storage_;
  Span<Waypoint> waypoint_norm_storage_;
  BoundedVector<Waypoint> waypoints_;
  uint32_t max_steps_ = 0;
  uint64_t row_cost_ns_ = 0;  // predicted cost of one denoiser row (batch element), ns
  bool configured_ = false;
};

}  // namespace xd::planners
