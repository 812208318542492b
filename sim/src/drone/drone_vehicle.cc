#include "xd/sim/drone_vehicle.h"

#include <math.h>

namespace xd::sim {

Status DroneVehicle::configure(DroneWorld* world, const DroneVehicleConfig& config, uint64_t now_us) {
  if (world == nullptr || world->drone_count() != 1 || config.setpoint_timeout_us == 0 ||
      !(world->params().dt_s > 0.0f) || !(config.feed_forward >= 0.0f) || !isfinite(config.feed_forward)) {
    return Status::kInvalidArgument;
  }
  const uint64_t step_us = static_cast<uint64_t>(world->params().dt_s * 1e6f + 0.5f);
  if (step_us == 0) return Status::kInvalidArgument;
  world_ = world;
  config_ = config;
  tracker_ = PidTracker3(config.gains);
  have_setpoint_ = false;
  v_ref_known_ = false;
  holding_ = true;
  hold_m_ = world->state(0).position_m;
  step_us_ = step_us;
  next_step_us_ = now_us + step_us;
  last_step_us_ = now_us;
  steps_ = 0;
  return Status::kOk;
}

bool DroneVehicle::step(uint64_t now_us) {
  const DroneState& s = world_->state(0);
  // A setpoint stamped after a (late-run) scheduled step is fresh for it, not ancient.
  const bool fresh = have_setpoint_ && (setpoint_stamp_us_ >= now_us ||
                                        now_us - setpoint_stamp_us_ <= config_.setpoint_timeout_us);
  if (!fresh && !holding_) {
    // The planner went quiet: hold here. The tracker restarts so no old integral pushes on.
    hold_m_ = s.position_m;
    tracker_.reset();
  }
  if (fresh && holding_) tracker_.reset();
  holding_ = !fresh;
  const Vec3 p_ref = fresh ? Vec3{setpoint_.x_m, setpoint_.y_m, setpoint_.z_m} : hold_m_;
  const Vec3 v_ref = fresh ? Vec3{setpoint_.vx_mps, setpoint_.vy_mps, setpoint_.vz_mps} : Vec3{};
  const float dt = world_->params().dt_s;
  Vec3 accel = tracker_.command(s, p_ref, v_ref, dt);
  // The reference's acceleration, from two fresh velocity references in a row (not across a hold).
  if (fresh && v_ref_known_) accel = accel + (config_.feed_forward / dt) * (v_ref - v_ref_previous_);
  v_ref_previous_ = v_ref;
  v_ref_known_ = fresh;
  world_->step(&accel);
  last_step_us_ = now_us;
  ++steps_;
  return fresh;
}

Status DroneVehicle::read(uint64_t now_us) {
  if (world_ == nullptr) return Status::kNotConfigured;
  for (uint32_t n = 0; next_step_us_ <= now_us; ++n) {
    if (n == config_.max_catch_up_steps) {
      next_step_us_ = now_us + step_us_;
      break;
    }
    (void)step(next_step_us_);
    next_step_us_ += step_us_;
  }
  return Status::kOk;
}

bool DroneVehicle::latest_drone_state(hal::DroneStateSample* out) const {
  if (world_ == nullptr || out == nullptr) return false;
  const DroneState& s = world_->state(0);
  out->state.x_m = s.position_m.x;
  out->state.y_m = s.position_m.y;
  out->state.z_m = s.position_m.z;
  out->state.vx_mps = s.velocity_mps.x;
  out->state.vy_mps = s.velocity_mps.y;
  out->state.vz_mps = s.velocity_mps.z;
  out->state.sample_us = static_cast<uint32_t>(last_step_us_);
  out->state.flags = static_cast<uint8_t>((holding_ ? hal::can::kDroneFlagHolding : 0) |
                                          (world_->in_contact(0) ? hal::can::kDroneFlagContact : 0));
  out->stamp_us = last_step_us_;
  out->counter = static_cast<uint8_t>(steps_);
  return true;
}

Status DroneVehicle::write_drone_setpoint(const hal::can::DroneSetpoint& setpoint, uint64_t now_us) {
  if (world_ == nullptr) return Status::kNotConfigured;
  const float values[6] = {setpoint.x_m,    setpoint.y_m,    setpoint.z_m,
                           setpoint.vx_mps, setpoint.vy_mps, setpoint.vz_mps};
  for (float v : values) {
    if (!isfinite(v)) return Status::kOutOfRange;
  }
  setpoint_ = setpoint;
  setpoint_stamp_us_ = now_us;
  have_setpoint_ = true;
  return Status::kOk;
}

hal::LinkHealth DroneVehicle::health(uint64_t) const {
  return world_ == nullptr ? hal::LinkHealth::kNotConfigured : hal::LinkHealth::kOk;
}

bool DroneVehicle::latest_state(hal::VehicleStateSample*) const { return false; }

Status DroneVehicle::write_setpoint(const hal::can::Setpoint&, uint64_t) {
  return world_ == nullptr ? Status::kNotConfigured : Status::kUnsupported;
}

}  // namespace xd::sim
