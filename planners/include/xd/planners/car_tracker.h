// The car's control law: turns a timed plan of car states (car_model.h layout: x, y, cos psi,
// sin psi, v; 0.1 s apart) and the car's own state into acceleration and steering. It is the
// vehicle-model part of PlanFollower (PlanFollower::car_command calls it with the state due
// now); the follower keeps the timing and the replanning rules, which are the same for every
// vehicle.
//
//   gear      from the plan's motion, not its v channel (a learned plan's v need not agree with
//             its positions): the sign of the step from state i to i + 1 (for the last state,
//             the step into it) along state i's heading. A state whose step is below 1 mm
//             (0.01 m/s) is at rest and takes the gear of the latest moving state before it,
//             else of the first after it, else forward; each within search_window states. A
//             run of one gear is a segment; the first state of the next run is the cusp.
//   cusp      the gear changes only once the car has come within cusp_tolerance_m of the cusp
//             (along the previous segment's direction of travel at its end): a car behind a
//             plan that already reverses first finishes the segment it is on. Position alone
//             cannot say whether a cusp was passed (the car leaves it over the line it came in
//             on), so the caller keeps `entered`, the first state of the latest segment the car
//             has entered (0 for a new plan); track_car advances it.
//   steering  pure pursuit, the same law in both gears: the nearest plan state within
//             search_window states of the reference (in its segment), then the first state
//             at least lookahead = max(lookahead_min_m, lookahead_s |v|) away from the rear
//             axle, not past the segment's end; a segment end closer than that is extended
//             along its heading (in the direction of travel). Curvature 2 y / d^2 of that
//             point in the car frame, delta = atan(wheelbase curvature), clamped.
//   speed     the reference state's speed from the motion (its step along its heading over
//             plan_step_s) plus position_gain times the car's lag behind it
//             along the plan's direction of travel, within the gear's speed range; then
//             a = accel_gain (v_target - v), clamped to max_accel.
//
// No clock, no memory of its own (see `entered`), no heap, no libm (atan and sqrt are the
// project's deterministic ones). Cost per call: up to about 3 x search_window distances and
// 2 x search_window gear lookups (each O(1) on a moving state, O(search_window) on a state at
// rest). A plan with fewer than 5 dims or no states brakes.
#pragma once
#include <stdint.h>

#include "xd/planners/car_model.h"
#include "xd/planners/xdiffuser_planner.h"

namespace xd::planners {

struct CarTrackerParams {
  CarModel model;
  float lookahead_min_m = 1.0f;
  float lookahead_s = 0.5f;          // lookahead grows by this many seconds of travel
  float position_gain_per_s = 1.0f;  // m/s of extra speed per metre of lag
  float accel_gain_per_s = 4.0f;     // m/s^2 per m/s of speed error
  float cusp_tolerance_m = 0.3f;
  uint32_t search_window = 30;  // plan states searched either side of the reference
  float plan_step_s = 0.1f;     // time between plan states (one env step)
};

struct CarCommand {
  CarControl control;
  float target_speed_mps = 0.0f;  // the speed loop's target (a vehicle with its own speed loop takes this)
  float curvature_per_m = 0.0f;   // the pursuit arc's, before the steering clamp
  int8_t gear = 1;                // +1 forward, -1 reverse
  uint32_t reference_index = 0;   // the plan state tracked (after the cusp rule)
  uint32_t target_index = 0;      // the pursuit point's plan state
};

// The command that follows `plan` from state `reference` (the state due now), for the car at
// `car` (kCarStateDim floats); *entered as above (in/out). reference is clamped to the plan.
// Invalid parameters are the caller's bug: they are not checked here (check_car_tracker_params is).
CarCommand track_car(const Plan& plan, uint32_t reference, const float* car, const CarTrackerParams& params,
                     uint32_t* entered);

// Steering straight, decelerating to a stop at the speed loop's rate.
CarCommand brake_car(const float* car, const CarTrackerParams& params);

// The gear of plan state i (see above). O(search_window).
int8_t plan_gear(const Plan& plan, uint32_t i, uint32_t search_window);

// The signed step of plan state i along its own heading, metres (positive forward): to state
// i + 1, or for the last state the step into it; 0 for a plan of fewer than 2 states or a
// degenerate heading. O(1).
float plan_motion_m(const Plan& plan, uint32_t i);

// True if every parameter is finite and in range (positive gains, lookahead, plan step and limits,
// min_speed < 0 < max_speed, 0 < max_steer < pi/2, window >= 1).
bool check_car_tracker_params(const CarTrackerParams& params);

}  // namespace xd::planners
