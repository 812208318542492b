#include "xd/sim/maze_vehicle.h"

#include <math.h>

namespace xd::sim {
namespace {
float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
}  // namespace

Status MazeVehicle::configure(MazeWorld* world, const MazeVehicleConfig& config, uint64_t now_us) {
  if (world == nullptr || config.env_step_us == 0 || config.setpoint_timeout_us == 0 ||
      !(config.gain > 0.0f) || !(config.action_limit > 0.0f) || config.agent < 0 ||
      config.agent >= world->agent_count()) {
    return Status::kInvalidArgument;
  }
  world_ = world;
  config_ = config;
  have_setpoint_ = false;
  next_step_us_ = now_us + config.env_step_us;
  last_step_us_ = now_us;
  env_steps_ = 0;
  velocity_mps_ = Vec2{0.0f, 0.0f};
  return Status::kOk;
}

bool MazeVehicle::action(uint64_t now_us, Vec2* out) const {
  // A catch-up step runs at its nominal time, which can precede the newest setpoint's stamp:
  // that setpoint is fresh (age 0), not 2^64 us old.
  const uint64_t age_us = now_us >= setpoint_stamp_us_ ? now_us - setpoint_stamp_us_ : 0;
  const bool fresh = have_setpoint_ && age_us <= config_.setpoint_timeout_us;
  const Vec2 here = world_->position(config_.agent);
  *out = Vec2{0.0f, 0.0f};
  if (fresh) {
    out->x = clampf(config_.gain * (setpoint_.x_m - here.x), -config_.action_limit, config_.action_limit);
    out->y = clampf(config_.gain * (setpoint_.y_m - here.y), -config_.action_limit, config_.action_limit);
  }
  return fresh;
}

void MazeVehicle::stepped(Vec2 before, uint64_t now_us) {
  const Vec2 after = world_->position(config_.agent);
  velocity_mps_ = Vec2{(after.x - before.x) / kEnvStep_s, (after.y - before.y) / kEnvStep_s};
  last_step_us_ = now_us;
  ++env_steps_;
}

bool MazeVehicle::step(uint64_t now_us) {
  const Vec2 before = world_->position(config_.agent);
  Vec2 a;
  const bool fresh = action(now_us, &a);
  (void)world_->step(a);
  stepped(before, now_us);
  return fresh;
}

Status MazeVehicle::read(uint64_t now_us) {
  if (world_ == nullptr) return Status::kNotConfigured;
  for (uint32_t n = 0; next_step_us_ <= now_us; ++n) {
    if (n == config_.max_catch_up_steps) {
      next_step_us_ = now_us + config_.env_step_us;
      break;
    }
    (void)step(next_step_us_);
    next_step_us_ += config_.env_step_us;
  }
  return Status::kOk;
}

bool MazeVehicle::latest_state(hal::VehicleStateSample* out) const {
  if (world_ == nullptr || out == nullptr) return false;
  const Vec2 p = world_->position(config_.agent);
  out->state.x_m = p.x;
  out->state.y_m = p.y;
  out->state.vx_mps = velocity_mps_.x;
  out->state.vy_mps = velocity_mps_.y;
  out->stamp_us = last_step_us_;
  out->counter = static_cast<uint8_t>(env_steps_);
  return true;
}

Status MazeVehicle::write_setpoint(const hal::can::Setpoint& setpoint, uint64_t now_us) {
  if (world_ == nullptr) return Status::kNotConfigured;
  if (!isfinite(setpoint.x_m) || !isfinite(setpoint.y_m) || !isfinite(setpoint.vx_mps) || !isfinite(setpoint.vy_mps)) {
    return Status::kOutOfRange;
  }
  setpoint_ = setpoint;
  setpoint_stamp_us_ = now_us;
  have_setpoint_ = true;
  return Status::kOk;
}

hal::LinkHealth MazeVehicle::health(uint64_t) const {
  return world_ == nullptr ? hal::LinkHealth::kNotConfigured : hal::LinkHealth::kOk;
}

Status step_together(MazeWorld* world, MazeVehicle* vehicles, int count, uint64_t now_us) {
  if (world == nullptr || vehicles == nullptr || count != world->agent_count() || count > kMaxAgents) {
    return Status::kInvalidArgument;
  }
  Vec2 actions[kMaxAgents], before[kMaxAgents];
  for (int k = 0; k < count; ++k) {
    if (!vehicles[k].drives(world, k)) return Status::kInvalidArgument;
    before[k] = vehicles[k].position();
    (void)vehicles[k].action(now_us, &actions[k]);  // a stale setpoint is a zero action: holding still
  }
  XD_RETURN_IF_ERROR(world->step(actions, count));
  for (int k = 0; k < count; ++k) vehicles[k].stepped(before[k], now_us);
  return Status::kOk;
}

}  // namespace xd::sim
