// VehicleSimCore: the vehicle on the other side of the bus, with no I/O of its own. The Box2D
// maze point (sim::MazeVehicle, the same model `xdtool eval` drives) takes setpoints and
// publishes its state, like the vehicle's own controller would:
//   - every env_step_us of wall time it makes one OGBench env step (0.1 s of vehicle time)
//     with a = clip(gain (w - s), -1, 1), w the newest setpoint position. gain 5 undoes
//     OGBench's 0.2 m per unit action, so a setpoint within 0.2 m is reached in one step;
//   - if the newest valid setpoint is older than setpoint_timeout_us (or none came yet) the
//     action is zero: the vehicle stops by itself when the planner dies or the link breaks;
//   - VehicleState goes out after every env step and at least every state_period_us; the
//     heartbeat every heartbeat_period_us. Velocities are per vehicle time (displacement / 0.1 s).
// Frames are validated with the protocol decoder (CRC, counters, age, ranges) and counted.
// A fleet: `vehicles` = N > 1 simulates vehicles 0 .. N-1 as agents 0 .. N-1 of one world, with
// agent-agent contacts; vehicle v listens to its own id offset (docs/can-protocol.md, "Fleets"),
// publishes its own state and its own heartbeat (node can::vehicle_node_id(v)), and stops by
// itself on its own stale setpoints. One env step moves every vehicle together. Contacts are
// counted per env step (some pair of centres within contact_m).
// Host only: the MazeWorld allocates inside Box2D. Not thread-safe.
#pragma once
#include <stdint.h>

#include "event_sink.h"
#include "xd/hal/can_protocol.h"
#include "xd/hal/can_transport.h"
#include "xd/sim/maze_vehicle.h"
#include "xd/sim/maze_world.h"

namespace xd::targets {

struct VehicleSimConfig {
  uint64_t env_step_us = 100000;         // wall time per env step: 100 ms = real time
  uint64_t state_period_us = 20000;      // VehicleState at least at 50 Hz
  uint64_t heartbeat_period_us = 100000; // 10 Hz
  uint64_t setpoint_timeout_us = 250000; // older setpoints are not followed: zero action
  float gain = 5.0f;
  uint8_t node_id = hal::can::kNodeVehicle;  // vehicle 0's; vehicle v > 0 uses can::vehicle_node_id(v)
  uint8_t planner_node_id = hal::can::kNodePlanner;
  uint32_t max_frames_per_poll = 64;
  uint32_t vehicles = 1;     // 1 .. can::kMaxVehicles, = the world's agent count
  float contact_m = 1.423f;  // centres this close: the Box2D disks touch (2 x 0.7065 + skin)
  hal::can::DecoderConfig decoder;
};

struct VehicleSimStats {
  uint32_t env_steps = 0;
  uint32_t stopped_steps = 0;        // steps with zero action (no fresh setpoint)
  uint32_t setpoints = 0;            // valid setpoints received
  uint32_t chunks = 0;               // valid trajectory chunks received
  uint32_t plans_seen = 0;           // distinct plan ids in the chunks
  uint32_t stops = 0;                // fresh -> stale transitions
  uint32_t resumes = 0;              // stale -> fresh transitions
  uint32_t planner_restarts = 0;     // planner heartbeat uptime went backwards
  uint32_t tx_frames = 0;
  uint32_t tx_failures = 0;
  uint32_t rx_errors = 0;
  uint32_t contact_steps = 0;     // env steps with some pair of vehicles within contact_m
  float min_separation_m = 1e9f;  // closest two centres at any env step (fleets)
  hal::can::DecodeStats decode;
};

class VehicleSimCore {
 public:
  VehicleSimCore() = default;
  VehicleSimCore(const VehicleSimCore&) = delete;
  VehicleSimCore& operator=(const VehicleSimCore&) = delete;

  // transport and world outlive the core; the world's agents 0 .. vehicles-1 are the vehicles,
  // already placed. Installs the transport's filters (setpoints, chunks, plan status, heartbeats).
  // Errors: kInvalidArgument (null, zero periods, vehicles out of range or not the world's
  // agent count), the transport's set_filters error.
  Status configure(hal::CanTransport* transport, sim::MazeWorld* world, const VehicleSimConfig& config,
                   EventSink* sink, uint64_t now_us);

  // Reads every pending frame, steps the world when due, publishes. Errors: kIoError (the
  // transport failed; the call still stepped and published).
  Status poll(uint64_t now_us);
  // When poll() next has work of its own (the next step or publication).
  uint64_t next_due_us() const;

  sim::Vec2 position(uint32_t vehicle = 0) const { return world_->position(static_cast<int>(vehicle)); }
  const VehicleSimStats& stats() const { return stats_; }
  bool following(uint32_t vehicle = 0) const { return vehicles_[vehicle].fresh; }
  uint32_t vehicle_count() const { return config_.vehicles; }
  // The newest valid plan status from the planner for that vehicle (false until one came).
  bool planner_status(hal::can::PlanStatus* out, uint32_t vehicle = 0) const;

 private:
  // One simulated vehicle: its dynamics and what it heard from the planner.
  struct Sim {
    sim::MazeVehicle model;  // PD on the newest fresh setpoint
    bool have_setpoint = false;
    uint64_t setpoint_stamp_us = 0;
    bool fresh = false;
    bool have_status = false;
    hal::can::PlanStatus status;
    uint8_t last_plan_id = 0;
    bool have_plan_id = false;
  };
  void handle(const hal::can::Message& msg, uint64_t now_us);
  void env_step(uint64_t now_us);
  void note_freshness(uint32_t v, bool fresh, uint64_t now_us);
  void count_contacts();
  void publish_state(uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);
  bool send(const hal::can::Message& msg, uint64_t now_us);
  // " vehicle=N" in a fleet's log lines, nothing for one vehicle (its lines stay as they were).
  const char* vehicle_tag(uint32_t v, char (&buf)[16]) const;

  hal::CanTransport* transport_ = nullptr;
  sim::MazeWorld* world_ = nullptr;
  EventSink* sink_ = nullptr;
  VehicleSimConfig config_;
  VehicleSimStats stats_;
  hal::can::Decoder decoder_;
  hal::can::Encoder encoder_;
  Sim vehicles_[hal::can::kMaxVehicles];

  bool have_planner_hb_ = false;
  uint32_t planner_uptime_ms_ = 0;

  uint64_t start_us_ = 0;
  uint64_t next_step_us_ = 0;
  uint64_t last_state_us_ = 0;
  uint64_t last_heartbeat_us_ = 0;
  bool published_once_ = false;
};

}  // namespace xd::targets
