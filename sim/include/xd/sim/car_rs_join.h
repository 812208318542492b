// The graph-rs baseline's plan shape (host side): consecutive route poses joined by shortest
// Reeds-Shepp curves (OMPL's ReedsSheppStateSpace), with no collision check (the planner has
// no map, so neither has its baseline), then timed at the route's own pace.
//
// Cost: one closed-form Reeds-Shepp solve per leg (microseconds) and one state per env step.
// Allocates (host only). Never throws.
#pragma once
#include <stdint.h>

#include <vector>

#include "xd/sim/car_expert.h"
#include "xd/sim/car_footprint.h"
#include "xd/sim/maze_layout.h"

namespace xd::sim {

// The shortest Reeds-Shepp curve from a to b at turning_radius_m (> 0) as pieces (arcs of
// curvature +-1/radius and straights; negative length in reverse). Empty for a == b.
CarPath reeds_shepp_leg(const CarPose& a, const CarPose& b, double turning_radius_m);

// Timed states (planners::kCarStateDim floats each, *states cleared first) along the legs
// poses[i] -> poses[i+1] (count >= 1 poses), leg i driven at constant speed from env step
// times_env_steps[i] to times_env_steps[i+1] (non-decreasing; the first is 0). One state per
// env step from 0 to ceil(last time), the last one the final pose at rest; v is the leg's
// length over its duration, negative on reversing pieces. A leg of zero duration is jumped.
// Returns the number of states, 0 for bad input (count 0, a non-finite value, unordered
// times, radius <= 0).
uint32_t reeds_shepp_timed_states(const CarPose* poses, const float* times_env_steps, uint32_t count,
                                  double turning_radius_m, std::vector<float>* states);

// Whether the body grown by margin_m stays clear of the walls along the whole shortest
// Reeds-Shepp curve from a to b at turning_radius_m, checked at both ends and every step_m
// (> 0) along the curve. The graph builder's offline, map-aware edge check for car packs (the
// planner onboard never sees the map). Cost: one closed-form solve and length / step_m body
// tests. False for bad input (non-finite poses, radius or step <= 0).
bool reeds_shepp_leg_clear(const MazeLayout& layout, const planners::CarModel& model, const CarPose& a,
                           const CarPose& b, double turning_radius_m, double margin_m, double step_m);

}  // namespace xd::sim
