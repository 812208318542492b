// The car-like vehicle: a kinematic bicycle referenced at its rear axle. Shared by the car
// simulator (sim/car_world.h), its expert (sim/car_expert.h) and the onboard tracker
// (car_tracker.h), so that all three use one set of limits.
//
//   x' = v cos psi,  y' = v sin psi,  psi' = v tan(delta) / wheelbase,  v' = a
//
// Controls: acceleration a (|a| <= max_accel) and steering angle delta (|delta| <= max_steer,
// atan(0.5): a 2.0 m minimum turning radius with the 1.0 m wheelbase). Speed stays within
// [min_speed, max_speed]: reverse is allowed, and slower.
//
// A car's state in plans, datasets and graphs is kCarStateDim floats (x, y, cos psi, sin psi, v)
// in metres and m/s: the heading as a unit vector, so that it has no wrap-around at +-pi for
// the per-dimension normaliser and for linear interpolation between knots.
#pragma once
#include <stdint.h>

namespace xd::planners {

struct CarModel {
  float wheelbase_m = 1.0f;
  float max_steer_rad = 0.463647609f;  // atan(0.5)
  float max_accel_mps2 = 2.0f;
  float min_speed_mps = -1.0f;
  float max_speed_mps = 2.0f;
  // Body: a length x width rectangle; the rear axle sits rear_overhang_m ahead of the rear
  // bumper, on the centre line (so the front axle is 0.1 m behind the front bumper).
  float length_m = 1.2f;
  float width_m = 0.6f;
  float rear_overhang_m = 0.1f;
};

enum CarStateIndex : uint32_t { kCarX = 0, kCarY = 1, kCarCos = 2, kCarSin = 3, kCarSpeed = 4 };
constexpr uint32_t kCarStateDim = 5;

struct CarControl {
  float accel_mps2 = 0.0f;
  float steer_rad = 0.0f;  // positive: turning left (counter-clockwise)
};

}  // namespace xd::planners
