// The map-aware reference optimum of a car problem, for judging how fast plans execute (what
// tools/eval/optimal_steps.h is for the point maze): the expert (car_expert.h) with the car's
// own limits and a long budget, best of `attempts` plans with different seeds; the path timed
// at the car's top speeds and acceleration (2 m/s forward, 1 m/s reverse, 2 m/s^2); the env
// steps until the rear axle first comes within success_radius_m of the goal.
//
// Approximate from above: a sampling planner's best path, shortened, is near the shortest
// (reversing priced at the forward/reverse speed ratio, cusps at cusp_cost_m), not proven
// optimal, and the profile comes to rest at every cusp and at the goal. The evaluator knows
// the map; the planner never sees this. Host only. Cost: attempts x one expert plan.
#pragma once
#include <stdint.h>

#include "xd/planners/car_model.h"
#include "xd/sim/car_expert.h"
#include "xd/sim/maze_layout.h"

namespace xd::sim {

struct CarReferenceParams {
  uint32_t attempts = 8;
  uint32_t max_iterations = 100000;
  double clearance_m = 0.05;  // the body grown by this must stay off the walls
  double cusp_cost_m = 1.0;
};

// -1 when the start's body (with the clearance) is not free, no goal heading fits, or no
// attempt found a path.
int car_optimal_steps(const MazeLayout& layout, const planners::CarModel& model, const CarPose& start,
                      double goal_x_m, double goal_y_m, float success_radius_m = 1.0f, uint64_t seed = 0,
                      const CarReferenceParams& params = CarReferenceParams());

}  // namespace xd::sim
