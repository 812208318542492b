#include "mavlink_drone_sim_core.h"

#include <stdio.h>

#include "xd/hal/mavlink_link.h"
#include "xd/rtcore/finite.h"

namespace xd::targets {

namespace mv = hal::mavlink;

Status MavlinkDroneSimCore::configure(hal::DatagramTransport* transport, sim::DroneWorld* world,
                                      const MavlinkDroneSimConfig& config, EventSink* sink, uint64_t now_us) {
  if (transport == nullptr || world == nullptr || config.state_period_us == 0 ||
      config.heartbeat_period_us == 0 || config.max_datagrams_per_poll == 0) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(drone_.configure(world, config.model, now_us));
  transport_ = transport;
  sink_ = sink;
  config_ = config;
  stats_ = MavlinkDroneSimStats();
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
  have_planner_seq_ = published_once_ = heartbeat_once_ = false;
  start_us_ = last_state_us_ = last_heartbeat_us_ = now_us;
  return Status::kOk;
}

void MavlinkDroneSimCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

bool MavlinkDroneSimCore::send(const mv::Message& msg, uint64_t now_us) {
  uint8_t frame[mv::kMaxFrameBytes];
  const size_t n =
      encoder_.encode(msg, now_us / 10u + config_.signing_time_offset_10us, frame, sizeof(frame));
  if (n == 0 || transport_->send(frame, n, now_us) != 1) {
    ++stats_.tx_failures;
    return false;
  }
  ++stats_.tx_frames;
  return true;
}

void MavlinkDroneSimCore::handle(const mv::Frame& frame, uint64_t now_us) {
  // The planner (the sender of the first setpoint) numbers all its frames in one sequence, and
  // sends them all to us: a gap is a lost frame.
  const bool from_planner =
      have_planner_seq_ && frame.system_id == planner_system_ && frame.component_id == planner_component_;
  if (from_planner) {
    stats_.lost += mv::sequence_lost(planner_seq_, frame.seq);
    planner_seq_ = frame.seq;
  }
  if (frame.msg.id == mv::kIdHeartbeat && frame.msg.heartbeat.type == mv::kMavTypeOnboardController) {
    ++stats_.planner_heartbeats;
  }
  if (frame.msg.id != mv::kIdSetPositionTargetLocalNed) {
    ++stats_.foreign;
    return;
  }
  const mv::PositionTargetLocalNed& t = frame.msg.position_target;
  if ((t.target_system != config_.system_id && t.target_system != 0) ||
      (t.target_component != config_.component_id && t.target_component != 0)) {
    ++stats_.foreign;
    return;
  }
  if (!have_planner_seq_) {
    planner_seq_ = frame.seq, planner_system_ = frame.system_id, planner_component_ = frame.component_id;
    have_planner_seq_ = true;
  }
  const float ned[6] = {t.x_m, t.y_m, t.z_m, t.vx_mps, t.vy_mps, t.vz_mps};
  bool finite = true;
  for (float v : ned) finite = finite && is_finite(v);
  if (t.coordinate_frame != mv::kMavFrameLocalNed || (t.type_mask & 0x3F) != 0 || !finite) {
    ++stats_.setpoints_refused;
    return;
  }
  float p[3], v[3];
  hal::world_from_ned(ned, p);
  hal::world_from_ned(ned + 3, v);
  const hal::can::DroneSetpoint sp{p[0], p[1], p[2], v[0], v[1], v[2]};
  if (drone_.write_drone_setpoint(sp, now_us) == Status::kOk) {
    ++stats_.setpoints;
  } else {
    ++stats_.setpoints_refused;
  }
}

void MavlinkDroneSimCore::publish_state(uint64_t now_us) {
  const sim::Vec3 p = drone_.position_m();
  const sim::Vec3 v = drone_.velocity_mps();
  const float world[6] = {p.x, p.y, p.z, v.x, v.y, v.z};
  mv::Message m;
  m.id = mv::kIdLocalPositionNed;
  float ned[6];
  hal::ned_from_world(world, ned);
  hal::ned_from_world(world + 3, ned + 3);
  m.local_position = mv::LocalPositionNed{
      static_cast<uint32_t>((now_us - start_us_) / 1000u), ned[0], ned[1], ned[2], ned[3], ned[4], ned[5]};
  (void)send(m, now_us);
  last_state_us_ = now_us;
  published_once_ = true;
}

Status MavlinkDroneSimCore::poll(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  Status result = Status::kOk;
  for (uint32_t i = 0; i < config_.max_datagrams_per_poll; ++i) {
    uint8_t datagram[2048];
    size_t bytes = 0;
    const int rc = transport_->receive(datagram, sizeof(datagram), &bytes, now_us, 0);
    if (rc == 0) break;
    if (rc < 0) {
      ++stats_.rx_errors;
      result = Status::kIoError;
      break;
    }
    parser_.reset();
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

  const uint32_t steps_before = drone_.steps();
  const bool was_holding = drone_.holding();
  (void)drone_.read(now_us);
  const uint32_t stepped = drone_.steps() - steps_before;
  stats_.steps += stepped;
  if (drone_.holding()) stats_.holding_steps += stepped;
  if (drone_.holding() != was_holding) {
    const sim::Vec3 q = drone_.position_m();
    char detail[96];
    snprintf(detail, sizeof(detail), "x=%.3f y=%.3f z=%.3f", static_cast<double>(q.x),
             static_cast<double>(q.y), static_cast<double>(q.z));
    if (drone_.holding()) {
      ++stats_.holds;
      emit(now_us, "holding", detail);
    } else {
      ++stats_.resumes;
      emit(now_us, "following", detail);
    }
  }
  if (stepped > 0 || !published_once_ || now_us - last_state_us_ >= config_.state_period_us)
    publish_state(now_us);
  if (!heartbeat_once_ || now_us - last_heartbeat_us_ >= config_.heartbeat_period_us) {
    mv::Message m;
    m.id = mv::kIdHeartbeat;
    m.heartbeat.type = mv::kMavTypeQuadrotor;
    m.heartbeat.autopilot = mv::kMavAutopilotGeneric;
    m.heartbeat.base_mode =
        mv::kMavModeFlagCustomModeEnabled | mv::kMavModeFlagGuidedEnabled | mv::kMavModeFlagSafetyArmed;
    m.heartbeat.custom_mode = drone_.holding() ? 1u : 0u;
    m.heartbeat.system_status = mv::kMavStateActive;
    (void)send(m, now_us);
    last_heartbeat_us_ = now_us;
    heartbeat_once_ = true;
  }
  return result;
}

uint64_t MavlinkDroneSimCore::next_due_us() const {
  const uint64_t due = last_state_us_ + config_.state_period_us;
  const uint64_t hb_due = last_heartbeat_us_ + config_.heartbeat_period_us;
  return hb_due < due ? hb_due : due;
}

}  // namespace xd::targets
