// MazeVehicle: the in-process simulator backend of hal::Vehicle (hal/vehicle.h): agent 0 of a
// Box2D MazeWorld driven like the vehicle's own controller drives it. Every env_step_us of the
// caller's time it makes one OGBench env step with a = clip(gain (w - s), -1, 1), w the newest
// setpoint position; gain 5 undoes OGBench's 0.2 m per unit action, so a setpoint within
// 0.2 m is reached in one step. A setpoint older than setpoint_timeout_us (or none yet) gives
// a zero action: the vehicle stops by itself when its planner goes quiet.
//
// `xdtool eval` runs the closed loop on it directly (setpoints in simulated time; with --agents
// one vehicle per agent, step_together below); the CAN
// vehicle simulator (targets/linux/vehicle_sim_core.h) wraps the same model behind a bus.
// Host only (Box2D allocates). Not thread-safe. Cost: one MazeWorld step per env step due.
#pragma once
#include <stdint.h>

#include "xd/hal/vehicle.h"
#include "xd/sim/maze_world.h"

namespace xd::sim {

struct MazeVehicleConfig {
  uint64_t env_step_us = 100000;          // time per env step: 100 ms = real time
  uint64_t setpoint_timeout_us = 250000;  // older setpoints are not followed: zero action
  float gain = 5.0f;
  float action_limit = 1.0f;
  uint32_t max_catch_up_steps = 5;        // read() far behind: skip ahead instead of a burst
  int agent = 0;                          // which agent of the world this vehicle is
};

class MazeVehicle final : public hal::Vehicle {
 public:
  // world outlives the vehicle; its agent 0 is the vehicle, already placed. The first env
  // step is due at now_us + env_step_us. Errors: kInvalidArgument (null, zero periods).
  Status configure(MazeWorld* world, const MazeVehicleConfig& config, uint64_t now_us);

  // Runs every env step due by now_us (at most max_catch_up_steps; then the schedule restarts).
  Status read(uint64_t now_us) override;
  bool latest_state(hal::VehicleStateSample* out) const override;
  // Errors: kNotConfigured; kOutOfRange for a non-finite setpoint.
  Status write_setpoint(const hal::can::Setpoint& setpoint, uint64_t now_us) override;
  hal::LinkHealth health(uint64_t now_us) const override;

  // One env step now, with the newest setpoint if it is fresh at now_us. Returns whether it was.
  // Steps the whole world: only for a world of one agent (a fleet uses the two calls below).
  bool step(uint64_t now_us);
  // Several vehicles in one world (one env step moves all agents together): each vehicle's
  // action() at now_us, then one MazeWorld::step with all of them, then each vehicle's
  // stepped() with its position before the step. action() returns whether the setpoint was fresh.
  bool action(uint64_t now_us, Vec2* out) const;
  void stepped(Vec2 before, uint64_t now_us);
  // Whether this vehicle is agent `agent` of `world` (configured there).
  bool drives(const MazeWorld* world, int agent) const {
    return world_ != nullptr && world_ == world && config_.agent == agent;
  }
  Vec2 position() const { return world_->position(config_.agent); }
  Vec2 velocity_mps() const { return velocity_mps_; }
  uint32_t env_steps() const { return env_steps_; }
  uint64_t next_step_us() const { return next_step_us_; }

 private:
  MazeWorld* world_ = nullptr;
  MazeVehicleConfig config_;
  hal::can::Setpoint setpoint_;
  bool have_setpoint_ = false;
  uint64_t setpoint_stamp_us_ = 0;
  uint64_t next_step_us_ = 0;
  uint64_t last_step_us_ = 0;
  uint32_t env_steps_ = 0;
  Vec2 velocity_mps_{0.0f, 0.0f};
};

// Those three calls for a whole fleet: one env step at now_us for every agent of `world`, where
// vehicles[k] is agent k (count == world->agent_count()), each toward its own fresh setpoint or
// holding still. Used by `xdtool eval --agents`. Errors: kInvalidArgument (a vehicle of another
// world or agent, a wrong count).
Status step_together(MazeWorld* world, MazeVehicle* vehicles, int count, uint64_t now_us);

}  // namespace xd::sim
