// MultiAgentPlanner: PP-XDiffuser (paper §5 MAPF) and its two naive baselines on one
// single-agent planner pack.
//
//   kPrioritized (pp-xdiffuser): embed every start and goal with the int8 TDR encoder,
//     PrioritizedPlanner on the pack's graph (space-time A*, reservations, restarts), each
//     agent's timed path -> temporal waypoints every waypoint_interval_quanta, waits kept as
//     repeated positions at increasing times, parked at the goal to the end of its horizon ->
//     that agent's guided compositional denoiser (Planner::plan_along, the same weights).
//     One common pace maps quanta to env steps for every agent (steps_per_tdr x quantum_tdr),
//     so the agents' plans share one clock. Then every pair of plans is checked at every env
//     step against check_delta_m, and conflicts are repaired (below).
//   kIndependentXDiffuser / kIndependentCd: Planner::plan per agent, collisions ignored.
//
// Repair policy (pp only). For each conflicting pair the lower-priority agent is repaired, or
// the other one if the lower has no repair left: level 1 re-denoises it with guidance
// repair_guidance and a new seed; level 2 replaces its plan by its search path itself, linearly
// interpolated at env steps. Search paths are conflict-free against each other in continuous
// time at search delta_m >= check_delta_m, so two level-2 agents never conflict: the loop ends
// after at most 2 x agents rounds with no conflict left among exact agents.
//
// Parked agents (MultiAgentRequest::parked, pp and the naive methods alike): a one-state plan at
// the start, never searched or repaired; pp reserves it for the whole horizon, so the others keep
// their distance (xdiffuserd's fleet parks a vehicle that dropped out this way).
//
// Memory: configure() carves everything from the caller's arena (arena_bytes), configures the
// single-agent Planner last and seals the arena. plan() never allocates. Cost: one TDR batch,
// the prioritized search, one denoise per agent (+ one per level-1 repair), and the pairwise
// check O(agents^2 x steps) per repair round.
#pragma once
#include <stdint.h>

#include "xd/planners/prioritized_planner.h"
#include "xd/planners/quantized_mlp.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

enum class MultiAgentMethod : uint8_t { kPrioritized, kIndependentXDiffuser, kIndependentCd };
const char* multi_agent_method_name(MultiAgentMethod method);  // "pp-xdiffuser", "xdiffuser", "cd"

struct MultiAgentConfig {
  PlannerConfig planner;          // the single-agent planner inside
  PrioritizedConfig prioritized;  // max_agents here bounds every request
};

struct MultiAgentRequest {
  MultiAgentMethod method = MultiAgentMethod::kPrioritized;
  uint32_t agents = 0;            // 1 .. max_agents
  Span<const float> starts;       // agents x state_dim, raw states
  Span<const float> goals;
  uint64_t seed = 0;
  PlanRequest single;             // sampler settings for every agent (start/goal/seed/method ignored)
  PrioritizedParams search;       // quantum, search delta (incl. safety margin), orders; horizon
                                  // 0 = as long as the longest plan (max_segments) allows
  float steps_per_tdr = 2.5f;     // the common pace: env steps per TDR unit, > 0
  uint32_t waypoint_interval_quanta = 2;
  float check_delta_m = 1.8f;     // pairwise check after denoising, <= search.delta_m
  float repair_guidance = 1.0f;   // eta of a level-1 repair
  bool redenoise_repairs = true;  // false: a conflicting agent goes straight to level 2
  Span<const uint8_t> parked;     // empty, or one flag per agent: non-zero = a parked obstacle
                                  // (a vehicle that dropped out): it keeps its start, the others
                                  // keep their distance from it; its goal is ignored
};

enum class RepairLevel : uint8_t { kNone, kRedenoised, kSearchPath };

struct AgentPlan {
  PlanOutcome outcome = PlanOutcome::kTimeout;
  SearchOutcome search = SearchOutcome::kTimeout;  // pp only
  RepairLevel repair = RepairLevel::kNone;
  uint32_t steps = 0;              // env steps of states (one per env step, the last is held)
  Span<const float> states;        // steps x state_dim
  Span<const Waypoint> waypoints;  // pp: the guidance waypoints
  uint32_t arrival_env_steps = 0;  // pp: when its search path parks at the goal
  bool parked = false;             // MultiAgentRequest::parked: one state, its start (kExact)
};

struct MultiAgentStats {
  uint64_t search_us = 0, denoise_us = 0, check_us = 0, total_us = 0;
  PrioritizedStats search;
  uint32_t conflicting_pairs_first = 0;  // after the first denoise, before repairs
  uint32_t redenoised = 0, search_path_fallbacks = 0;
  uint32_t conflicting_pairs_left = 0;   // after repairs (0 for pp unless a path is approximate)
  float min_separation_m = 0.0f;         // over all pairs and env steps of the returned plans
  float steps_per_quantum = 0.0f;
};

class MultiAgentPlanner {
 public:
  static Status arena_bytes(ByteSpan pack, const MultiAgentConfig& config, size_t* bytes);

  // pack: caller-owned, 4-byte aligned, outlives the planner. Errors: the pack's, kInvalidArgument,
  // kArenaFull, kArenaSealed (the arena must not be sealed yet; configure seals it).
  Status configure(ByteSpan pack, Arena& arena, const MultiAgentConfig& config, const Clock* clock = nullptr);

  // Fills stats and agent(0 .. agents - 1). kOk whenever outcomes are determined; errors for
  // misuse (kNotConfigured, kInvalidArgument) and the single planner's errors.
  Status plan(const MultiAgentRequest& request, const Budget& budget, MultiAgentStats* stats);

  const AgentPlan& agent(uint32_t a) const { return plans_[a]; }
  uint32_t max_agents() const { return config_.prioritized.max_agents; }
  uint32_t max_agent_steps() const { return max_steps_; }  // the most states of one agent's plan
  Planner& single() { return planner_; }
  const PlannerPack& pack() const { return pack_; }

 private:
  Status plan_prioritized(const MultiAgentRequest& request, const Budget& budget, MultiAgentStats* stats);
  Status plan_independent(const MultiAgentRequest& request, const Budget& budget, MultiAgentStats* stats);
  Status denoise(uint32_t a, const MultiAgentRequest& request, float guidance, uint64_t seed, const Budget& budget);
  uint32_t make_waypoints(uint32_t a, const AgentPath& path, float steps_per_quantum, uint32_t interval);
  void write_search_path(uint32_t a, const AgentPath& path, float steps_per_quantum);
  void copy_plan(uint32_t a, const Plan& plan);
  static bool is_parked(const MultiAgentRequest& request, uint32_t a);
  void park(uint32_t a, const MultiAgentRequest& request);
  uint32_t find_conflicts(uint32_t agents, float delta_m, float* min_separation);
  uint64_t now_us() const { return clock_ == nullptr ? 0 : clock_->now_us(); }

  PlannerPack pack_;
  QuantizedMlp tdr_;
  PrioritizedPlanner prioritized_;
  Planner planner_;
  MultiAgentConfig config_;
  const Clock* clock_ = nullptr;
  uint32_t max_steps_ = 0, state_dim_ = 0;
  Span<float> embeddings_;        // 2 x max_agents x tdr_dim: starts, then goals
  Span<float> normalized_;        // 2 x max_agents x state_dim
  Span<float> states_;            // max_agents x max_steps x state_dim
  Span<Waypoint> waypoints_;      // max_agents x max_waypoints
  Span<AgentPlan> plans_;         // max_agents
  Span<uint8_t> victim_;          // max_agents
  Span<uint32_t> rank_;           // max_agents: position in the priority order
  Span<AgentQuery> queries_;      // max_agents
  bool configured_ = false;
};

}  // namespace xd::planners
