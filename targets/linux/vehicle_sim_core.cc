#include "vehicle_sim_core.h"

#include <stdio.h>

namespace xd::targets {

using hal::can::Message;
using hal::can::MessageKind;

namespace {
float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
}  // namespace

Status VehicleSimCore::configure(hal::CanTransport* transport, sim::MazeWorld* world,
                                 const VehicleSimConfig& config, EventSink* sink, uint64_t now_us) {
  if (transport == nullptr || world == nullptr || config.env_step_us == 0 || config.state_period_us == 0 ||
      config.heartbeat_period_us == 0 || config.setpoint_timeout_us == 0 || config.max_frames_per_poll == 0 ||
      config.node_id == 0 || config.node_id > hal::can::kMaxNodeId) {
    return Status::kInvalidArgument;
  }
  const hal::CanFilter filters[] = {
      {hal::can::kIdSetpoint, hal::kCanStandardIdMask, false},
      {hal::can::kIdTrajectoryChunk, hal::kCanStandardIdMask, false},
      {hal::can::kIdPlanStatus, hal::kCanStandardIdMask, false},
      {hal::can::kIdHeartbeatBase, 0x7F0u, false},
  };
  XD_RETURN_IF_ERROR(transport->set_filters(Span<const hal::CanFilter>(filters, 4)));
  sim::MazeVehicleConfig model;
  model.env_step_us = config.env_step_us;
  model.setpoint_timeout_us = config.setpoint_timeout_us;
  model.gain = config.gain;
  XD_RETURN_IF_ERROR(vehicle_.configure(world, model, now_us));
  transport_ = transport;
  world_ = world;
  sink_ = sink;
  config_ = config;
  stats_ = VehicleSimStats();
  decoder_ = hal::can::Decoder(config.decoder);
  encoder_ = hal::can::Encoder();
  have_setpoint_ = fresh_ = have_status_ = have_planner_hb_ = have_plan_id_ = published_once_ = false;
  start_us_ = now_us;
  next_step_us_ = now_us + config.env_step_us;
  return Status::kOk;
}

void VehicleSimCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

bool VehicleSimCore::planner_status(hal::can::PlanStatus* out) const {
  if (!have_status_ || out == nullptr) return false;
  *out = status_;
  return true;
}

void VehicleSimCore::handle(const Message& msg, uint64_t now_us) {
  char detail[128];
  switch (msg.kind) {
    case MessageKind::kSetpoint:
      ++stats_.setpoints;
      setpoint_ = msg.setpoint;
      setpoint_stamp_us_ = msg.timestamp_us != 0 ? msg.timestamp_us : now_us;
      have_setpoint_ = true;
      (void)vehicle_.write_setpoint(setpoint_, setpoint_stamp_us_);
      return;
    case MessageKind::kTrajectoryChunk:
      ++stats_.chunks;
      if (!have_plan_id_ || msg.chunk.plan_id != last_plan_id_) {
        ++stats_.plans_seen;
        have_plan_id_ = true;
        last_plan_id_ = msg.chunk.plan_id;
      }
      return;
    case MessageKind::kPlanStatus:
      if (!have_status_ || msg.status.state != status_.state || msg.status.mission_id != status_.mission_id ||
          msg.status.reason != status_.reason) {
        snprintf(detail, sizeof(detail), "state=%s reason=%s mission=%u dist_m=%.2f",
                 hal::can::plan_state_name(msg.status.state), hal::can::plan_reason_name(msg.status.reason), msg.status.mission_id,
                 static_cast<double>(msg.status.distance_to_goal_m));
        emit(now_us, "planner_status", detail);
      }
      status_ = msg.status;
      have_status_ = true;
      return;
    case MessageKind::kHeartbeat:
      if (msg.heartbeat.node_id != config_.planner_node_id) return;
      if (have_planner_hb_ && msg.heartbeat.uptime_ms < planner_uptime_ms_) {
        ++stats_.planner_restarts;
        snprintf(detail, sizeof(detail), "uptime_ms=%u was=%u", msg.heartbeat.uptime_ms, planner_uptime_ms_);
        emit(now_us, "planner_restart", detail);
      }
      planner_uptime_ms_ = msg.heartbeat.uptime_ms;
      have_planner_hb_ = true;
      return;
    default:
      return;
  }
}

bool VehicleSimCore::send(const Message& msg, uint64_t now_us) {
  hal::CanFrame frame;
  if (encoder_.encode(msg, &frame) != Status::kOk) {
    ++stats_.tx_failures;
    return false;
  }
  if (transport_->send(frame, now_us) != 1) {
    ++stats_.tx_failures;
    return false;
  }
  ++stats_.tx_frames;
  return true;
}

void VehicleSimCore::env_step(uint64_t now_us) {
  const bool fresh = have_setpoint_ && now_us - setpoint_stamp_us_ <= config_.setpoint_timeout_us;
  if (fresh != fresh_) {
    char detail[96];
    const sim::Vec2 p = world_->position(0);
    snprintf(detail, sizeof(detail), "x=%.3f y=%.3f setpoint_age_ms=%.1f", static_cast<double>(p.x),
             static_cast<double>(p.y),
             have_setpoint_ ? static_cast<double>(now_us - setpoint_stamp_us_) / 1000.0 : -1.0);
    if (fresh) {
      ++stats_.resumes;
      emit(now_us, "following", detail);
    } else {
      ++stats_.stops;
      emit(now_us, "stopped", detail);  // no fresh setpoint: zero action from now on
    }
    fresh_ = fresh;
  }
  if (!vehicle_.step(now_us)) ++stats_.stopped_steps;  // the one vehicle model (sim/maze_vehicle.h)
  velocity_mps_ = vehicle_.velocity_mps();
  ++stats_.env_steps;
}

void VehicleSimCore::publish_state(uint64_t now_us) {
  const sim::Vec2 p = world_->position(0);
  hal::can::VehicleState state;
  state.x_m = clampf(p.x, -60.0f, 60.0f);
  state.y_m = clampf(p.y, -60.0f, 60.0f);
  state.vx_mps = clampf(velocity_mps_.x, -2.5f, 2.5f);
  state.vy_mps = clampf(velocity_mps_.y, -2.5f, 2.5f);
  (void)send(Message(state), now_us);
  last_state_us_ = now_us;
  published_once_ = true;
}

Status VehicleSimCore::poll(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  Status result = Status::kOk;
  for (uint32_t i = 0; i < config_.max_frames_per_poll; ++i) {
    hal::CanFrame frame;
    const int rc = transport_->receive(&frame, now_us, 0);
    if (rc == 0) break;
    if (rc < 0) {
      ++stats_.rx_errors;
      result = Status::kIoError;
      break;
    }
    Message msg;
    if (decoder_.decode(frame, now_us, &msg) == hal::can::DecodeResult::kAccepted) handle(msg, now_us);
  }
  stats_.decode = decoder_.stats();

  bool stepped = false;
  if (now_us >= next_step_us_) {
    env_step(now_us);
    stepped = true;
    next_step_us_ += config_.env_step_us;
    // Far behind (a stalled process): do not run a burst of catch-up steps.
    if (next_step_us_ + 5 * config_.env_step_us < now_us) next_step_us_ = now_us + config_.env_step_us;
  }
  if (stepped || !published_once_ || now_us - last_state_us_ >= config_.state_period_us) publish_state(now_us);
  if (now_us - last_heartbeat_us_ >= config_.heartbeat_period_us || last_heartbeat_us_ == 0) {
    hal::can::Heartbeat hb;
    hb.node_id = config_.node_id;
    hb.node_state = fresh_ ? hal::can::NodeState::kOperational : hal::can::NodeState::kSafeStop;
    hb.health_flags = fresh_ ? 1 : 0;  // bit 0: following fresh setpoints
    hb.uptime_ms = static_cast<uint32_t>((now_us - start_us_) / 1000u);
    (void)send(Message(hb), now_us);
    last_heartbeat_us_ = now_us;
  }
  return result;
}

uint64_t VehicleSimCore::next_due_us() const {
  uint64_t due = next_step_us_;
  const uint64_t state_due = last_state_us_ + config_.state_period_us;
  const uint64_t hb_due = last_heartbeat_us_ + config_.heartbeat_period_us;
  if (state_due < due) due = state_due;
  if (hb_due < due) due = hb_due;
  return due;
}

}  // namespace xd::targets
