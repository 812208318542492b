// Planner: the XDiffuser plan call on one planner pack (paper §4), and its two baselines.
//
//   configure(pack bytes, arena, config)  validates the pack, carves every buffer from the
//                                         arena, then seals it. Not real-time.
//   plan(request, budget, &plan)          real-time: no heap, no exceptions, bounded by the
//                                         budget; reusable for any number of plans.
//
// One plan call, for Method::kXDiffuser:
//   1. validate start/goal (finite, inside the data's normaliser range, near graph vertices)
//   2. embed both with the int8 TDR encoder; insert them into the graph by kNN
//   3. budgeted A* -> route; cumulative TDR cost -> timed waypoints (every delta t, dilated to K segments)
//   4. guided compositional DDIM on the int8 denoiser (K segments, one sample by default)
//   5. knots -> one state per env step (linear between knots), ready for the PD tracker
// Method::kCompositionalDiffusion skips 2-3 and guidance, with best-of-N (CompDiffuser);
// Method::kGraphOnly skips 4: the route's waypoints are linearly interpolated in time.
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
  kApproximate,   // a plan toward the nearest reachable point (budget ran out in search, or
                  // the denoiser was cut short by the deadline)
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
};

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
  HorizonMode horizon = HorizonMode::kFixedSegments;
  uint32_t segments = 0;             // 0: the pack's default K
  float steps_per_tdr_unit = 1.0f;   // kAdaptive only
  // Sampler.
  uint32_t ddim_steps = 0;           // 0: the pack's default
  float guidance_scale = 0.8f;       // eta in [0, 1] of the waypoint guidance (xdiffuser only)
  uint32_t candidates = 1;           // N (cd defaults to 40 in the tools)
  bool prev_chunk_updated = false;   // see SamplerParams
};

struct PlanStats {
  uint64_t validate_us = 0, insert_us = 0, search_us = 0, waypoints_us = 0, denoise_us = 0, total_us = 0;
  SearchOutcome search = SearchOutcome::kExact;
  uint32_t expansions = 0;
  uint32_t route_vertices = 0;
  float route_cost_tdr = 0.0f;
  uint32_t waypoints = 0;
  uint32_t segments = 0;
  uint32_t network_calls = 0;
  uint32_t ddim_steps_done = 0;
  float overlap_mse = 0.0f;
};

// A plan: one state per env step from the start (index 0) to the goal, with nominal times.
// Views into the planner's arena: valid until the next plan() call.
struct Plan {
  PlanOutcome outcome = PlanOutcome::kTimeout;
  uint32_t steps = 0;                  // states in the trajectory
  uint32_t state_dim = 0;
  Span<const float> states;            // steps x state_dim
  Span<const float> times_s;           // steps: nominal time of each state (0.1 s per env step)
  Span<const Waypoint> waypoints;      // the guidance waypoints (raw states)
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
  // only for misuse (kNotConfigured, a null plan, request parameters out of range).
  Status plan(const PlanRequest& request, const Budget& budget, Plan* plan);

  const PlannerPack& pack() const { return pack_; }
  float coverage_radius() const { return coverage_radius_; }
  size_t arena_high_water_bytes() const { return arena_ == nullptr ? 0 : arena_->high_water_bytes(); }
  bool configured() const { return configured_; }

 private:
  PlanOutcome check_state(const float* state, bool is_start) const;
  Status embed(const float* state, float* embedding, Precision precision);
  Status write_trajectory(Span<const float> knots_norm, uint32_t knot_count, Plan* plan);
  Status write_linear(uint32_t waypoint_count, Plan* plan);
  uint64_t now_us() const { return clock_ == nullptr ? 0 : clock_->now_us(); }

  PlannerPack pack_;
  QuantizedMlp tdr_;
  QuantizedMlp denoiser_;
  RouteSearch search_;
  CompositionalSampler sampler_;
  PlannerConfig config_;
  const Clock* clock_ = nullptr;
  Arena* arena_ = nullptr;
  float coverage_radius_ = 0.0f;
  Span<float> embeddings_;      // 2 x tdr_dim
  Span<float> route_states_;    // (V + 2) x state_dim
  Span<float> knots_;           // plan knots x state_dim (normalised)
  Span<float> trajectory_;      // max steps x state_dim
  Span<float> times_;           // max steps
  Span<Waypoint> waypoint_storage_;
  Span<Waypoint> waypoint_norm_storage_;
  BoundedVector<Waypoint> waypoints_;
  uint32_t max_steps_ = 0;
  bool configured_ = false;
};

}  // namespace xd::planners
