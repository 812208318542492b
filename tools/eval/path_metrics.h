// Metrics of an executed path that success alone does not show (host only).
#pragma once
#include <vector>

#include "xd/sim/vec2.h"

namespace xd::eval {

// Mean squared jerk of a path sampled every dt_s seconds: the mean over interior samples of
// |x(t+2) - 3 x(t+1) + 3 x(t) - x(t-1)|^2 / dt^6, in m^2/s^6. 0 for fewer than 4 samples.
// A smooth trajectory has low jerk; tracking a piecewise-linear reference (sharp corners at
// every waypoint) has high jerk at each corner.
double mean_squared_jerk(const std::vector<sim::Vec2>& path, double dt_s);

}  // namespace xd::eval
