// Vehicle: what a planner needs of a vehicle, whatever carries it (ros2_control's read/write
// split): read its state, write a setpoint, know the link's health. Two kinds of backend:
//   - the CAN link to a real (or simulated) vehicle: hal::VehicleLink (vehicle_link.h);
//   - an in-process simulator: sim::MazeVehicle (the Box2D point maze, sim/maze_vehicle.h) or
//     sim::DroneVehicle (the 3-D drone among the bridge, sim/drone_vehicle.h).
// Planar vehicles (state_dim() == 4: x, y, vx, vy) use latest_state / write_setpoint; the 3-D
// drone (state_dim() == 6: position and velocity) uses latest_drone_state / write_drone_setpoint,
// and refuses the planar pair (so a planar planner on a drone sees no state and sends nothing).
// The car (state_dim() == 5: x, y, cos psi, sin psi, v in plans) uses latest_car_state /
// write_car_setpoint (speed and steering) and refuses the other pairs, as the drone does.
// DaemonCore (xdiffuserd) and the closed-loop evaluation (xdtool eval) drive a vehicle only
// through this interface, with the same PlanFollower (planners/plan_follower.h).
//
// All calls are real-time on the CAN backend (no heap, no blocking); the simulator backend is
// host-only (Box2D allocates). Not thread-safe: one owner thread.
#pragma once
#include <stdint.h>

#include "xd/hal/can_protocol.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

// Worst first: a caller may treat anything but kOk as "do not move".
enum class LinkHealth : uint8_t {
  kNotConfigured = 0,
  kWaiting,     // configured, nothing heard from the vehicle yet
  kLost,        // the vehicle was heard before, but not within its timeout
  kStateStale,  // the vehicle is alive but its newest state is older than the state timeout
  kOk,
};
const char* link_health_name(LinkHealth health);

struct VehicleStateSample {
  can::VehicleState state;
  uint64_t stamp_us = 0;  // receive time (kernel timestamp on SocketCAN; simulated time in sims)
  uint8_t counter = 0;
};

// The 3-D counterpart of VehicleStateSample (state.sample_us is the vehicle's own sample time).
struct DroneStateSample {
  can::DroneState state;
  uint64_t stamp_us = 0;  // receive time (simulated time in sims)
  uint8_t counter = 0;
};

// The car's counterpart (docs/can-protocol.md, "0x120 CarState").
struct CarStateSample {
  can::CarState state;
  uint64_t stamp_us = 0;  // receive time (simulated time in sims)
  uint8_t counter = 0;
};

class Vehicle {
 public:
  // Values in the state: 4 for a planar vehicle (the default), 6 for the 3-D drone, 5 for a car.
  virtual uint8_t state_dim() const { return 4; }
  // Takes in what the vehicle reported up to now_us (the simulator advances to now_us).
  // Errors: kNotConfigured; kIoError when the transport failed (the backend stays usable).
  virtual Status read(uint64_t now_us) = 0;
  // The newest state; false until the first one.
  virtual bool latest_state(VehicleStateSample* out) const = 0;
  // Errors: kNotConfigured, kOutOfRange (outside the protocol's range), kCapacityExceeded
  // (transmit queue full: nothing sent, try again), kIoError.
  virtual Status write_setpoint(const can::Setpoint& setpoint, uint64_t now_us) = 0;
  virtual LinkHealth health(uint64_t now_us) const = 0;

  // The 3-D pair, for state_dim() == 6. A planar backend has no drone state (false) and
  // refuses drone setpoints (kUnsupported). Otherwise as latest_state / write_setpoint.
  virtual bool latest_drone_state(DroneStateSample* out) const {
    (void)out;
    return false;
  }
  virtual Status write_drone_setpoint(const can::DroneSetpoint& setpoint, uint64_t now_us) {
    (void)setpoint;
    (void)now_us;
    return Status::kUnsupported;
  }
  // The car pair, for state_dim() == 5; the other backends have no car state (false) and refuse
  // car setpoints (kUnsupported). Otherwise as latest_state / write_setpoint.
  virtual bool latest_car_state(CarStateSample* out) const {
    (void)out;
    return false;
  }
  virtual Status write_car_setpoint(const can::CarSetpoint& setpoint, uint64_t now_us) {
    (void)setpoint;
    (void)now_us;
    return Status::kUnsupported;
  }

 protected:
  ~Vehicle() = default;  // not deletable through the interface: no operator delete pulled in
};

}  // namespace xd::hal
