// DroneSimCore: the 3-D drone on the other side of the bus (xd_vehicle_sim --world drone), with
// no I/O of its own. The drone model is sim::DroneVehicle (sim/drone_vehicle.h: PidTracker3 on
// the newest fresh DroneSetpoint, libccd contacts against the bridge, holding its position when
// setpoints go stale). On the bus it is vehicle `vehicle` (docs/can-protocol.md, "Fleets"):
//   - it consumes DroneSetpoint (0x188 + vehicle) and the planner's heartbeat;
//   - it publishes DroneState (0x110 + vehicle, CAN FD 20 bytes) after every world step and at
//     least every state_period_us, and its heartbeat (node can::vehicle_node_id(vehicle)) every
//     heartbeat_period_us: operational while following, safe_stop while holding.
// Frames are validated with the protocol decoder (CRC, counters, age, ranges) and counted.
// One drone per core (the fleet of drones is not done: docs/inspection.md, "Not done").
// Host only: libccd may allocate in the world step. Not thread-safe.
#pragma once
#include <stdint.h>

#include "event_sink.h"
#include "xd/hal/can_protocol.h"
#include "xd/hal/can_transport.h"
#include "xd/sim/drone_vehicle.h"
#include "xd/sim/drone_world.h"

namespace xd::targets {

struct DroneSimConfig {
  uint64_t state_period_us = 20000;       // DroneState at least at 50 Hz
  uint64_t heartbeat_period_us = 100000;  // 10 Hz
  uint8_t vehicle = 0;                    // id offset 0 .. can::kMaxVehicles - 1
  uint8_t planner_node_id = hal::can::kNodePlanner;
  uint32_t max_frames_per_poll = 64;
  sim::DroneVehicleConfig model;  // setpoint timeout, tracker gains
  hal::can::DecoderConfig decoder;
};

struct DroneSimStats {
  uint32_t steps = 0;             // world steps (DroneParams::dt_s each)
  uint32_t holding_steps = 0;     // steps without a fresh setpoint (holding position)
  uint32_t setpoints = 0;         // valid drone setpoints received for this vehicle
  uint32_t holds = 0;             // following -> holding transitions
  uint32_t resumes = 0;           // holding -> following transitions
  uint32_t planner_restarts = 0;  // planner heartbeat uptime went backwards
  uint32_t tx_frames = 0;
  uint32_t tx_failures = 0;  // encode refused (e.g. a state out of the protocol range) or bus full
  uint32_t rx_errors = 0;
  hal::can::DecodeStats decode;
};

class DroneSimCore {
 public:
  DroneSimCore() = default;
  DroneSimCore(const DroneSimCore&) = delete;
  DroneSimCore& operator=(const DroneSimCore&) = delete;

  // transport and world outlive the core; the world's one drone is already placed. Installs
  // the transport's filters (this vehicle's drone setpoints, heartbeats). Errors:
  // kInvalidArgument (null, zero periods, vehicle out of range, DroneVehicle::configure's),
  // the transport's set_filters error.
  Status configure(hal::CanTransport* transport, sim::DroneWorld* world, const DroneSimConfig& config,
                   EventSink* sink, uint64_t now_us);

  // Reads every pending frame, steps the drone when due, publishes. Errors: kIoError (the
  // transport failed; the call still stepped and published); kNotConfigured.
  Status poll(uint64_t now_us);
  // When poll() next has work of its own (the next step or publication).
  uint64_t next_due_us() const;

  const sim::DroneVehicle& drone() const { return drone_; }
  const DroneSimStats& stats() const { return stats_; }
  bool following() const { return !drone_.holding(); }

 private:
  void handle(const hal::can::Message& msg, uint64_t now_us);
  void note_holding(bool was_holding, uint64_t now_us);
  void publish_state(uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);
  bool send(const hal::can::Message& msg, uint64_t now_us);

  hal::CanTransport* transport_ = nullptr;
  EventSink* sink_ = nullptr;
  DroneSimConfig config_;
  DroneSimStats stats_;
  hal::can::Decoder decoder_;
  hal::can::Encoder encoder_;
  sim::DroneVehicle drone_;

  bool have_planner_hb_ = false;
  uint32_t planner_uptime_ms_ = 0;
  uint64_t start_us_ = 0;
  uint64_t last_state_us_ = 0;
  uint64_t last_heartbeat_us_ = 0;
  bool published_once_ = false;
  bool heartbeat_once_ = false;
};

}  // namespace xd::targets
