// MavlinkLink: the planner's link to a drone over MAVLink 2 (docs/mavlink.md), the second
// backend of hal::Vehicle (vehicle.h) and hal::MissionLink (mission_link.h) next to the CAN
// VehicleLink. The planner is an offboard companion computer, as on PX4 or ArduPilot:
//   in:  HEARTBEAT and LOCAL_POSITION_NED (32) of the vehicle (vehicle_system_id /
//        vehicle_component_id); COMMAND_LONG (76) addressed to us, from anyone (a ground station):
//          MAV_CMD_MISSION_START (300), param1 = param2 = 0: start the preloaded mission;
//          MAV_CMD_USER_1 (31010): param1 = 2 start / 3 abort (the CAN MissionCommand codes),
//                                  param2 = the mission id (a start needs the preloaded one);
//        each answered by COMMAND_ACK (77): accepted (queued for the planner), denied (bad
//        params, another mission), unsupported (another command), temporarily rejected (queue full).
//   out: SET_POSITION_TARGET_LOCAL_NED (84) with position and velocity (type_mask 0x0DC0:
//        accelerations, yaw and yaw rate ignored), MAV_FRAME_LOCAL_NED; our HEARTBEAT
//        (MAV_TYPE_ONBOARD_CONTROLLER, custom_mode = plan state | reason << 8 | progress << 16 |
//        mission id << 24); a STATUSTEXT on every change of the plan state.
// Frames: the drone world is ENU (x east, y north, z up, ground at z = 0: docs/inspection.md),
// MAVLink's local frame NED with the same origin: north = y, east = x, down = -z, for positions
// and velocities alike (world_from_ned / ned_from_world below).
// Signing (optional): with a secret, every frame we send is signed, and only frames signed with
// that secret are accepted (replays refused per (link id, system, component) stream).
//
//   configure()  not real-time: binds a DatagramTransport, takes the command queue from the
//                caller's arena.
//   read()       real-time: drains the transport (bounded by max_datagrams_per_read), parses
//                and validates every frame, keeps the newest state, queues and acknowledges
//                commands. No heap.
//   write_*()    real-time: encodes and sends. No heap.
// Never blocks. Not thread-safe; one owner thread.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/datagram_transport.h"
#include "xd/hal/mavlink.h"
#include "xd/hal/mission_link.h"
#include "xd/hal/vehicle.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/ring_buffer.h"

namespace xd::hal {

// The drone world's ENU frame and MAVLink's local NED frame (same origin).
inline void ned_from_world(const float* world, float* ned) {
  ned[0] = world[1];
  ned[1] = world[0];
  ned[2] = -world[2];
}
inline void world_from_ned(const float* ned, float* world) {
  world[0] = ned[1];
  world[1] = ned[0];
  world[2] = -ned[2];
}

struct MavlinkLinkConfig {
  uint8_t system_id = 1;  // ours: a companion shares its vehicle's system id
  uint8_t component_id = mavlink::kCompIdOnboardComputer;
  uint8_t vehicle_system_id = 1;
  uint8_t vehicle_component_id = mavlink::kCompIdAutopilot;
  uint8_t mission_id = 1;                  // the preloaded mission MAV_CMD_MISSION_START starts
  uint64_t state_timeout_us = 100000;      // newest state older than this -> kStateStale
  uint64_t vehicle_timeout_us = 300000;    // nothing from the vehicle this long -> kLost
  uint64_t heartbeat_period_us = 1000000;  // MAVLink's customary 1 Hz
  uint32_t max_datagrams_per_read = 64;    // bounds the time read() spends, >= 1
  uint32_t command_queue_depth = 8;        // 1..256 (arena)
  // Signing: a 32-byte secret that outlives the link, or null for unsigned frames.
  const uint8_t* signing_secret = nullptr;
  uint8_t signing_link_id = 0;
  // Signature timestamps are now_us / 10 + this (10 us units since 2015-01-01 UTC): the
  // caller's wall clock offset at start-up, so that a restarted link still counts upwards.
  uint64_t signing_time_offset_10us = 0;
};

struct MavlinkLinkStats {
  mavlink::ParserStats parser;
  uint32_t rx_datagrams = 0, rx_errors = 0;
  uint32_t tx_frames = 0, tx_would_block = 0, tx_errors = 0;
  uint32_t states = 0;
  uint32_t states_rejected = 0;  // a LOCAL_POSITION_NED with a non-finite value
  uint32_t vehicle_heartbeats = 0;
  uint32_t lost = 0;     // frames missing between the vehicle's sequence numbers
                         // (mavlink::sequence_lost: a duplicate is not a loss)
  uint32_t foreign = 0;  // valid frames neither from the vehicle nor addressed to us
  uint32_t commands_received = 0, commands_accepted = 0, commands_refused = 0;
  uint32_t commands_dropped = 0;  // queued ones cleared by an abort, or refused for a full queue
};

class MavlinkLink final : public Vehicle, public MissionLink {
 public:
  MavlinkLink() = default;
  MavlinkLink(const MavlinkLink&) = delete;
  MavlinkLink& operator=(const MavlinkLink&) = delete;

  // Arena bytes configure() takes for this config (worst-case alignment included).
  static size_t arena_bytes(const MavlinkLinkConfig& config);

  // transport: outlives the link. Errors: kInvalidArgument (null, zero periods or timeouts,
  // queue depth outside 1..256), kArenaFull, kArenaSealed.
  Status configure(DatagramTransport* transport, const MavlinkLinkConfig& config, Arena* arena);

  // Vehicle and MissionLink: one read() for both sides. Errors: kNotConfigured; kIoError.
  Status read(uint64_t now_us) override;
  uint8_t state_dim() const override { return 6; }
  bool latest_state(VehicleStateSample* out) const override;  // always false: a drone link
  bool latest_drone_state(DroneStateSample* out) const override;
  Status write_setpoint(const can::Setpoint& setpoint, uint64_t now_us) override;  // kUnsupported
  // Errors: kNotConfigured, kOutOfRange (a non-finite value), kCapacityExceeded (not sent:
  // the socket is full or no peer is known yet), kIoError.
  Status write_drone_setpoint(const can::DroneSetpoint& setpoint, uint64_t now_us) override;
  LinkHealth health(uint64_t now_us) const override;

  Status pop_command(can::MissionCommand* out) override;
  // Sends a STATUSTEXT and an early heartbeat when state, reason or mission changed; else kOk.
  Status write_status(const can::PlanStatus& status, uint64_t now_us) override;
  Status write_heartbeat(can::NodeState node_state, uint64_t now_us, bool force = false) override;
  const Vehicle* carried_vehicle() const override { return this; }

  const MavlinkLinkStats& stats() const { return stats_; }
  // The vehicle's newest heartbeat; false if none yet.
  bool vehicle_heartbeat(mavlink::Heartbeat* out) const;

 private:
  Status send(const mavlink::Message& msg, uint64_t now_us);
  void handle(const mavlink::Frame& frame, uint64_t now_us);
  void handle_command(const mavlink::Frame& frame, uint64_t now_us);
  uint32_t time_boot_ms(uint64_t now_us) const;

  DatagramTransport* transport_ = nullptr;
  MavlinkLinkConfig config_;
  MavlinkLinkStats stats_;
  mavlink::Encoder encoder_;
  mavlink::Parser parser_;
  RingBuffer<can::MissionCommand>* commands_ = nullptr;  // lives in the caller's arena
  DroneStateSample drone_state_;
  bool have_state_ = false;
  mavlink::Heartbeat vehicle_heartbeat_;
  bool have_vehicle_heartbeat_ = false;
  bool have_vehicle_seq_ = false;
  uint8_t vehicle_seq_ = 0;
  uint64_t last_vehicle_rx_us_ = 0;
  uint64_t configured_us_ = 0;
  bool started_ = false;  // configured_us_ taken from the first real-time call
  can::PlanStatus status_;
  bool status_sent_ = false;
  can::NodeState node_state_ = can::NodeState::kBoot;
  uint64_t last_heartbeat_us_ = 0;
  bool heartbeat_sent_ = false;
};

}  // namespace xd::hal
