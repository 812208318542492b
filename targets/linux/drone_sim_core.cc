#include "drone_sim_core.h"
#include "xd/hal/frame_intake.h"

#include <stdio.h>

namespace xd::targets {

using hal::can::Message;
using hal::can::MessageKind;

Status DroneSimCore::configure(hal::CanTransport* transport, sim::DroneWorld* world,
                               const DroneSimConfig& config, EventSink* sink, uint64_t now_us) {
  if (transport == nullptr || world == nullptr || config.state_period_us == 0 ||
      config.heartbeat_period_us == 0 || config.max_frames_per_poll == 0 ||
      config.vehicle >= hal::can::kMaxVehicles) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(drone_.configure(world, config.model, now_us));
  const hal::CanFilter filters[] = {
      {hal::can::vehicle_id(hal::can::kIdDroneSetpoint, config.vehicle), hal::kCanStandardIdMask, false},
      {hal::can::kIdHeartbeatBase, 0x7F0u, false},
  };
  XD_RETURN_IF_ERROR(transport->set_filters(Span<const hal::CanFilter>(filters, 2)));
  transport_ = transport;
  sink_ = sink;
  config_ = config;
  stats_ = DroneSimStats();
  decoder_ = hal::can::Decoder(config.decoder);
  encoder_ = hal::can::Encoder();
  have_planner_hb_ = published_once_ = heartbeat_once_ = false;
  start_us_ = now_us;
  last_state_us_ = last_heartbeat_us_ = now_us;
  return Status::kOk;
}

void DroneSimCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

bool DroneSimCore::send(const Message& msg, uint64_t now_us) {
  hal::CanFrame frame;
  if (encoder_.encode(msg, &frame) != Status::kOk || transport_->send(frame, now_us) != 1) {
    ++stats_.tx_failures;
    return false;
  }
  ++stats_.tx_frames;
  return true;
}

void DroneSimCore::handle(const Message& msg, uint64_t now_us) {
  if (msg.kind == MessageKind::kDroneSetpoint && msg.vehicle == config_.vehicle) {
    ++stats_.setpoints;
    (void)drone_.write_drone_setpoint(msg.drone_setpoint, msg.timestamp_us != 0 ? msg.timestamp_us : now_us);
    return;
  }
  if (msg.kind == MessageKind::kHeartbeat && msg.heartbeat.node_id == config_.planner_node_id) {
    if (have_planner_hb_ && msg.heartbeat.uptime_ms < planner_uptime_ms_) {
      ++stats_.planner_restarts;
      char detail[64];
      snprintf(detail, sizeof(detail), "uptime_ms=%u was=%u", msg.heartbeat.uptime_ms, planner_uptime_ms_);
      emit(now_us, "planner_restart", detail);
    }
    planner_uptime_ms_ = msg.heartbeat.uptime_ms;
    have_planner_hb_ = true;
  }
}

void DroneSimCore::note_holding(bool was_holding, uint64_t now_us) {
  if (drone_.holding() == was_holding) return;
  const sim::Vec3 p = drone_.position_m();
  char detail[96];
  snprintf(detail, sizeof(detail), "x=%.3f y=%.3f z=%.3f", static_cast<double>(p.x), static_cast<double>(p.y),
           static_cast<double>(p.z));
  if (drone_.holding()) {
    ++stats_.holds;
    emit(now_us, "holding", detail);  // no fresh setpoint: hover here
  } else {
    ++stats_.resumes;
    emit(now_us, "following", detail);
  }
}

void DroneSimCore::publish_state(uint64_t now_us) {
  hal::DroneStateSample s;
  if (drone_.latest_drone_state(&s)) {
    Message msg(s.state);
    msg.vehicle = config_.vehicle;
    (void)send(msg, now_us);  // a drone outside +-20 m (or faster than 8 m/s) is a tx failure
  }
  last_state_us_ = now_us;
  published_once_ = true;
}

Status DroneSimCore::poll(uint64_t now_us) {
  if (transport_ == nullptr) return Status::kNotConfigured;
  uint32_t rx_frames = 0;
  const Status result =
      hal::drain_and_decode(*transport_, decoder_, config_.max_frames_per_poll, now_us, &rx_frames,
                            &stats_.rx_errors, [this, now_us](const Message& msg) { handle(msg, now_us); });
  stats_.decode = decoder_.stats();

  const uint32_t steps_before = drone_.steps();
  const bool was_holding = drone_.holding();
  (void)drone_.read(now_us);
  const uint32_t stepped = drone_.steps() - steps_before;
  stats_.steps += stepped;
  if (drone_.holding()) stats_.holding_steps += stepped;
  note_holding(was_holding, now_us);
  if (stepped > 0 || !published_once_ || now_us - last_state_us_ >= config_.state_period_us)
    publish_state(now_us);
  if (!heartbeat_once_ || now_us - last_heartbeat_us_ >= config_.heartbeat_period_us) {
    hal::can::Heartbeat hb;
    hb.node_id = hal::can::vehicle_node_id(config_.vehicle);
    hb.node_state = following() ? hal::can::NodeState::kOperational : hal::can::NodeState::kSafeStop;
    hb.health_flags = following() ? 1 : 0;  // bit 0: following fresh setpoints
    hb.uptime_ms = static_cast<uint32_t>((now_us - start_us_) / 1000u);
    (void)send(Message(hb), now_us);
    last_heartbeat_us_ = now_us;
    heartbeat_once_ = true;
  }
  return result;
}

uint64_t DroneSimCore::next_due_us() const {
  uint64_t due = last_state_us_ + config_.state_period_us;
  const uint64_t hb_due = last_heartbeat_us_ + config_.heartbeat_period_us;
  return hb_due < due ? hb_due : due;
}

}  // namespace xd::targets
