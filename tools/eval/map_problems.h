// Random goal-reaching problems on a map (a user's occupancy grid, or any WallMap): start and
// goal drawn uniformly over the map's bounds, each kept only where the point's disk fits with
// margin_m to spare, and a pair kept only when the map-aware optimum between them exists and
// lies in [min_steps, max_steps] (so that an episode of 1000 env steps can succeed).
// Deterministic: the same map, options and seed give the same problems.
// Host only. Cost: one optimum search (milliseconds) per candidate pair.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "optimal_steps.h"
#include "xd/rtcore/status.h"
#include "xd/sim/problem.h"
#include "xd/sim/wall_map.h"

namespace xd::eval {

struct MapProblemOptions {
  uint32_t count = 100;  // 1 .. 100000
  uint64_t seed = 0;
  float clearance_m = 0.7f;  // the point's radius
  float margin_m = 0.1f;     // extra free space around start and goal
  int min_steps = 20;        // optimum bounds, env steps
  int max_steps = 600;
  uint32_t max_draws = 1000000;  // point draws in all before giving up
};

// kInvalidArgument for bad options; kNotFound (with *error) when max_draws run out first,
// e.g. a map whose free places are all closer than min_steps to each other.
Status sample_map_problems(const sim::WallMap& walls, const OptimalSteps& optimum,
                           const MapProblemOptions& options, std::vector<sim::Problem>* out,
                           std::string* error);

}  // namespace xd::eval
