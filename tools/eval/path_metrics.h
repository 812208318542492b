// Metrics of an executed path that success alone does not show (host only).
#pragma once
#include <stdint.h>

#include <vector>

#include "xd/sim/vec2.h"

namespace xd::eval {

// Mean squared jerk of a path sampled every dt_s seconds: the mean over interior samples of
// |x(t+2) - 3 x(t+1) + 3 x(t) - x(t-1)|^2 / dt^6, in m^2/s^6. 0 for fewer than 4 samples.
// A smooth trajectory has low jerk; tracking a piecewise-linear reference (sharp corners at
// every waypoint) has high jerk at each corner.
double mean_squared_jerk(const std::vector<sim::Vec2>& path, double dt_s);

// How many knots of a plan turn tighter than a car can. A knot's curvature is the Menger
// curvature of its position and its neighbours' (4 x triangle area / product of the sides,
// 1/m): exact for three points on a circle, 0 on a line. Knots with a neighbour closer than
// min_spacing_m are not counted (at rest the direction is undefined), nor knots where the
// travel direction turns by more than 90 degrees: those are cusps (a gear change, which the
// car can do), counted apart. states: steps x dim floats, x and y first.
struct KnotCurvature {
  uint64_t knots = 0;  // knots with both neighbours far enough, not cusps
  uint64_t sharp = 0;  // of those, curvature > max_curvature_per_m
  uint64_t cusps = 0;  // knots where the direction of travel reverses
};
KnotCurvature sharp_knots(const float* states, uint32_t steps, uint32_t dim, double max_curvature_per_m,
                          double min_spacing_m = 0.02);

// The Menger curvature (1/m) of three points; 0 if two coincide.
double menger_curvature_per_m(sim::Vec2 a, sim::Vec2 b, sim::Vec2 c);

}  // namespace xd::eval
