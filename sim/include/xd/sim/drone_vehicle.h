// DroneVehicle: the 3-D drone of a DroneWorld as a backend of hal::Vehicle (hal/vehicle.h),
// next to MazeVehicle. Every world step (DroneParams::dt_s, 50 ms) of the caller's time it runs
// the drone's own controller: PidTracker3 toward the newest setpoint's position and velocity
// reference, plus the reference's acceleration (the change of the velocity reference since the
// last step, weighted by feed_forward) as `xdtool survey`'s tracker does; the acceleration is
// clipped by the world. Without the feed-forward the tracker lags every turn of the reference by
// up to a / kp (0.5 m at 3 m/s^2), which near the bridge's members is contact. A setpoint older
// than setpoint_timeout_us (or none yet) is not followed: the drone holds (hovers at) the
// position where it was when the setpoint went stale, with zero velocity reference, until a
// fresh setpoint arrives. This is the maze vehicle's stop for a double integrator, which a zero
// action would let drift.
//
// Contact with the bridge is counted by the world (libccd); contact_steps() and the state's
// kDroneFlagContact report it. The planar calls of hal::Vehicle are refused (state_dim() == 6).
// Host only: libccd's penetration query may allocate (docs/platform-notes), so the step is not
// heap-free. Not thread-safe. Cost: one DroneWorld step (O(parts) + libccd) per step due.
#pragma once
#include <stdint.h>

#include "xd/hal/vehicle.h"
#include "xd/sim/drone_data.h"
#include "xd/sim/drone_world.h"

namespace xd::sim {

struct DroneVehicleConfig {
  uint64_t setpoint_timeout_us = 250000;  // older setpoints are not followed: hold position
  uint32_t max_catch_up_steps = 5;        // read() far behind: skip ahead instead of a burst
  AxisPid gains;                          // the onboard tracker (the drone data's defaults)
  float feed_forward = 1.0f;              // weight of the reference acceleration, >= 0 (0: PID only)
};

class DroneVehicle final : public hal::Vehicle {
 public:
  // world outlives the vehicle and holds exactly one drone, already placed. The first step is
  // due at now_us + dt. Errors: kInvalidArgument (null, a world of more or fewer than one
  // drone, a zero timeout or time step, a negative or non-finite feed_forward).
  Status configure(DroneWorld* world, const DroneVehicleConfig& config, uint64_t now_us);

  uint8_t state_dim() const override { return 6; }
  // Runs every step due by now_us (at most max_catch_up_steps; then the schedule restarts).
  Status read(uint64_t now_us) override;
  bool latest_drone_state(hal::DroneStateSample* out) const override;
  // Errors: kNotConfigured; kOutOfRange for a non-finite setpoint (the newest one is kept).
  Status write_drone_setpoint(const hal::can::DroneSetpoint& setpoint, uint64_t now_us) override;
  hal::LinkHealth health(uint64_t now_us) const override;

  // Planar calls: no planar state (false) and kUnsupported; kNotConfigured before configure.
  bool latest_state(hal::VehicleStateSample* out) const override;
  Status write_setpoint(const hal::can::Setpoint& setpoint, uint64_t now_us) override;

  // One world step now, with the newest setpoint if it is fresh at now_us. Returns whether it was.
  bool step(uint64_t now_us);
  bool holding() const { return holding_; }
  Vec3 position_m() const { return world_->state(0).position_m; }
  Vec3 velocity_mps() const { return world_->state(0).velocity_mps; }
  uint32_t steps() const { return steps_; }
  uint32_t contact_steps() const { return world_->contact_steps(0); }
  uint64_t step_us() const { return step_us_; }

 private:
  DroneWorld* world_ = nullptr;
  DroneVehicleConfig config_;
  PidTracker3 tracker_;
  Vec3 v_ref_previous_;       // the velocity reference of the last step
  bool v_ref_known_ = false;  // it was a fresh setpoint's
  hal::can::DroneSetpoint setpoint_;
  bool have_setpoint_ = false;
  uint64_t setpoint_stamp_us_ = 0;
  bool holding_ = true;
  Vec3 hold_m_;
  uint64_t step_us_ = 0;
  uint64_t next_step_us_ = 0;
  uint64_t last_step_us_ = 0;
  uint32_t steps_ = 0;
};

}  // namespace xd::sim
