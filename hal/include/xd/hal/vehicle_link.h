// VehicleLink: the planner's side of the vehicle bus (ros2_control hardware_interface style), and
// the CAN backend of hal::Vehicle (vehicle.h) and hal::MissionLink (mission_link.h).
//
//   configure()  not real-time: binds a CanTransport, installs its acceptance filters and takes
//                the mission-command queue from the caller's arena. May fail (Status).
//   read()       real-time: drains the transport (bounded by max_frames_per_read), validates
//                every frame with the protocol decoder, keeps the newest vehicle state, queues
//                mission commands and tracks the vehicle heartbeat. No heap.
//   write_*()    real-time: encodes (with rolling counters) and sends setpoints, trajectory
//                chunks, plan status, and this node's heartbeat when it is due. No heap.
//   health()     what the link knows about the vehicle right now (see LinkHealth).
//
// The link never blocks: all transport calls are polls. Not thread-safe; one owner thread.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_protocol.h"
#include "xd/hal/can_transport.h"
#include "xd/hal/mission_link.h"
#include "xd/hal/vehicle.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/ring_buffer.h"

namespace xd::hal {

struct VehicleLinkConfig {
  uint8_t node_id = can::kNodePlanner;          // this node's heartbeat id (1..15)
  uint8_t vehicle = 0;                          // vehicle index (id offset), 0 .. can::kMaxVehicles - 1
  uint8_t vehicle_node_id = can::kNodeVehicle;  // whose heartbeat means "vehicle alive":
                                                // can::vehicle_node_id(vehicle) for a fleet
  uint64_t state_timeout_us = 100000;           // newest state older than this -> kStateStale
  uint64_t vehicle_timeout_us = 300000;         // nothing from the vehicle this long -> kLost
  uint64_t heartbeat_period_us = 100000;        // our heartbeat rate (10 Hz)
  uint32_t max_frames_per_read = 64;            // bounds the time read() spends, >= 1
  uint32_t command_queue_depth = 8;             // mission commands buffered, 1..256 (arena)
  bool drone = false;                           // the 3-D drone: DroneState in, DroneSetpoint out
                                                // (state_dim() 6); the planar pair is refused
  bool car = false;                             // a car: CarState in, CarSetpoint out (state_dim()
                                                // 5); the planar and drone pairs are refused
  can::DecoderConfig decoder;
};

struct LinkStats {
  can::DecodeStats decode;
  uint32_t rx_frames = 0;         // frames returned by the transport
  uint32_t rx_errors = 0;         // transport receive errors
  uint32_t tx_frames = 0;
  uint32_t tx_would_block = 0;    // send() returned 0: frame not sent
  uint32_t tx_errors = 0;
  uint32_t commands_received = 0;
  uint32_t commands_dropped = 0;  // queue full (an abort is never dropped, see pop_command)
  uint32_t vehicle_heartbeats = 0;
};

class VehicleLink final : public Vehicle, public MissionLink {
 public:
  VehicleLink() = default;
  VehicleLink(const VehicleLink&) = delete;
  VehicleLink& operator=(const VehicleLink&) = delete;

  // Arena bytes configure() takes for this config (worst-case alignment included).
  static size_t arena_bytes(const VehicleLinkConfig& config);

  // transport: must outlive the link. drone and car together are kInvalidArgument. arena: command_queue_depth
  // * sizeof(MissionCommand) bytes of persistent memory (~16 B each) plus ~40 B for the queue itself. Errors:
  // kInvalidArgument (null, ranges), kArenaFull, kArenaSealed, and whatever transport->set_filters returns.
  // May be called again to rebind.
  Status configure(CanTransport* transport, const VehicleLinkConfig& config, Arena* arena);

  // Errors: kNotConfigured; kIoError when the transport failed (the link stays usable).
  Status read(uint64_t now_us) override;

  uint8_t state_dim() const override { return config_.drone ? 6 : config_.car ? 5 : 4; }
  // False until the first valid state arrived (always false for a drone or car link).
  bool latest_state(VehicleStateSample* out) const override;
  // A drone link's newest DroneState; false until the first (always false for a planar link).
  bool latest_drone_state(DroneStateSample* out) const override;
  // A car link's newest CarState; false until the first (always false for the other links).
  bool latest_car_state(CarStateSample* out) const override;
  // Oldest queued mission command, kEmpty when there is none. An abort clears every command
  // queued before it, so it is never lost behind a full queue.
  Status pop_command(can::MissionCommand* out) override;

  // Errors: kNotConfigured, kInvalidArgument / kOutOfRange (value outside the protocol range),
  // kCapacityExceeded (transmit queue full: nothing sent, try again), kIoError.
  // Each setpoint kind only on its own kind of link: kUnsupported on the others.
  Status write_setpoint(const can::Setpoint& setpoint, uint64_t now_us) override;
  Status write_drone_setpoint(const can::DroneSetpoint& setpoint, uint64_t now_us) override;
  Status write_car_setpoint(const can::CarSetpoint& setpoint, uint64_t now_us) override;
  Status write_chunk(const can::TrajectoryChunk& chunk, uint64_t now_us) override;
  Status write_status(const can::PlanStatus& status, uint64_t now_us) override;
  // Sends this node's heartbeat if heartbeat_period_us passed since the last one (or always
  // when force is true). health_flags bit 0 = "link ok" is filled in by the link. uptime_ms
  // counts from this link's first heartbeat, so a restarted node's uptime goes back to ~0.
  Status write_heartbeat(can::NodeState node_state, uint64_t now_us, bool force = false) override;
  const Vehicle* carried_vehicle() const override { return this; }
  // The same with the caller's health_flags: a fleet planner sends one heartbeat for all its
  // links, bit v = vehicle v's link ok (docs/can-protocol.md).
  Status write_heartbeat_flags(can::NodeState node_state, uint8_t health_flags, uint64_t now_us,
                               bool force = false);

  LinkHealth health(uint64_t now_us) const override;
  const LinkStats& stats() const { return stats_; }
  uint8_t vehicle_index() const { return config_.vehicle; }
  // The last heartbeat from the vehicle node; false if none yet.
  bool vehicle_heartbeat(can::Heartbeat* out) const;

 private:
  Status send(const can::Message& msg, uint64_t now_us);
  void handle(const can::Message& msg);

  CanTransport* transport_ = nullptr;
  VehicleLinkConfig config_;
  can::Decoder decoder_;
  can::Encoder encoder_;
  RingBuffer<can::MissionCommand>* commands_ = nullptr;  // lives in the caller's arena
  LinkStats stats_;
  VehicleStateSample state_;  // a drone link keeps only its stamp here (for health())
  DroneStateSample drone_state_;
  CarStateSample car_state_;
  bool have_state_ = false;
  can::Heartbeat vehicle_heartbeat_;
  bool have_vehicle_heartbeat_ = false;
  uint64_t last_vehicle_rx_us_ = 0;
  uint64_t last_heartbeat_tx_us_ = 0;
  uint64_t uptime_origin_us_ = 0;  // now_us of the first heartbeat
  bool heartbeat_sent_ = false;
};

}  // namespace xd::hal
