// MavlinkDroneSimCore: the 3-D drone as a MAVLink 2 autopilot (xd_vehicle_sim --world drone
// --link mavlink), the counterpart of DroneSimCore (drone_sim_core.h, CAN) with the same drone
// model (sim::DroneVehicle: PidTracker3 on the newest fresh setpoint, libccd contacts, holding
// its position when setpoints go stale). What a PX4/ArduPilot vehicle does for an offboard
// companion, reduced to what the planner uses (docs/mavlink.md):
//   - it follows SET_POSITION_TARGET_LOCAL_NED (84) addressed to it (or broadcast), in
//     MAV_FRAME_LOCAL_NED with position and velocity set (type_mask bits 0..5 clear); other
//     frames or masks are refused and counted;
//   - it publishes LOCAL_POSITION_NED (32) after every world step and at least every
//     state_period_us, and HEARTBEAT (MAV_TYPE_QUADROTOR, guided and armed; custom_mode bit 0 =
//     holding) every heartbeat_period_us.
// The world is ENU, the wire NED (hal/mavlink_link.h: world_from_ned / ned_from_world).
// Host only: libccd may allocate in the world step. Not thread-safe.
#pragma once
#include <stdint.h>

#include "event_sink.h"
#include "xd/hal/datagram_transport.h"
#include "xd/hal/mavlink.h"
#include "xd/sim/drone_vehicle.h"
#include "xd/sim/drone_world.h"

namespace xd::targets {

struct MavlinkDroneSimConfig {
  uint64_t state_period_us = 20000;        // LOCAL_POSITION_NED at least at 50 Hz
  uint64_t heartbeat_period_us = 1000000;  // MAVLink's customary 1 Hz
  uint8_t system_id = 1;
  uint8_t component_id = hal::mavlink::kCompIdAutopilot;
  uint32_t max_datagrams_per_poll = 64;
  // Signing: a 32-byte secret (outlives the core) or null. With it, every frame is signed and only
  // frames signed with it are taken. Timestamps: now_us / 10 + the offset (10 us since 2015).
  const uint8_t* signing_secret = nullptr;
  uint8_t signing_link_id = 1;
  uint64_t signing_time_offset_10us = 0;
  sim::DroneVehicleConfig model;  // setpoint timeout, tracker gains
};

struct MavlinkDroneSimStats {
  uint32_t steps = 0, holding_steps = 0;
  uint32_t setpoints = 0;          // followed
  uint32_t setpoints_refused = 0;  // another frame, a type mask without position and velocity, NaN
  uint32_t holds = 0, resumes = 0;
  uint32_t foreign = 0;  // valid frames not for us (acks, statustext, other targets)
  uint32_t planner_heartbeats = 0;
  uint32_t lost = 0;  // frames missing in the sequence of the first setpoint's sender
  uint32_t tx_frames = 0, tx_failures = 0, rx_errors = 0;
  hal::mavlink::ParserStats parser;
};

class MavlinkDroneSimCore {
 public:
  MavlinkDroneSimCore() = default;
  MavlinkDroneSimCore(const MavlinkDroneSimCore&) = delete;
  MavlinkDroneSimCore& operator=(const MavlinkDroneSimCore&) = delete;

  // transport and world outlive the core; the world's one drone is already placed. Errors:
  // kInvalidArgument (null, zero periods, DroneVehicle::configure's).
  Status configure(hal::DatagramTransport* transport, sim::DroneWorld* world,
                   const MavlinkDroneSimConfig& config, EventSink* sink, uint64_t now_us);
  // Reads every pending datagram, steps the drone when due, publishes. Errors: kIoError (the
  // transport failed; the call still stepped and published); kNotConfigured.
  Status poll(uint64_t now_us);
  uint64_t next_due_us() const;

  const sim::DroneVehicle& drone() const { return drone_; }
  const MavlinkDroneSimStats& stats() const { return stats_; }
  bool following() const { return !drone_.holding(); }

 private:
  void handle(const hal::mavlink::Frame& frame, uint64_t now_us);
  void publish_state(uint64_t now_us);
  bool send(const hal::mavlink::Message& msg, uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);

  hal::DatagramTransport* transport_ = nullptr;
  EventSink* sink_ = nullptr;
  MavlinkDroneSimConfig config_;
  MavlinkDroneSimStats stats_;
  hal::mavlink::Encoder encoder_;
  hal::mavlink::Parser parser_;
  sim::DroneVehicle drone_;
  bool have_planner_seq_ = false;
  uint8_t planner_seq_ = 0;
  uint8_t planner_system_ = 0, planner_component_ = 0;
  uint64_t start_us_ = 0, last_state_us_ = 0, last_heartbeat_us_ = 0;
  bool published_once_ = false, heartbeat_once_ = false;
};

}  // namespace xd::targets
