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

Vec2 MazeVehicle::due_action(uint64_t now_us, bool* fresh) const {
  *fresh = have_setpoint_ && now_us - setpoint_stamp_us_ <= config_.setpoint_timeout_us;
  const Vec2 p = position();
  Vec2 action{0.0f, 0.0f};
  if (*fresh) {
    action.x = clampf(config_.gain * (setpoint_.x_m - p.x), -config_.action_limit, config_.action_limit);
    action.y = clampf(config_.gain * (setpoint_.y_m - p.y), -config_.action_limit, config_.action_limit);
  }
  return action;
}

void MazeVehicle::record_step(Vec2 before, uint64_t now_us) {
  const Vec2 after = position();
  velocity_mps_ = Vec2{(after.x - before.x) / kEnvStep_s, (after.y - before.y) / kEnvStep_s};
  last_step_us_ = now_us;
  ++env_steps_;
}

bool MazeVehicle::step(uint64_t now_us) {
  bool fresh = false;
  const Vec2 before = position();
  const Vec2 action = due_action(now_us, &fresh);
  if (world_->agent_count() == 1) {
    (void)world_->step(action);  // count 1 matches the world: cannot fail
  } else {
    Vec2 actions[kMaxAgents] = {};  // the other agents hold still
    actions[config_.agent] = action;
    (void)world_->step(actions, world_->agent_count());
  }
  record_step(before, now_us);
  return fresh;
}

Status step_together(MazeWorld* world, MazeVehicle* vehicles, int count, uint64_t now_us) {
  if (world == nullptr || vehicles == nullptr || count != world->agent_count())
    return Status::kInvalidArgument;
  Vec2 actions[kMaxAgents] = {}, before[kMaxAgents] = {};
  for (int k = 0; k < count; ++k) {
    if (vehicles[k].world_ != world || vehicles[k].config_.agent != k) return Status::kInvalidArgument;
    bool fresh = false;
    before[k] = vehicles[k].position();
    actions[k] = vehicles[k].due_action(now_us, &fresh);
  }
  XD_RETURN_IF_ERROR(world->step(actions, count));
  for (int k = 0; k < count; ++k) vehicles[k].record_step(before[k], now_us);
  return Status::kOk;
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
  const Vec2 p = position();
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

}  // namespace xd::sim
