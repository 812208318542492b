#include "vehicle_sim_core.h"
#include "xd/hal/frame_intake.h"

#include <math.h>
#include <stdio.h>

namespace xd::targets {

using hal::can::Message;
using hal::can::MessageKind;

namespace {
float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
float distance_m(sim::Vec2 a, sim::Vec2 b) { return hypotf(a.x - b.x, a.y - b.y); }
}  // namespace

Status VehicleSimCore::configure(hal::CanTransport* transport, sim::MazeWorld* world,
                                 const VehicleSimConfig& config, EventSink* sink, uint64_t now_us) {
  if (transport == nullptr || world == nullptr || config.env_step_us == 0 || config.state_period_us == 0 ||
      config.heartbeat_period_us == 0 || config.setpoint_timeout_us == 0 || config.max_frames_per_poll == 0 ||
      config.node_id == 0 || config.node_id > hal::can::kMaxNodeId || config.vehicles == 0 ||
      config.vehicles > hal::can::kMaxVehicles || static_cast<int>(config.vehicles) != world->agent_count()) {
    return Status::kInvalidArgument;
  }
  // One vehicle: exactly its ids. A fleet: every vehicle offset of each id (the mask covers
  // kMaxVehicles ids; frames of vehicles past the fleet are decoded and ignored).
  const uint32_t mask = config.vehicles == 1 ? hal::kCanStandardIdMask : hal::can::kVehicleIdMask;
  const hal::CanFilter filters[] = {
      {hal::can::kIdSetpoint, mask, false},
      {hal::can::kIdTrajectoryChunk, mask, false},
      {hal::can::kIdPlanStatus, mask, false},
      {hal::can::kIdHeartbeatBase, 0x7F0u, false},
  };
  XD_RETURN_IF_ERROR(transport->set_filters(Span<const hal::CanFilter>(filters, 4)));
  for (uint32_t v = 0; v < config.vehicles; ++v) {
    sim::MazeVehicleConfig model;
    model.env_step_us = config.env_step_us;
    model.setpoint_timeout_us = config.setpoint_timeout_us;
    model.gain = config.gain;
    model.agent = static_cast<int>(v);
    vehicles_[v] = Sim();
    XD_RETURN_IF_ERROR(vehicles_[v].model.configure(world, model, now_us));
  }
  transport_ = transport;
  world_ = world;
  sink_ = sink;
  config_ = config;
  stats_ = VehicleSimStats();
  decoder_ = hal::can::Decoder(config.decoder);
  encoder_ = hal::can::Encoder();
  have_planner_hb_ = published_once_ = false;
  start_us_ = now_us;
  next_step_us_ = now_us + config.env_step_us;
  return Status::kOk;
}

void VehicleSimCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

const char* VehicleSimCore::vehicle_tag(uint32_t v, char (&buf)[16]) const {
  buf[0] = '\0';
  if (config_.vehicles > 1) snprintf(buf, sizeof(buf), " vehicle=%u", v);
  return buf;
}

bool VehicleSimCore::planner_status(hal::can::PlanStatus* out, uint32_t vehicle) const {
  if (vehicle >= config_.vehicles || !vehicles_[vehicle].have_status || out == nullptr) return false;
  *out = vehicles_[vehicle].status;
  return true;
}

void VehicleSimCore::handle(const Message& msg, uint64_t now_us) {
  char detail[160], tag[16];
  if (msg.kind != MessageKind::kHeartbeat && msg.vehicle >= config_.vehicles) return;  // not ours
  Sim& sim = vehicles_[msg.kind == MessageKind::kHeartbeat ? 0 : msg.vehicle];
  switch (msg.kind) {
    case MessageKind::kSetpoint:
      ++stats_.setpoints;
      sim.setpoint_stamp_us = msg.timestamp_us != 0 ? msg.timestamp_us : now_us;
      sim.have_setpoint = true;
      (void)sim.model.write_setpoint(msg.setpoint, sim.setpoint_stamp_us);
      return;
    case MessageKind::kTrajectoryChunk:
      ++stats_.chunks;
      if (!sim.have_plan_id || msg.chunk.plan_id != sim.last_plan_id) {
        ++stats_.plans_seen;
        sim.have_plan_id = true;
        sim.last_plan_id = msg.chunk.plan_id;
      }
      return;
    case MessageKind::kPlanStatus:
      if (!sim.have_status || msg.status.state != sim.status.state ||
          msg.status.mission_id != sim.status.mission_id || msg.status.reason != sim.status.reason) {
        snprintf(detail, sizeof(detail), "state=%s reason=%s mission=%u dist_m=%.2f%s",
                 hal::can::plan_state_name(msg.status.state), hal::can::plan_reason_name(msg.status.reason),
                 msg.status.mission_id, static_cast<double>(msg.status.distance_to_goal_m),
                 vehicle_tag(msg.vehicle, tag));
        emit(now_us, "planner_status", detail);
      }
      sim.status = msg.status;
      sim.have_status = true;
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

void VehicleSimCore::note_freshness(uint32_t v, bool fresh, uint64_t now_us) {
  Sim& sim = vehicles_[v];
  if (fresh == sim.fresh) return;
  char detail[112], tag[16];
  const sim::Vec2 p = world_->position(static_cast<int>(v));
  snprintf(detail, sizeof(detail), "x=%.3f y=%.3f setpoint_age_ms=%.1f%s", static_cast<double>(p.x),
           static_cast<double>(p.y),
           sim.have_setpoint ? static_cast<double>(now_us - sim.setpoint_stamp_us) / 1000.0 : -1.0,
           vehicle_tag(v, tag));
  if (fresh) {
    ++stats_.resumes;
    emit(now_us, "following", detail);
  } else {
    ++stats_.stops;
    emit(now_us, "stopped", detail);  // no fresh setpoint: zero action from now on
  }
  sim.fresh = fresh;
}

void VehicleSimCore::count_contacts() {
  float closest = 1e9f;
  for (uint32_t a = 0; a < config_.vehicles; ++a) {
    for (uint32_t b = a + 1; b < config_.vehicles; ++b) {
      const float d =
          distance_m(world_->position(static_cast<int>(a)), world_->position(static_cast<int>(b)));
      closest = d < closest ? d : closest;
    }
  }
  if (closest < stats_.min_separation_m) stats_.min_separation_m = closest;
  if (closest <= config_.contact_m) ++stats_.contact_steps;
}

// One env step of every vehicle together (the one vehicle model, sim/maze_vehicle.h).
void VehicleSimCore::env_step(uint64_t now_us) {
  sim::Vec2 actions[hal::can::kMaxVehicles], before[hal::can::kMaxVehicles];
  for (uint32_t v = 0; v < config_.vehicles; ++v) {
    Sim& sim = vehicles_[v];
    note_freshness(v, sim.have_setpoint && now_us - sim.setpoint_stamp_us <= config_.setpoint_timeout_us,
                   now_us);
    before[v] = world_->position(static_cast<int>(v));
    if (!sim.model.action(now_us, &actions[v])) ++stats_.stopped_steps;
  }
  (void)world_->step(actions, static_cast<int>(config_.vehicles));
  for (uint32_t v = 0; v < config_.vehicles; ++v) vehicles_[v].model.stepped(before[v], now_us);
  if (config_.vehicles > 1) count_contacts();
  ++stats_.env_steps;
}

void VehicleSimCore::publish_state(uint64_t now_us) {
  for (uint32_t v = 0; v < config_.vehicles; ++v) {
    const sim::Vec2 p = world_->position(static_cast<int>(v));
    const sim::Vec2 vel = vehicles_[v].model.velocity_mps();
    hal::can::VehicleState state;
    state.x_m = clampf(p.x, -60.0f, 60.0f);
    state.y_m = clampf(p.y, -60.0f, 60.0f);
    state.vx_mps = clampf(vel.x, -2.5f, 2.5f);
    state.vy_mps = clampf(vel.y, -2.5f, 2.5f);
    Message msg(state);
    msg.vehicle = static_cast<uint8_t>(v);
    (void)send(msg, now_us);
  }
  last_state_us_ = now_us;
  published_once_ = true;
}

Status VehicleSimCore::poll(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  uint32_t rx_frames = 0;
  const Status result = hal::drain_and_decode(
      *transport_, decoder_, config_.max_frames_per_poll * config_.vehicles, now_us, &rx_frames,
      &stats_.rx_errors, [this, now_us](const Message& msg) { handle(msg, now_us); });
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
    for (uint32_t v = 0; v < config_.vehicles; ++v) {
      const bool fresh = vehicles_[v].fresh;
      hal::can::Heartbeat hb;
      hb.node_id = v == 0 ? config_.node_id : hal::can::vehicle_node_id(static_cast<uint8_t>(v));
      hb.node_state = fresh ? hal::can::NodeState::kOperational : hal::can::NodeState::kSafeStop;
      hb.health_flags = fresh ? 1 : 0;  // bit 0: following fresh setpoints
      hb.uptime_ms = static_cast<uint32_t>((now_us - start_us_) / 1000u);
      (void)send(Message(hb), now_us);
    }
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
