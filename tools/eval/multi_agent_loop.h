// Closed-loop multi-agent episodes in the Box2D point maze: one MultiAgentPlanner call plans
// every agent, then all agents run in one world with agent-agent contacts, each following its
// plan with the daemon's PlanFollower driving its maze vehicle (hal::Vehicle), as the
// single-agent eval does (closed_loop.h; no replanning, as the single-agent medium/large
// setting). Success: every agent within 1 m of its goal (at one
// step) within 1000 steps, and no two agents closer than delta = 2 x 0.7 m at any step.
// Host-only; the plan call is the onboard one and is checked for heap allocations.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "xd/planners/multi_agent_planner.h"
#include "xd/planners/plan_follower.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/random.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/problem.h"

namespace xd::eval {

struct MultiAgentEpisodeConfig {
  planners::MultiAgentRequest request;  // method and settings; agents, starts, goals, seed per episode
  planners::FollowerParams follower;    // the one tracking policy's defaults (max_replans unused)
  uint32_t max_steps = 1000;
  float delta_m = 1.4f;                 // success needs every pair >= delta at every step
  float contact_m = 1.423f;             // centres this close = the Box2D disks touch (2 x 0.7065 + skin)
};

struct MultiAgentEpisodeResult {
  bool success = false;
  bool all_reached = false;             // every agent within 1 m of its goal at one step
  int steps_to_all = -1;                // that step (the makespan), -1 if never
  std::vector<int> first_arrival;       // per agent: first step within 1 m, -1 if never
  float min_distance_m = 1e30f;         // closest approach of any pair over the episode
  int min_distance_step = -1;
  int min_pair[2] = {-1, -1};
  uint32_t contact_steps = 0;           // steps with some pair touching
  uint32_t delta_violation_steps = 0;   // steps with some pair closer than delta
  uint64_t plan_latency_us = 0;         // the whole multi-agent plan call
  uint64_t heap_allocations = 0;        // inside the plan call
  planners::MultiAgentStats stats;
  std::vector<planners::PlanOutcome> outcomes;
  std::vector<std::vector<sim::Vec2>> executed, planned;
  std::string error;
};

// Start/goal pairs for `agents` agents from the 5 OGBench tasks' cells, with the usual +-1 m
// noise: up to 5 agents get distinct tasks; beyond that, agents start in task goal cells that
// are no task's start and end in task start cells that are no task's goal. Starts are pairwise
// distinct cells, and so are goals. Errors: kOutOfRange (more agents than such cells).
Status sample_multi_agent_problems(sim::MazeKind maze, uint32_t agents, Pcg32& rng, std::vector<sim::Problem>* out);

MultiAgentEpisodeResult run_multi_agent_episode(planners::MultiAgentPlanner& planner, const sim::MazeLayout& layout,
                                                const std::vector<sim::Problem>& problems,
                                                const MultiAgentEpisodeConfig& config, uint64_t seed,
                                                const Clock& clock);

}  // namespace xd::eval
