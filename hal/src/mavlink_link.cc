#include "xd/hal/mavlink_link.h"

#include <stdio.h>

#include <new>

#include "xd/rtcore/finite.h"

namespace xd::hal {

namespace mv = mavlink;

size_t MavlinkLink::arena_bytes(const MavlinkLinkConfig& config) {
  return size_t{config.command_queue_depth} * sizeof(can::MissionCommand) + alignof(can::MissionCommand) +
         sizeof(RingBuffer<can::MissionCommand>) + alignof(RingBuffer<can::MissionCommand>);
}

Status MavlinkLink::configure(DatagramTransport* transport, const MavlinkLinkConfig& config, Arena* arena) {
  if (transport == nullptr || arena == nullptr || config.max_datagrams_per_read == 0 ||
      config.command_queue_depth == 0 || config.command_queue_depth > 256 || config.state_timeout_us == 0 ||
      config.vehicle_timeout_us == 0 || config.heartbeat_period_us == 0) {
    return Status::kInvalidArgument;
  }
  Span<can::MissionCommand> storage;
  XD_RETURN_IF_ERROR(arena->persistent_array(config.command_queue_depth, &storage));
  void* ring_memory = nullptr;
  XD_RETURN_IF_ERROR(arena->allocate_persistent(sizeof(RingBuffer<can::MissionCommand>),
                                                alignof(RingBuffer<can::MissionCommand>), &ring_memory));
  transport_ = transport;
  config_ = config;
  commands_ = new (ring_memory) RingBuffer<can::MissionCommand>(storage);
  mv::SigningKey key;
  if (config.signing_secret != nullptr) {
    for (size_t i = 0; i < mv::kSecretKeyBytes; ++i) key.secret[i] = config.signing_secret[i];
    key.link_id = config.signing_link_id;
  }
  encoder_.configure(config.system_id, config.component_id,
                     config.signing_secret != nullptr ? &key : nullptr);
  mv::ParserConfig parser_config;
  parser_config.secret = config.signing_secret;
  parser_config.require_signed = config.signing_secret != nullptr;
  parser_.configure(parser_config);
  stats_ = MavlinkLinkStats();
  drone_state_ = DroneStateSample();
  have_state_ = have_vehicle_heartbeat_ = have_vehicle_seq_ = false;
  last_vehicle_rx_us_ = 0;
  started_ = status_sent_ = heartbeat_sent_ = false;
  node_state_ = can::NodeState::kBoot;
  return Status::kOk;
}

uint32_t MavlinkLink::time_boot_ms(uint64_t now_us) const {
  return static_cast<uint32_t>((now_us - configured_us_) / 1000u);
}

Status MavlinkLink::send(const mv::Message& msg, uint64_t now_us) {
  uint8_t frame[mv::kMaxFrameBytes];
  const size_t n =
      encoder_.encode(msg, now_us / 10u + config_.signing_time_offset_10us, frame, sizeof(frame));
  if (n == 0) return Status::kInvalidArgument;
  const int rc = transport_->send(frame, n, now_us);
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

Status MavlinkLink::read(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  if (!started_) configured_us_ = now_us, started_ = true;
  for (uint32_t i = 0; i < config_.max_datagrams_per_read; ++i) {
    uint8_t datagram[2048];
    size_t bytes = 0;
    const int rc = transport_->receive(datagram, sizeof(datagram), &bytes, now_us, 0);
    if (rc == 0) break;
    if (rc < 0) {
      ++stats_.rx_errors;
      stats_.parser = parser_.stats();
      return Status::kIoError;
    }
    ++stats_.rx_datagrams;
    parser_.reset();  // a frame never spans two datagrams
    const uint8_t* p = datagram;
    size_t left = bytes;
    for (;;) {
      size_t used = 0;
      mv::Frame frame;
      mv::Reject why;
      const mv::ParseResult r = parser_.parse(p, left, &used, &frame, &why);
      p += used;
      left -= used;
      if (r == mv::ParseResult::kFrame) handle(frame, now_us);
      if (r == mv::ParseResult::kNeedMore) break;
    }
  }
  stats_.parser = parser_.stats();
  return Status::kOk;
}

void MavlinkLink::handle(const mv::Frame& frame, uint64_t now_us) {
  const bool from_vehicle =
      frame.system_id == config_.vehicle_system_id && frame.component_id == config_.vehicle_component_id;
  if (from_vehicle) {
    if (have_vehicle_seq_) stats_.lost += mv::sequence_lost(vehicle_seq_, frame.seq);
    vehicle_seq_ = frame.seq;
    have_vehicle_seq_ = true;
    if (frame.msg.id == mv::kIdHeartbeat) {
      ++stats_.vehicle_heartbeats;
      vehicle_heartbeat_ = frame.msg.heartbeat;
      have_vehicle_heartbeat_ = true;
      if (now_us > last_vehicle_rx_us_) last_vehicle_rx_us_ = now_us;
      return;
    }
    if (frame.msg.id == mv::kIdLocalPositionNed) {
      const mv::LocalPositionNed& l = frame.msg.local_position;
      const float ned[6] = {l.x_m, l.y_m, l.z_m, l.vx_mps, l.vy_mps, l.vz_mps};
      for (float v : ned) {
        if (!is_finite(v)) {
          ++stats_.states_rejected;
          return;
        }
      }
      float p[3], v[3];
      world_from_ned(ned, p);
      world_from_ned(ned + 3, v);
      can::DroneState& s = drone_state_.state;
      s.x_m = p[0], s.y_m = p[1], s.z_m = p[2];
      s.vx_mps = v[0], s.vy_mps = v[1], s.vz_mps = v[2];
      s.sample_us = l.time_boot_ms * 1000u;  // modulo 2^32, as DroneState's
      s.flags = 0;
      drone_state_.stamp_us = now_us;
      drone_state_.counter = frame.seq;
      have_state_ = true;
      ++stats_.states;
      if (now_us > last_vehicle_rx_us_) last_vehicle_rx_us_ = now_us;
      return;
    }
  }
  if (frame.msg.id == mv::kIdCommandLong) {
    const mv::CommandLong& c = frame.msg.command_long;
    if ((c.target_system == config_.system_id || c.target_system == 0) &&
        (c.target_component == config_.component_id || c.target_component == 0)) {
      handle_command(frame, now_us);
      return;
    }
  }
  ++stats_.foreign;
}

namespace {

// An integer-valued param in [lo, hi], or -1.
int param_int(float v, int lo, int hi) {
  if (!is_finite(v) || v < static_cast<float>(lo) || v > static_cast<float>(hi)) return -1;
  const int i = static_cast<int>(v);
  return static_cast<float>(i) == v ? i : -1;
}

}  // namespace

void MavlinkLink::handle_command(const mv::Frame& frame, uint64_t now_us) {
  const mv::CommandLong& c = frame.msg.command_long;
  ++stats_.commands_received;
  uint8_t result = mv::kResultUnsupported;
  can::MissionCommand command;
  bool queue = false;
  if (c.command == mv::kCmdMissionStart) {
    // first_item = last_item = 0: the whole preloaded mission; anything else is not ours to do.
    result = c.param[0] == 0.0f && c.param[1] == 0.0f ? mv::kResultAccepted : mv::kResultDenied;
    command.command = can::MissionCommandCode::kStart;
    command.mission_id = config_.mission_id;
    queue = result == mv::kResultAccepted;
  } else if (c.command == mv::kCmdUser1) {
    const int action = param_int(c.param[0], 0, 255);
    const int mission = param_int(c.param[1], 0, 255);
    result = mv::kResultDenied;
    if (mission >= 0 && action == static_cast<int>(can::MissionCommandCode::kAbort)) {
      command.command = can::MissionCommandCode::kAbort;
      result = mv::kResultAccepted;
    } else if (mission == config_.mission_id && action == static_cast<int>(can::MissionCommandCode::kStart)) {
      command.command = can::MissionCommandCode::kStart;
      result = mv::kResultAccepted;
    }
    command.mission_id = static_cast<uint8_t>(mission >= 0 ? mission : 0);
    queue = result == mv::kResultAccepted;
  }
  if (queue) {
    if (command.command == can::MissionCommandCode::kAbort) {
      stats_.commands_dropped += static_cast<uint32_t>(commands_->size());
      commands_->clear();
    }
    if (commands_->push(command) != Status::kOk) {
      ++stats_.commands_dropped;
      result = mv::kResultTemporarilyRejected;
    }
  }
  if (result == mv::kResultAccepted) {
    ++stats_.commands_accepted;
  } else {
    ++stats_.commands_refused;
  }
  mv::Message ack;
  ack.id = mv::kIdCommandAck;
  ack.command_ack.command = c.command;
  ack.command_ack.result = result;
  ack.command_ack.target_system = frame.system_id;
  ack.command_ack.target_component = frame.component_id;
  (void)send(ack, now_us);  // a lost ack is the sender's to retry (the command protocol's rule)
}

bool MavlinkLink::latest_state(VehicleStateSample* out) const {
  (void)out;
  return false;
}

bool MavlinkLink::latest_drone_state(DroneStateSample* out) const {
  if (!have_state_) return false;
  *out = drone_state_;
  return true;
}

Status MavlinkLink::write_setpoint(const can::Setpoint& setpoint, uint64_t now_us) {
  (void)setpoint;
  (void)now_us;
  return transport_ == nullptr ? Status::kNotConfigured : Status::kUnsupported;
}

Status MavlinkLink::write_drone_setpoint(const can::DroneSetpoint& sp, uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  if (!started_) configured_us_ = now_us, started_ = true;
  const float world[6] = {sp.x_m, sp.y_m, sp.z_m, sp.vx_mps, sp.vy_mps, sp.vz_mps};
  for (float v : world) {
    if (!is_finite(v)) return Status::kOutOfRange;
  }
  float p[3], v[3];
  ned_from_world(world, p);
  ned_from_world(world + 3, v);
  mv::Message m;
  m.id = mv::kIdSetPositionTargetLocalNed;
  mv::PositionTargetLocalNed& t = m.position_target;
  t.time_boot_ms = time_boot_ms(now_us);
  t.target_system = config_.vehicle_system_id;
  t.target_component = config_.vehicle_component_id;
  t.coordinate_frame = mv::kMavFrameLocalNed;
  t.type_mask = mv::kTypeMaskPositionVelocity;
  t.x_m = p[0], t.y_m = p[1], t.z_m = p[2];
  t.vx_mps = v[0], t.vy_mps = v[1], t.vz_mps = v[2];
  return send(m, now_us);
}

LinkHealth MavlinkLink::health(uint64_t now_us) const {
  if (transport_ == nullptr) return LinkHealth::kNotConfigured;
  if (!have_state_ && !have_vehicle_heartbeat_) return LinkHealth::kWaiting;
  const uint64_t silent_us = now_us > last_vehicle_rx_us_ ? now_us - last_vehicle_rx_us_ : 0;
  if (silent_us > config_.vehicle_timeout_us) return LinkHealth::kLost;
  if (!have_state_) return LinkHealth::kStateStale;
  const uint64_t age_us = now_us > drone_state_.stamp_us ? now_us - drone_state_.stamp_us : 0;
  return age_us > config_.state_timeout_us ? LinkHealth::kStateStale : LinkHealth::kOk;
}

Status MavlinkLink::pop_command(can::MissionCommand* out) {
  if (commands_ == nullptr) return Status::kNotConfigured;
  return commands_->pop(out);
}

Status MavlinkLink::write_status(const can::PlanStatus& status, uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  const bool changed = !status_sent_ || status.state != status_.state || status.reason != status_.reason ||
                       status.mission_id != status_.mission_id;
  status_ = status;
  if (!changed) return Status::kOk;  // progress rides on the heartbeat's custom_mode
  mv::Message m;
  m.id = mv::kIdStatusText;
  const bool bad = status.state == can::PlanState::kSafeStop || status.state == can::PlanState::kFailed;
  m.status_text.severity = bad ? mv::kSeverityWarning : mv::kSeverityInfo;
  // At most 49 characters ("xdiffuser: safe_stop/state_stale mission 255 100%"): STATUSTEXT holds 50.
  (void)snprintf(m.status_text.text, sizeof(m.status_text.text), "xdiffuser: %s/%s mission %u %u%%",
                 can::plan_state_name(status.state), can::plan_reason_name(status.reason), status.mission_id,
                 status.progress_pct);
  const Status s = send(m, now_us);
  if (s != Status::kOk) return s;  // not marked sent: the next call tries again
  status_sent_ = true;
  return write_heartbeat(node_state_, now_us, true);
}

Status MavlinkLink::write_heartbeat(can::NodeState node_state, uint64_t now_us, bool force) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  if (!started_) configured_us_ = now_us, started_ = true;
  node_state_ = node_state;
  if (!force && heartbeat_sent_ && now_us - last_heartbeat_us_ < config_.heartbeat_period_us)
    return Status::kOk;
  mv::Message m;
  m.id = mv::kIdHeartbeat;
  mv::Heartbeat& h = m.heartbeat;
  h.type = mv::kMavTypeOnboardController;
  h.autopilot = mv::kMavAutopilotInvalid;
  h.base_mode = 0;
  h.custom_mode = static_cast<uint32_t>(status_.state) | (static_cast<uint32_t>(status_.reason) << 8) |
                  (uint32_t{status_.progress_pct} << 16) | (uint32_t{status_.mission_id} << 24);
  switch (node_state) {
    case can::NodeState::kBoot: h.system_status = mv::kMavStateBoot; break;
    case can::NodeState::kOperational: h.system_status = mv::kMavStateActive; break;
    case can::NodeState::kSafeStop: h.system_status = mv::kMavStateCritical; break;
    case can::NodeState::kFault: h.system_status = mv::kMavStateEmergency; break;
  }
  const Status s = send(m, now_us);
  if (s == Status::kOk) {
    last_heartbeat_us_ = now_us;
    heartbeat_sent_ = true;
  }
  return s;
}

bool MavlinkLink::vehicle_heartbeat(mv::Heartbeat* out) const {
  if (!have_vehicle_heartbeat_) return false;
  *out = vehicle_heartbeat_;
  return true;
}

}  // namespace xd::hal
