// Closed-loop evaluation of a planner in the Box2D point maze: plan, follow with the daemon's
// PlanFollower through the maze vehicle (sim::MazeVehicle, a hal::Vehicle: PD on the setpoint,
// one env step per plan state), replan on drift, stop at success or after 1000 steps (OGBench
// PointMaze rules, facts §A.4, §B.4-B.6). Host-only; the planner inside is the onboard one, and
// every plan() call is checked for heap allocations.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "xd/hal/vehicle.h"
#include "xd/planners/plan_follower.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/clock.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/problem.h"

namespace xd::eval {

struct EpisodeConfig {
  planners::PlanRequest request;      // method, precision, sampler settings; start/goal/seed set per episode
  uint32_t max_steps = 1000;
  // The daemon's tracking policy and defaults; max_replans is the protocol's (CompDiffuser: 10
  // for giant, 0 for large/medium), set by the caller.
  planners::FollowerParams follower;
  uint64_t deadline_us = 0;           // per plan call; 0 = none (misses are counted, not enforced)
  bool enforce_deadline = false;      // pass the deadline to the planner's Budget
  double car_rs_radius_m = 2.0;       // a car's graph-rs plans: the Reeds-Shepp join radius
};

struct EpisodeResult {
  bool success = false;
  int steps_to_goal = -1;             // env steps until within 1 m of the goal
  planners::PlanOutcome first_outcome = planners::PlanOutcome::kTimeout;
  uint64_t first_plan_hash = 0;       // FNV-1a 64 of the first plan's states (0: no plan)
  std::string error;                  // set when the problem could not be run at all
  uint32_t replans = 0;
  uint32_t resyncs = 0;                   // drifts the follower recovered by re-timing (no plan call)
  std::vector<uint64_t> plan_latency_us;  // one per plan() call
  std::vector<planners::PlanStats> plan_stats;
  uint64_t heap_allocations = 0;      // counted inside plan() calls only
  uint32_t deadline_misses = 0;
  std::vector<sim::Vec2> executed;    // the point's path
  std::vector<sim::Vec2> planned;     // the first plan's states
  std::vector<sim::Vec2> waypoints;   // the first plan's waypoints
  // A car's episode (car_closed_loop.h) also fills these; a point's leaves them empty/0.
  std::vector<float> executed_car;  // (x, y, heading_rad, speed_mps) per env step, from the start
  uint32_t contact_steps = 0;       // env steps a wall stopped the car
  uint32_t reversing_steps = 0;     // env steps ending at v < -0.05 m/s
  uint32_t driven_steps = 0;        // env steps run
  uint64_t plan_knots = 0;          // knots of every plan followed whose curvature was measured
  uint64_t sharp_plan_knots = 0;    // of those, tighter than the car's minimum turning radius
  uint64_t plan_states = 0;         // states of every plan followed (from each plan's start)
  uint64_t plan_states_in_wall = 0;  // of those, with the rear axle inside a wall (the evaluator's map)
  uint64_t plan_steps_too_fast = 0;  // steps between them longer than the car's top speed allows
};

// One plan() call with the episode's bookkeeping: latency, stats, heap allocations counted
// inside the call, deadline misses; on an error status sets result->error and returns a plan
// with no steps.
planners::Plan plan_once(planners::Planner& planner, const planners::PlanRequest& request,
                         const EpisodeConfig& config, const Clock& clock, EpisodeResult* result);

// The world is a maze's or an occupancy map's walls (sim/wall_map.h).
EpisodeResult run_episode(planners::Planner& planner, const sim::WallMap& walls, const sim::Problem& problem,
                          const EpisodeConfig& config, const Clock& clock);
inline EpisodeResult run_episode(planners::Planner& planner, const sim::MazeLayout& layout,
                                 const sim::Problem& problem, const EpisodeConfig& config,
                                 const Clock& clock) {
  return run_episode(planner, layout.wall_map(), problem, config, clock);
}

// Writes the follower's due setpoint at now_us to the vehicle, when it follows a plan (else
// nothing: the vehicle stops by itself once its last setpoint goes stale).
void send_due_setpoint(const planners::PlanFollower& follower, hal::Vehicle& vehicle, uint64_t now_us);

// "" if the point can stand at the problem's start and goal (finite, in the grid, its disk off
// every wall), else what is wrong, e.g. "start (2.00, 2.00) is in a wall".
std::string problem_error(const sim::WallMap& walls, const sim::Problem& problem);
inline std::string problem_error(const sim::MazeLayout& layout, const sim::Problem& problem) {
  return problem_error(layout.wall_map(), problem);
}

// The maze named in a pack's env string ("pointmaze-giant-stitch" -> giant). False if none.
bool maze_of_env(const char* env, sim::MazeKind* kind);

// p in [0, 100] of the values (nearest rank); 0 for none.
double percentile(std::vector<uint64_t> values, double p);

}  // namespace xd::eval
