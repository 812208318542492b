#include "xd/planners/multi_agent_planner.h"

#include <string.h>

#include "numeric.h"

namespace xd::planners {
namespace {

uint32_t max_plan_steps(const PackMeta& meta, uint32_t max_segments) {
  return (CompositionalSampler::plan_knots(meta, max_segments) - 1) * meta.knot_stride_env_steps + 1;
}

// The largest TDR-pace horizon the single planner can denoise, in env steps.
float max_horizon_env_steps(const PackMeta& m, uint32_t max_segments) {
  WaypointParams geometry;
  geometry.segment_stride_env_steps = m.segment_env_steps - m.overlap_env_steps;
  geometry.segment_last_env_step = (m.segment_knots - 1) * m.knot_stride_env_steps;
  return horizon_env_steps(geometry, max_segments);
}

}  // namespace

const char* multi_agent_method_name(MultiAgentMethod method) {
  switch (method) {
    case MultiAgentMethod::kPrioritized: return "pp-xdiffuser";
    case MultiAgentMethod::kIndependentXDiffuser: return "xdiffuser";
    case MultiAgentMethod::kIndependentCd: return "cd";
  }
  return "unknown";
}

Status MultiAgentPlanner::arena_bytes(ByteSpan pack_bytes, const MultiAgentConfig& config, size_t* bytes) {
  if (bytes == nullptr) return Status::kInvalidArgument;
  PlannerPack pack;
  XD_RETURN_IF_ERROR(pack.open(pack_bytes));
  size_t single = 0, tdr = 0;
  XD_RETURN_IF_ERROR(Planner::arena_bytes(pack_bytes, config.planner, &single));
  const uint32_t a = config.prioritized.max_agents;
  XD_RETURN_IF_ERROR(QuantizedMlp::arena_bytes(pack.tdr_network(), 2 * a, &tdr));
  const PackMeta& m = pack.meta();
  const size_t steps = max_plan_steps(m, config.planner.max_segments);
  *bytes = single + tdr + PrioritizedPlanner::arena_bytes(pack.graph(), config.prioritized) +
           sizeof(float) * (2 * size_t{a} * m.tdr_dim + 2 * size_t{a} * m.state_dim + size_t{a} * steps * m.state_dim) +
           sizeof(Waypoint) * size_t{a} * config.planner.max_waypoints + sizeof(AgentPlan) * a + a +
           sizeof(uint32_t) * a + sizeof(AgentQuery) * a + 16 * 16;
  return Status::kOk;
}

Status MultiAgentPlanner::configure(ByteSpan pack_bytes, Arena& arena, const MultiAgentConfig& config,
                                    const Clock* clock) {
  configured_ = false;
  XD_RETURN_IF_ERROR(pack_.open(pack_bytes));
  const PackMeta& m = pack_.meta();
  const uint32_t a = config.prioritized.max_agents;
  if (a == 0 || m.state_dim < 2 || m.state_dim > kMaxWaypointStateDim || config.planner.max_segments == 0 ||
      config.planner.max_segments > kMaxSegments) {
    return Status::kInvalidArgument;
  }
  config_ = config;
  clock_ = clock;
  state_dim_ = m.state_dim;
  max_steps_ = max_plan_steps(m, config.planner.max_segments);
  XD_RETURN_IF_ERROR(tdr_.configure(pack_.tdr_network(), arena, 2 * a));
  if (tdr_.input_dim() != m.state_dim || tdr_.output_dim() != pack_.graph().embed_dim) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(prioritized_.configure(pack_.graph(), arena, config.prioritized));
  XD_RETURN_IF_ERROR(arena.persistent_array(2 * size_t{a} * m.tdr_dim, &embeddings_));
  XD_RETURN_IF_ERROR(arena.persistent_array(2 * size_t{a} * m.state_dim, &normalized_));
  XD_RETURN_IF_ERROR(arena.persistent_array(size_t{a} * max_steps_ * m.state_dim, &states_));
  XD_RETURN_IF_ERROR(arena.persistent_array(size_t{a} * config.planner.max_waypoints, &waypoints_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &plans_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &victim_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &rank_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &queries_));
  for (AgentPlan& p : plans_) p = AgentPlan{};
  XD_RETURN_IF_ERROR(planner_.configure(pack_bytes, arena, config.planner, clock));  // seals the arena
  configured_ = true;
  return Status::kOk;
}

bool MultiAgentPlanner::is_parked(const MultiAgentRequest& request, uint32_t a) {
  return !request.parked.empty() && request.parked[a] != 0;
}

// A parked agent's plan: its start, held (the pairwise check holds every plan's last state).
void MultiAgentPlanner::park(uint32_t a, const MultiAgentRequest& request) {
  float* dst = states_.data() + size_t{a} * max_steps_ * state_dim_;
  memcpy(dst, request.starts.data() + size_t{a} * state_dim_, sizeof(float) * state_dim_);
  plans_[a].outcome = PlanOutcome::kExact;
  plans_[a].parked = true;
  plans_[a].steps = 1;
  plans_[a].states = Span<const float>(dst, state_dim_);
}

void MultiAgentPlanner::copy_plan(uint32_t a, const Plan& plan) {
  AgentPlan& out = plans_[a];
  float* dst = states_.data() + size_t{a} * max_steps_ * state_dim_;
  const uint32_t steps = plan.steps < max_steps_ ? plan.steps : max_steps_;
  memcpy(dst, plan.states.data(), sizeof(float) * steps * state_dim_);
  out.outcome = plan.outcome;
  out.steps = steps;
  out.states = Span<const float>(dst, size_t{steps} * state_dim_);
}

Status MultiAgentPlanner::plan(const MultiAgentRequest& request, const Budget& budget, MultiAgentStats* stats) {
  if (stats == nullptr) return Status::kInvalidArgument;
  *stats = MultiAgentStats{};
  if (!configured_) return Status::kNotConfigured;
  const uint32_t n = request.agents;
  if (n == 0 || n > config_.prioritized.max_agents || request.starts.size() != size_t{n} * state_dim_ ||
      request.goals.size() != size_t{n} * state_dim_ || !(request.steps_per_tdr > 0.0f) ||
      !detail::is_finite(request.steps_per_tdr) || request.waypoint_interval_quanta == 0 ||
      !(request.check_delta_m > 0.0f) || !(request.check_delta_m <= request.search.delta_m) ||
      !(request.repair_guidance >= 0.0f) || (!request.parked.empty() && request.parked.size() != n)) {
    return Status::kInvalidArgument;
  }
  for (uint32_t a = 0; a < n; ++a) {
    plans_[a] = AgentPlan{};
    rank_[a] = a;  // the independent methods have no priorities: index order
  }
  const uint64_t t_begin = now_us();
  const Status s = request.method == MultiAgentMethod::kPrioritized ? plan_prioritized(request, budget, stats)
                                                                     : plan_independent(request, budget, stats);
  XD_RETURN_IF_ERROR(s);
  const uint64_t t_check = now_us();
  stats->conflicting_pairs_left = find_conflicts(n, request.check_delta_m, &stats->min_separation_m);
  for (uint32_t a = 0; a < n; ++a) victim_[a] = 0;
  stats->check_us += now_us() - t_check;
  stats->total_us = now_us() - t_begin;
  return Status::kOk;
}

Status MultiAgentPlanner::plan_independent(const MultiAgentRequest& request, const Budget& budget,
                                           MultiAgentStats* stats) {
  PlanRequest single = request.single;
  single.method = request.method == MultiAgentMethod::kIndependentCd ? Method::kCompositionalDiffusion
                                                                     : Method::kXDiffuser;
  for (uint32_t a = 0; a < request.agents; ++a) {
    if (is_parked(request, a)) {
      park(a, request);
      continue;
    }
    memcpy(single.start, request.starts.data() + size_t{a} * state_dim_, sizeof(float) * state_dim_);
    memcpy(single.goal, request.goals.data() + size_t{a} * state_dim_, sizeof(float) * state_dim_);
    single.seed = request.seed * 1000003ull + a;
    Plan plan;
    XD_RETURN_IF_ERROR(planner_.plan(single, budget, &plan));
    copy_plan(a, plan);
    stats->search_us += plan.stats.search_us + plan.stats.insert_us;
    stats->denoise_us += plan.stats.denoise_us;
  }
  return Status::kOk;
}

// Timed waypoints of one search path: every `interval` quanta and at the arrival, then the
// goal repeated every `interval` quanta to the end of the agent's horizon (it parks there).
uint32_t MultiAgentPlanner::make_waypoints(uint32_t a, const AgentPath& path, float steps_per_quantum,
                                           uint32_t interval) {
  const uint32_t capacity = config_.planner.max_waypoints;
  Waypoint* out = waypoints_.data() + size_t{a} * capacity;
  const PackMeta& m = pack_.meta();
  WaypointParams geometry;
  geometry.segment_stride_env_steps = m.segment_env_steps - m.overlap_env_steps;
  geometry.segment_last_env_step = (m.segment_knots - 1) * m.knot_stride_env_steps;
  const float arrival_env = static_cast<float>(path.arrival_quanta) * steps_per_quantum;
  uint32_t segments = 1;
  while (segments < config_.planner.max_segments && horizon_env_steps(geometry, segments) < arrival_env) ++segments;
  const float horizon = horizon_env_steps(geometry, segments);
  uint32_t count = 0;
  for (uint32_t t = 0;; t += interval) {
    const uint32_t q = t < path.arrival_quanta ? t : path.arrival_quanta;
    const float time = static_cast<float>(t) * steps_per_quantum;
    if (count == capacity || (t > path.arrival_quanta && time > horizon)) break;
    Waypoint w{};
    memcpy(w.state, path.states.data() + size_t{q} * state_dim_, sizeof(float) * state_dim_);
    w.time_tdr = static_cast<float>(t);  // in quanta here
    w.time_env_steps = time > horizon ? horizon : time;
    out[count++] = w;
    if (t < path.arrival_quanta && t + interval > path.arrival_quanta && count < capacity) {
      Waypoint g{};  // the arrival itself, off the interval grid
      memcpy(g.state, path.states.data() + size_t{path.arrival_quanta} * state_dim_, sizeof(float) * state_dim_);
      g.time_tdr = static_cast<float>(path.arrival_quanta);
      g.time_env_steps = arrival_env;
      out[count++] = g;
    }
  }
  plans_[a].waypoints = Span<const Waypoint>(out, count);
  return count;
}

Status MultiAgentPlanner::denoise(uint32_t a, const MultiAgentRequest& request, float guidance, uint64_t seed,
                                  const Budget& budget) {
  PlanRequest single = request.single;
  memcpy(single.start, request.starts.data() + size_t{a} * state_dim_, sizeof(float) * state_dim_);
  memcpy(single.goal, request.goals.data() + size_t{a} * state_dim_, sizeof(float) * state_dim_);
  single.seed = seed;
  single.guidance_scale = guidance;
  single.segments = 0;  // the fewest covering the waypoints
  Plan plan;
  XD_RETURN_IF_ERROR(planner_.plan_along(single, plans_[a].waypoints, budget, &plan));
  const SearchOutcome search = plans_[a].search;
  const RepairLevel repair = plans_[a].repair;
  const Span<const Waypoint> waypoints = plans_[a].waypoints;
  const uint32_t arrival = plans_[a].arrival_env_steps;
  copy_plan(a, plan);
  plans_[a].search = search;
  plans_[a].repair = repair;
  plans_[a].waypoints = waypoints;
  plans_[a].arrival_env_steps = arrival;
  if (search == SearchOutcome::kApproximate && plans_[a].outcome == PlanOutcome::kExact) {
    plans_[a].outcome = PlanOutcome::kApproximate;  // its path ignores the higher-priority agents
  }
  return Status::kOk;
}

// Level-2 repair: the search path itself, one state per env step (linear between quanta).
void MultiAgentPlanner::write_search_path(uint32_t a, const AgentPath& path, float steps_per_quantum) {
  float* dst = states_.data() + size_t{a} * max_steps_ * state_dim_;
  float steps_f = static_cast<float>(path.arrival_quanta) * steps_per_quantum;
  uint32_t steps = static_cast<uint32_t>(steps_f);
  if (static_cast<float>(steps) < steps_f) ++steps;
  ++steps;
  if (steps > max_steps_) steps = max_steps_;
  for (uint32_t i = 0; i < steps; ++i) {
    float q = static_cast<float>(i) / steps_per_quantum;
    if (q > static_cast<float>(path.arrival_quanta)) q = static_cast<float>(path.arrival_quanta);
    uint32_t k = static_cast<uint32_t>(q);
    if (k >= path.arrival_quanta) k = path.arrival_quanta == 0 ? 0 : path.arrival_quanta - 1;
    const uint32_t k1 = path.arrival_quanta == 0 ? 0 : k + 1;
    const float u = path.arrival_quanta == 0 ? 0.0f : q - static_cast<float>(k);
    for (uint32_t d = 0; d < state_dim_; ++d) {
      const float s0 = path.states[size_t{k} * state_dim_ + d], s1 = path.states[size_t{k1} * state_dim_ + d];
      dst[size_t{i} * state_dim_ + d] = s0 + u * (s1 - s0);
    }
  }
  plans_[a].steps = steps;
  plans_[a].states = Span<const float>(dst, size_t{steps} * state_dim_);
  plans_[a].repair = RepairLevel::kSearchPath;
  plans_[a].outcome = path.outcome == SearchOutcome::kExact ? PlanOutcome::kExact : PlanOutcome::kApproximate;
}

// Pairs closer than delta at some env step (plans held at their last state). Marks in victim_
// the agent of each pair to repair: the lower-priority one unless it has no repair left.
uint32_t MultiAgentPlanner::find_conflicts(uint32_t n, float delta_m, float* min_separation) {
  uint32_t longest = 0;
  for (uint32_t a = 0; a < n; ++a) longest = plans_[a].steps > longest ? plans_[a].steps : longest;
  const float delta_sq = delta_m * delta_m;
  float min_sq = 3.0e38f;
  uint32_t pairs = 0;
  for (uint32_t a = 0; a < n; ++a) {
    victim_[a] = 0;
  }
  for (uint32_t a = 0; a < n; ++a) {
    if (plans_[a].steps == 0) continue;
    for (uint32_t b = a + 1; b < n; ++b) {
      if (plans_[b].steps == 0) continue;
      bool conflict = false;
      for (uint32_t i = 0; i < longest; ++i) {
        const float* pa = plans_[a].states.data() + size_t{i < plans_[a].steps ? i : plans_[a].steps - 1} * state_dim_;
        const float* pb = plans_[b].states.data() + size_t{i < plans_[b].steps ? i : plans_[b].steps - 1} * state_dim_;
        const float dx = pa[0] - pb[0], dy = pa[1] - pb[1];
        const float d_sq = dx * dx + dy * dy;
        if (d_sq < min_sq) min_sq = d_sq;
        conflict = conflict || d_sq < delta_sq;
      }
      if (!conflict) continue;
      ++pairs;
      const uint32_t lower = rank_[a] > rank_[b] ? a : b, higher = lower == a ? b : a;
      const bool lower_repairable = !plans_[lower].parked && plans_[lower].repair != RepairLevel::kSearchPath;
      victim_[lower_repairable ? lower : higher] = 1;
    }
  }
  *min_separation = min_sq < 3.0e38f ? static_cast<float>(det_sqrt(min_sq)) : 0.0f;
  return pairs;
}

Status MultiAgentPlanner::plan_prioritized(const MultiAgentRequest& request, const Budget& budget,
                                           MultiAgentStats* stats) {
  const uint32_t n = request.agents, dim = state_dim_, e = pack_.meta().tdr_dim;
  const uint64_t t_begin = now_us();
  // One TDR batch: starts then goals.
  for (uint32_t a = 0; a < n; ++a) {
    pack_.normalize(request.starts.data() + size_t{a} * dim, normalized_.data() + size_t{a} * dim);
    pack_.normalize(request.goals.data() + size_t{a} * dim, normalized_.data() + size_t{n + a} * dim);
  }
  XD_RETURN_IF_ERROR(tdr_.run(normalized_.data(), embeddings_.data(), 2 * n, request.single.precision));
  for (uint32_t a = 0; a < n; ++a) {
    queries_[a] = AgentQuery{request.starts.data() + size_t{a} * dim, request.goals.data() + size_t{a} * dim,
                             embeddings_.data() + size_t{a} * e, embeddings_.data() + size_t{n + a} * e,
                             is_parked(request, a)};
  }
  const float steps_per_quantum = request.steps_per_tdr * request.search.quantum_tdr;
  stats->steps_per_quantum = steps_per_quantum;
  PrioritizedParams search = request.search;
  search.seed = request.seed;
  if (search.horizon_quanta == 0) {
    const float longest = max_horizon_env_steps(pack_.meta(), config_.planner.max_segments) / steps_per_quantum;
    search.horizon_quanta = longest < static_cast<float>(config_.prioritized.max_horizon_quanta)
                                ? static_cast<uint32_t>(longest)
                                : config_.prioritized.max_horizon_quanta;
    if (search.horizon_quanta == 0) return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(prioritized_.plan(Span<const AgentQuery>(queries_.data(), n), search, budget, &stats->search));
  for (uint32_t p = 0; p < n; ++p) rank_[stats->search.order[p]] = p;
  const uint64_t t_searched = now_us();
  stats->search_us = t_searched - t_begin;

  for (uint32_t a = 0; a < n; ++a) {
    const AgentPath& path = prioritized_.path(a);
    plans_[a].search = path.outcome;
    if (is_parked(request, a)) {
      park(a, request);
      continue;
    }
    if (path.states.empty()) {
      // No path (invalid, unreachable or out of budget): the agent stays where it is.
      plans_[a].outcome = path.outcome == SearchOutcome::kInvalidGoal    ? PlanOutcome::kInvalidGoal
                          : path.outcome == SearchOutcome::kInvalidStart ? PlanOutcome::kInvalidStart
                          : path.outcome == SearchOutcome::kUnreachable  ? PlanOutcome::kUnreachable
                                                                         : PlanOutcome::kTimeout;
      continue;
    }
    plans_[a].arrival_env_steps = static_cast<uint32_t>(static_cast<float>(path.arrival_quanta) * steps_per_quantum);
    (void)make_waypoints(a, path, steps_per_quantum, request.waypoint_interval_quanta);
    XD_RETURN_IF_ERROR(denoise(a, request, request.single.guidance_scale, request.seed * 1000003ull + a, budget));
  }
  const uint64_t t_denoised = now_us();
  stats->denoise_us = t_denoised - t_searched;

  // Pairwise check and repair.
  float min_separation = 0.0f;
  for (uint32_t round = 0; round <= 2 * n; ++round) {
    const uint64_t t_check = now_us();
    const uint32_t pairs = find_conflicts(n, request.check_delta_m, &min_separation);
    stats->check_us += now_us() - t_check;
    if (round == 0) stats->conflicting_pairs_first = pairs;
    if (pairs == 0) break;
    bool repaired = false;
    for (uint32_t a = 0; a < n; ++a) {
      if (victim_[a] == 0 || plans_[a].parked || plans_[a].repair == RepairLevel::kSearchPath) continue;
      repaired = true;
      const uint64_t t_repair = now_us();
      if (plans_[a].repair == RepairLevel::kNone && request.redenoise_repairs) {
        plans_[a].repair = RepairLevel::kRedenoised;
        ++stats->redenoised;
        XD_RETURN_IF_ERROR(denoise(a, request, request.repair_guidance, request.seed * 1000003ull + 7919ull * (round + 1) + a,
                                   budget));
      } else {
        ++stats->search_path_fallbacks;
        write_search_path(a, prioritized_.path(a), steps_per_quantum);
      }
      stats->denoise_us += now_us() - t_repair;
    }
    if (!repaired) break;  // only approximate paths are left in conflict
  }
  return Status::kOk;
}

}  // namespace xd::planners
