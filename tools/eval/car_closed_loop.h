// Closed-loop evaluation of a planner on the car in the Box2D maze: the point maze's loop
// (closed_loop.h: the same PlanFollower, replanning rules and bookkeeping) with the car world
// as the vehicle and PlanFollower::car_command as its control law, one env step per plan
// state. Success: the rear axle within 1 m of the goal position, any heading. Host-only.
//
// The baselines' plans are reshaped on the host after the planner's graph-only plan (the
// planner itself has one shape per method and never sees the map):
//   kAsPlanned     the planner's plan as it is (xdiffuser, cd)
//   kGraphHeading  the graph-only plan's positions, heading from the direction of travel and a
//                  forward speed of the distance to the next state (the paper's graph-only)
//   kReedsShepp    consecutive route states (the start, the route's graph vertices, the goal:
//                  Plan::route_states, heading included) joined by Reeds-Shepp curves at a
//                  turning radius (the car's minimum by default), no collision check, each state
//                  reached when the graph-only plan passes it (sim/car_rs_join.h)
#pragma once
#include <functional>
#include <vector>

#include "closed_loop.h"

namespace xd::eval {

enum class CarPlanShape { kAsPlanned, kGraphHeading, kReedsShepp };

// The car's minimum turning radius; plan knots tighter than this by more than 1 % count as
// sharp (a Reeds-Shepp arc of exactly this radius, sampled in float, measures up to ~0.1 %
// above it and must not count).
constexpr double kCarMinTurningRadius_m = 2.0;
constexpr double kSharpCurvature_per_m = 1.01 / kCarMinTurningRadius_m;

// The heading of the goal state the planner embeds (at rest at the goal position): away_rad
// (facing away from the start) if accepted(away_rad), else the first accepted heading in steps
// of 22.5 degrees alternating either side of away_rad up to facing the start, else away_rad.
// Any other heading than facing away asks the car to turn at the goal, which a corridor may not
// allow; the episode's `accepted` asks the planner (a graph-only plan not refused as
// kInvalidGoal). At most 16 calls of accepted.
float car_goal_heading(float away_rad, const std::function<bool(float heading_rad)>& accepted);

// problem.start_heading_rad is the start heading (has_start_heading or not). The body must be
// free at the start (see car_problem_error); otherwise result.error says so.
EpisodeResult run_car_episode(planners::Planner& planner, const sim::MazeLayout& layout,
                              const sim::Problem& problem, const EpisodeConfig& config, CarPlanShape shape,
                              const Clock& clock);

// A plan reshaped as `shape` says into host storage (states and times owned here; plan views
// them, so the struct must not be copied while followed).
struct ShapedCarPlan {
  std::vector<float> states, times_s;
  planners::Plan plan;
};
// False (and *out left with no steps) when the shape cannot be made (no route, bad states).
// rs_radius_m: kReedsShepp's join radius (>= the car's minimum, else the joined curves are
// tighter than it can drive).
bool shape_car_plan(const planners::Plan& in, CarPlanShape shape, ShapedCarPlan* out,
                    double rs_radius_m = kCarMinTurningRadius_m);

// The open-loop figures of one plan against the evaluator's map and the car's top speed: how
// many states put the rear axle inside a wall, how many steps between consecutive states are
// longer than max_speed_mps x 0.1 s (+1 %).
struct PlanFeasibility {
  uint64_t states = 0, in_wall = 0, too_fast = 0;
};
PlanFeasibility plan_feasibility(const sim::MazeLayout& layout, const planners::Plan& plan,
                                 float max_speed_mps);

// "" if the car can stand at the start (finite, heading given, body off every wall) and the
// goal is a free point of the maze, else what is wrong.
std::string car_problem_error(const sim::MazeLayout& layout, const sim::Problem& problem);

}  // namespace xd::eval
