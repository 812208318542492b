#include "xd/hal/vehicle_link.h"
#include "xd/hal/frame_intake.h"

#include <new>

namespace xd::hal {

using can::Message;
using can::MessageKind;

const char* link_health_name(LinkHealth health) {
  switch (health) {
    case LinkHealth::kNotConfigured: return "not_configured";
    case LinkHealth::kWaiting: return "waiting";
    case LinkHealth::kLost: return "lost";
    case LinkHealth::kStateStale: return "state_stale";
    case LinkHealth::kOk: return "ok";
  }
  return "unknown";
}

size_t VehicleLink::arena_bytes(const VehicleLinkConfig& config) {
  return size_t{config.command_queue_depth} * sizeof(can::MissionCommand) + alignof(can::MissionCommand) +
         sizeof(RingBuffer<can::MissionCommand>) + alignof(RingBuffer<can::MissionCommand>);
}

Status VehicleLink::configure(CanTransport* transport, const VehicleLinkConfig& config, Arena* arena) {
  if (transport == nullptr || arena == nullptr) return Status::kInvalidArgument;
  if (config.node_id == 0 || config.node_id > can::kMaxNodeId || config.vehicle_node_id == 0 ||
      config.vehicle_node_id > can::kMaxNodeId || config.node_id == config.vehicle_node_id ||
      config.vehicle >= can::kMaxVehicles || config.max_frames_per_read == 0 ||
      config.command_queue_depth == 0 || config.command_queue_depth > 256 || config.state_timeout_us == 0 ||
      config.vehicle_timeout_us == 0 || (config.drone && config.car)) {
    return Status::kInvalidArgument;
  }
  Span<can::MissionCommand> storage;
  XD_RETURN_IF_ERROR(arena->persistent_array(config.command_queue_depth, &storage));
  void* ring_memory = nullptr;
  XD_RETURN_IF_ERROR(arena->allocate_persistent(sizeof(RingBuffer<can::MissionCommand>),
                                                alignof(RingBuffer<can::MissionCommand>), &ring_memory));
  // Only what this node consumes: its vehicle's state and mission commands, every heartbeat.
  const CanFilter filters[] = {
      {can::vehicle_id(config.drone ? can::kIdDroneState
                       : config.car ? can::kIdCarState
                                    : can::kIdVehicleState,
                       config.vehicle),
       kCanStandardIdMask, false},
      {can::vehicle_id(can::kIdMissionCommand, config.vehicle), kCanStandardIdMask, false},
      {can::kIdHeartbeatBase, 0x7F0u, false},
  };
  XD_RETURN_IF_ERROR(transport->set_filters(Span<const CanFilter>(filters, 3)));

  transport_ = transport;
  config_ = config;
  decoder_ = can::Decoder(config.decoder);
  encoder_ = can::Encoder();
  commands_ = new (ring_memory) RingBuffer<can::MissionCommand>(storage);
  stats_ = LinkStats();
  have_state_ = false;
  have_vehicle_heartbeat_ = false;
  heartbeat_sent_ = false;
  last_heartbeat_tx_us_ = 0;
  last_vehicle_rx_us_ = 0;
  return Status::kOk;
}

void VehicleLink::handle(const Message& msg) {
  if (msg.vehicle != config_.vehicle) return;  // another vehicle's frame (backends without filters)
  switch (msg.kind) {
    case MessageKind::kDroneState:
      if (!config_.drone) return;
      drone_state_.state = msg.drone_state;
      drone_state_.stamp_us = msg.timestamp_us;
      drone_state_.counter = msg.counter;
      state_.stamp_us = msg.timestamp_us;
      have_state_ = true;
      if (msg.timestamp_us > last_vehicle_rx_us_) last_vehicle_rx_us_ = msg.timestamp_us;
      return;
    case MessageKind::kCarState:
      if (!config_.car) return;
      car_state_.state = msg.car_state;
      car_state_.stamp_us = msg.timestamp_us;
      car_state_.counter = msg.counter;
      state_.stamp_us = msg.timestamp_us;
      have_state_ = true;
      if (msg.timestamp_us > last_vehicle_rx_us_) last_vehicle_rx_us_ = msg.timestamp_us;
      return;
    case MessageKind::kVehicleState:
      if (config_.drone || config_.car) return;
      state_.state = msg.state;
      state_.stamp_us = msg.timestamp_us;
      state_.counter = msg.counter;
      have_state_ = true;
      if (msg.timestamp_us > last_vehicle_rx_us_) last_vehicle_rx_us_ = msg.timestamp_us;
      return;
    case MessageKind::kMissionCommand:
      ++stats_.commands_received;
      if (msg.mission.command == can::MissionCommandCode::kAbort) {
        stats_.commands_dropped += static_cast<uint32_t>(commands_->size());
        commands_->clear();
      }
      if (commands_->push(msg.mission) != Status::kOk) ++stats_.commands_dropped;
      return;
    case MessageKind::kHeartbeat:
      if (msg.heartbeat.node_id != config_.vehicle_node_id) return;
      ++stats_.vehicle_heartbeats;
      vehicle_heartbeat_ = msg.heartbeat;
      have_vehicle_heartbeat_ = true;
      if (msg.timestamp_us > last_vehicle_rx_us_) last_vehicle_rx_us_ = msg.timestamp_us;
      return;
    default:
      return;  // frames of other senders (filters let only the above through on real buses)
  }
}

Status VehicleLink::read(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  const Status result =
      drain_and_decode(*transport_, decoder_, config_.max_frames_per_read, now_us, &stats_.rx_frames,
                       &stats_.rx_errors, [this](const Message& msg) { handle(msg); });
  stats_.decode = decoder_.stats();
  return result;
}

bool VehicleLink::latest_state(VehicleStateSample* out) const {
  if (!have_state_ || out == nullptr || config_.drone || config_.car) return false;
  *out = state_;
  return true;
}

bool VehicleLink::latest_drone_state(DroneStateSample* out) const {
  if (!have_state_ || out == nullptr || !config_.drone) return false;
  *out = drone_state_;
  return true;
}

bool VehicleLink::latest_car_state(CarStateSample* out) const {
  if (!have_state_ || out == nullptr || !config_.car) return false;
  *out = car_state_;
  return true;
}

Status VehicleLink::pop_command(can::MissionCommand* out) {
  if (commands_ == nullptr) return Status::kNotConfigured;
  return commands_->pop(out);
}

bool VehicleLink::vehicle_heartbeat(can::Heartbeat* out) const {
  if (!have_vehicle_heartbeat_ || out == nullptr) return false;
  *out = vehicle_heartbeat_;
  return true;
}

Status VehicleLink::send(const Message& msg, uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  CanFrame frame;
  Message addressed = msg;
  if (msg.kind != MessageKind::kHeartbeat) addressed.vehicle = config_.vehicle;
  XD_RETURN_IF_ERROR(encoder_.encode(addressed, &frame));
  const int rc = transport_->send(frame, now_us);
  if (rc == 1) {
    ++stats_.tx_frames;
    return Status::kOk;
  }
  if (rc == 0) {
    ++stats_.tx_would_block;
    return Status::kCapacityExceeded;
  }
  ++stats_.tx_errors;
  return Status::kIoError;
}

Status VehicleLink::write_setpoint(const can::Setpoint& setpoint, uint64_t now_us) {
  if (transport_ != nullptr && (config_.drone || config_.car)) return Status::kUnsupported;
  Message msg;
  msg.kind = MessageKind::kSetpoint;
  msg.setpoint = setpoint;
  return send(msg, now_us);
}

Status VehicleLink::write_drone_setpoint(const can::DroneSetpoint& setpoint, uint64_t now_us) {
  if (transport_ != nullptr && !config_.drone) return Status::kUnsupported;
  return send(Message(setpoint), now_us);
}

Status VehicleLink::write_car_setpoint(const can::CarSetpoint& setpoint, uint64_t now_us) {
  if (transport_ != nullptr && !config_.car) return Status::kUnsupported;
  return send(Message(setpoint), now_us);
}

Status VehicleLink::write_chunk(const can::TrajectoryChunk& chunk, uint64_t now_us) {
  Message msg;
  msg.kind = MessageKind::kTrajectoryChunk;
  msg.chunk = chunk;
  return send(msg, now_us);
}

Status VehicleLink::write_status(const can::PlanStatus& status, uint64_t now_us) {
  Message msg;
  msg.kind = MessageKind::kPlanStatus;
  msg.status = status;
  return send(msg, now_us);
}

Status VehicleLink::write_heartbeat(can::NodeState node_state, uint64_t now_us, bool force) {
  return write_heartbeat_flags(node_state, health(now_us) == LinkHealth::kOk ? 1 : 0, now_us, force);
}

Status VehicleLink::write_heartbeat_flags(can::NodeState node_state, uint8_t health_flags, uint64_t now_us,
                                          bool force) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  if (!force && heartbeat_sent_ && now_us - last_heartbeat_tx_us_ < config_.heartbeat_period_us) {
    return Status::kOk;
  }
  if (!heartbeat_sent_ && last_heartbeat_tx_us_ == 0) uptime_origin_us_ = now_us;
  Message msg;
  msg.kind = MessageKind::kHeartbeat;
  msg.heartbeat.node_id = config_.node_id;
  msg.heartbeat.node_state = node_state;
  msg.heartbeat.health_flags = health_flags;
  msg.heartbeat.uptime_ms = static_cast<uint32_t>((now_us - uptime_origin_us_) / 1000u);
  const Status status = send(msg, now_us);
  if (status == Status::kOk) {
    heartbeat_sent_ = true;
    last_heartbeat_tx_us_ = now_us;
  }
  return status;
}

LinkHealth VehicleLink::health(uint64_t now_us) const {
  if (transport_ == nullptr) return LinkHealth::kNotConfigured;
  if (!have_state_ && !have_vehicle_heartbeat_) return LinkHealth::kWaiting;
  const uint64_t silent_us = now_us > last_vehicle_rx_us_ ? now_us - last_vehicle_rx_us_ : 0;
  if (silent_us > config_.vehicle_timeout_us) return LinkHealth::kLost;
  if (!have_state_) return LinkHealth::kStateStale;
  const uint64_t state_age_us = now_us > state_.stamp_us ? now_us - state_.stamp_us : 0;
  if (state_age_us > config_.state_timeout_us) return LinkHealth::kStateStale;
  return LinkHealth::kOk;
}

}  // namespace xd::hal
