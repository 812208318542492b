#include "car_sim_core.h"
#include "xd/hal/frame_intake.h"

#include <math.h>
#include <stdio.h>

namespace xd::targets {

using hal::can::Message;
using hal::can::MessageKind;

namespace {
float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
constexpr float kEnvStep_s = 0.1f;  // one CarWorld step
}  // namespace

Status CarSimCore::configure(hal::CanTransport* transport, sim::CarWorld* world, const CarSimConfig& config,
                             EventSink* sink, uint64_t now_us) {
  if (transport == nullptr || world == nullptr || config.env_step_us == 0 || config.state_period_us == 0 ||
      config.heartbeat_period_us == 0 || config.setpoint_timeout_us == 0 || config.max_frames_per_poll == 0 ||
      config.vehicle >= hal::can::kMaxVehicles || !(config.speed_gain_per_s > 0.0f) ||
      !isfinite(config.speed_gain_per_s)) {
    return Status::kInvalidArgument;
  }
  const hal::CanFilter filters[] = {
      {hal::can::vehicle_id(hal::can::kIdCarSetpoint, config.vehicle), hal::kCanStandardIdMask, false},
      {hal::can::vehicle_id(hal::can::kIdPlanStatus, config.vehicle), hal::kCanStandardIdMask, false},
      {hal::can::kIdHeartbeatBase, 0x7F0u, false},
  };
  XD_RETURN_IF_ERROR(transport->set_filters(Span<const hal::CanFilter>(filters, 3)));
  transport_ = transport;
  world_ = world;
  sink_ = sink;
  config_ = config;
  stats_ = CarSimStats();
  decoder_ = hal::can::Decoder(config.decoder);
  encoder_ = hal::can::Encoder();
  setpoint_ = hal::can::CarSetpoint();
  have_setpoint_ = fresh_ = have_status_ = have_planner_hb_ = false;
  published_once_ = heartbeat_once_ = false;
  steer_rad_ = 0.0f;
  start_us_ = now_us;
  next_step_us_ = now_us + config.env_step_us;
  last_state_us_ = last_heartbeat_us_ = now_us;
  return Status::kOk;
}

void CarSimCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

bool CarSimCore::send(const Message& msg, uint64_t now_us) {
  hal::CanFrame frame;
  if (encoder_.encode(msg, &frame) != Status::kOk || transport_->send(frame, now_us) != 1) {
    ++stats_.tx_failures;
    return false;
  }
  ++stats_.tx_frames;
  return true;
}

bool CarSimCore::planner_status(hal::can::PlanStatus* out) const {
  if (!have_status_ || out == nullptr) return false;
  *out = status_;
  return true;
}

void CarSimCore::handle(const Message& msg, uint64_t now_us) {
  char detail[128];
  if (msg.kind != MessageKind::kHeartbeat && msg.vehicle != config_.vehicle) return;  // not ours
  switch (msg.kind) {
    case MessageKind::kCarSetpoint:
      ++stats_.setpoints;
      setpoint_ = msg.car_setpoint;
      setpoint_stamp_us_ = msg.timestamp_us != 0 ? msg.timestamp_us : now_us;
      have_setpoint_ = true;
      return;
    case MessageKind::kPlanStatus:
      if (!have_status_ || msg.status.state != status_.state || msg.status.mission_id != status_.mission_id ||
          msg.status.reason != status_.reason) {
        snprintf(detail, sizeof(detail), "state=%s reason=%s mission=%u dist_m=%.2f",
                 hal::can::plan_state_name(msg.status.state), hal::can::plan_reason_name(msg.status.reason),
                 msg.status.mission_id, static_cast<double>(msg.status.distance_to_goal_m));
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
    default: return;
  }
}

void CarSimCore::note_freshness(bool fresh, uint64_t now_us) {
  if (fresh == fresh_) return;
  const sim::CarState s = world_->state(0);
  char detail[128];
  snprintf(detail, sizeof(detail), "x=%.3f y=%.3f heading_rad=%.4f speed_mps=%.3f setpoint_age_ms=%.1f",
           static_cast<double>(s.x_m), static_cast<double>(s.y_m), static_cast<double>(s.heading_rad),
           static_cast<double>(s.speed_mps),
           have_setpoint_ ? static_cast<double>(now_us - setpoint_stamp_us_) / 1000.0 : -1.0);
  if (fresh) {
    ++stats_.resumes;
    emit(now_us, "following", detail);
  } else {
    ++stats_.holds;
    emit(now_us, "holding", detail);  // no fresh setpoint: brake to rest, steering held
  }
  fresh_ = fresh;
}

// One env step: the ECU's speed loop on the newest fresh setpoint, or a hold.
void CarSimCore::env_step(uint64_t now_us) {
  note_freshness(have_setpoint_ && now_us - setpoint_stamp_us_ <= config_.setpoint_timeout_us, now_us);
  const planners::CarModel& model = world_->model();
  const sim::CarState s = world_->state(0);
  float target_mps = 0.0f;
  if (fresh_) {
    target_mps = setpoint_.speed_mps;
    steer_rad_ = clampf(setpoint_.steer_rad, -model.max_steer_rad, model.max_steer_rad);
    if ((setpoint_.flags & hal::can::kCarSetpointFlagStop) != 0) ++stats_.stop_steps;
  } else {
    ++stats_.holding_steps;
  }
  // A stop (the planner's, or the ECU's own hold) brakes to rest at up to the model's
  // deceleration, reaching 0 rather than decaying towards it; driving is the tracker's law.
  const bool stop = !fresh_ || (setpoint_.flags & hal::can::kCarSetpointFlagStop) != 0;
  planners::CarControl control;
  control.accel_mps2 =
      clampf(stop ? -s.speed_mps / kEnvStep_s : config_.speed_gain_per_s * (target_mps - s.speed_mps),
             -model.max_accel_mps2, model.max_accel_mps2);
  control.steer_rad = steer_rad_;
  (void)world_->step(control);
  if (world_->contact(0)) ++stats_.contact_steps;
  const float speed = fabsf(world_->state(0).speed_mps);
  if (speed > stats_.max_speed_mps) stats_.max_speed_mps = speed;
  ++stats_.env_steps;
}

void CarSimCore::publish_state(uint64_t now_us) {
  const sim::CarState s = world_->state(0);
  hal::can::CarState state;
  state.x_m = clampf(s.x_m, -60.0f, 60.0f);
  state.y_m = clampf(s.y_m, -60.0f, 60.0f);
  state.heading_rad = clampf(s.heading_rad, -3.1416f, 3.1416f);
  state.speed_mps = clampf(s.speed_mps, -4.0f, 4.0f);
  state.steer_rad = steer_rad_;
  const uint32_t contacts = world_->contact_steps(0);
  state.contact_steps = static_cast<uint16_t>(contacts > 65535u ? 65535u : contacts);
  state.flags = static_cast<uint8_t>((fresh_ ? 0 : hal::can::kCarFlagHolding) |
                                     (world_->contact(0) ? hal::can::kCarFlagContact : 0));
  Message msg(state);
  msg.vehicle = config_.vehicle;
  (void)send(msg, now_us);
  last_state_us_ = now_us;
  published_once_ = true;
}

Status CarSimCore::poll(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  uint32_t rx_frames = 0;
  const Status result =
      hal::drain_and_decode(*transport_, decoder_, config_.max_frames_per_poll, now_us, &rx_frames,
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
  if (stepped || !published_once_ || now_us - last_state_us_ >= config_.state_period_us)
    publish_state(now_us);
  if (!heartbeat_once_ || now_us - last_heartbeat_us_ >= config_.heartbeat_period_us) {
    hal::can::Heartbeat hb;
    hb.node_id = hal::can::vehicle_node_id(config_.vehicle);
    hb.node_state = fresh_ ? hal::can::NodeState::kOperational : hal::can::NodeState::kSafeStop;
    hb.health_flags = fresh_ ? 1 : 0;  // bit 0: following fresh setpoints
    hb.uptime_ms = static_cast<uint32_t>((now_us - start_us_) / 1000u);
    (void)send(Message(hb), now_us);
    last_heartbeat_us_ = now_us;
    heartbeat_once_ = true;
  }
  return result;
}

uint64_t CarSimCore::next_due_us() const {
  uint64_t due = next_step_us_;
  const uint64_t state_due = last_state_us_ + config_.state_period_us;
  const uint64_t hb_due = last_heartbeat_us_ + config_.heartbeat_period_us;
  if (state_due < due) due = state_due;
  if (hb_due < due) due = hb_due;
  return due;
}

}  // namespace xd::targets
