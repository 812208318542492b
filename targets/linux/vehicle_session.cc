#include "vehicle_session.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

namespace xd::targets {

using hal::LinkHealth;
using hal::can::MissionCommand;
using hal::can::plan_reason_name;
using hal::can::plan_state_name;
using hal::can::PlanReason;
using hal::can::PlanState;

namespace {

using hal::can::kTrajectoryPointsPerChunk;

// Positions clamped to the protocol's +-60 m.
hal::can::Setpoint follow_setpoint(const planners::FollowSetpoint& due) {
  hal::can::Setpoint sp;
  sp.x_m = clampf(due.position[0], -60.0f, 60.0f);
  sp.y_m = clampf(due.position[1], -60.0f, 60.0f);
  sp.vx_mps = due.velocity_per_s[0];
  sp.vy_mps = due.velocity_per_s[1];
  return sp;
}

hal::can::Setpoint hold_setpoint(const float* xy) {
  hal::can::Setpoint sp;
  sp.x_m = clampf(xy[0], -60.0f, 60.0f);
  sp.y_m = clampf(xy[1], -60.0f, 60.0f);
  return sp;
}

// Chunks a plan of `steps` states takes (14 points each, start_index within u16).
uint32_t chunk_count(uint32_t steps) {
  const uint32_t chunks = (steps + kTrajectoryPointsPerChunk - 1) / kTrajectoryPointsPerChunk;
  return chunks > 65535u / kTrajectoryPointsPerChunk ? 65535u / kTrajectoryPointsPerChunk : chunks;
}

// Chunk `index` of `plan` (x, y of each state, 100 ms apart), tagged with plan_id.
hal::can::TrajectoryChunk plan_chunk(const planners::Plan& plan, uint8_t plan_id, uint32_t index) {
  hal::can::TrajectoryChunk chunk;
  chunk.plan_id = plan_id;
  const uint32_t first = index * kTrajectoryPointsPerChunk;
  chunk.start_index = static_cast<uint16_t>(first);
  const uint32_t left = plan.steps - first;
  chunk.point_count =
      static_cast<uint8_t>(left < kTrajectoryPointsPerChunk ? left : kTrajectoryPointsPerChunk);
  chunk.point_dt_ms = 100;
  for (uint32_t k = 0; k < chunk.point_count; ++k) {
    chunk.x_m[k] = clampf(plan.state(first + k)[0], -60.0f, 60.0f);
    chunk.y_m[k] = clampf(plan.state(first + k)[1], -60.0f, 60.0f);
  }
  return chunk;
}

}  // namespace

bool VehicleSession::valid(const SessionConfig& c) {
  if (c.setpoint_period_us == 0 || c.status_period_us == 0 || c.chunks_per_step == 0) return false;
  if (c.car && (c.hold_dims != 2 || c.follower.distance_dims != 2 ||
                !planners::check_car_tracker_params(c.follower.car)))
    return false;
  if (c.hold_dims == 3) return true;
  const planners::FollowerParams& f = c.follower;
  return c.hold_dims == 2 && f.env_step_us > 0 && f.goal_tolerance_m > 0.0f && f.replan_distance_m > 0.0f;
}

Status VehicleSession::configure(hal::MissionLink* link, hal::Vehicle* vehicle, const SessionConfig& config,
                                 size_t plan_floats, SessionCounters* counters, EventSink* sink,
                                 Arena* arena) {
  if (link == nullptr || vehicle == nullptr || counters == nullptr || arena == nullptr || !valid(config)) {
    return Status::kInvalidArgument;
  }
  plan_states_ = Span<float>();
  if (plan_floats > 0) XD_RETURN_IF_ERROR(arena->persistent_array(plan_floats, &plan_states_));
  link_ = link;
  vehicle_ = vehicle;
  counters_ = counters;
  sink_ = sink;
  config_ = config;
  note_ = nullptr;
  note_context_ = nullptr;
  state_ = PlanState::kIdle;
  reason_ = PlanReason::kNone;
  health_ = LinkHealth::kNotConfigured;
  health_ok_since_us_ = 0;
  mission_ = Mission();
  have_state_ = holding_ = setpoint_sent_once_ = false;
  memset(position_m_, 0, sizeof(position_m_));
  memset(hold_m_, 0, sizeof(hold_m_));
  state_stamp_us_ = 0;
  drone_ = hal::DroneStateSample();
  car_ = hal::CarStateSample();
  memset(car_state_, 0, sizeof(car_state_));
  last_car_setpoint_ = hal::can::CarSetpoint();
  plan_ = planners::Plan();
  follower_ = planners::PlanFollower(config.follower);
  plan_id_ = 0;
  chunks_total_ = chunks_next_ = 0;
  last_setpoint_us_ = last_status_us_ = 0;
  status_dirty_ = true;
  return Status::kOk;
}

void VehicleSession::preload_mission(uint8_t mission_id) {
  mission_ = Mission();
  mission_.have_goal = true;
  mission_.mission_id = mission_id;
}

void VehicleSession::set_status_note(void (*note)(const void*, char*, size_t), const void* context) {
  note_ = note;
  note_context_ = context;
}

size_t VehicleSession::prefix(char* out, size_t size) const {
  if (config_.vehicle_label < 0) {
    out[0] = '\0';
    return 0;
  }
  const int n = snprintf(out, size, "vehicle=%d ", static_cast<int>(config_.vehicle_label));
  return n > 0 && static_cast<size_t>(n) < size ? static_cast<size_t>(n) : 0;
}

void VehicleSession::emit(uint64_t now_us, const char* name, const char* detail) const {
  if (sink_ == nullptr) return;
  if (config_.vehicle_label < 0) {
    sink_->on_event(now_us, name, detail);
    return;
  }
  char line[320];
  const size_t n = prefix(line, sizeof(line));
  snprintf(line + n, sizeof(line) - n, "%s", detail);
  sink_->on_event(now_us, name, line);
}

float VehicleSession::distance_to_goal_m() const {
  if (!mission_.have_goal || !have_state_) return 0.0f;
  const float dx = position_m_[0] - mission_.goal[0], dy = position_m_[1] - mission_.goal[1];
  return sqrtf(dx * dx + dy * dy);
}

Status VehicleSession::read(uint64_t now_us) {
  Status status = link_->read(now_us);
  if (vehicle_ != link_->carried_vehicle()) {
    const Status vehicle_status = vehicle_->read(now_us);
    if (status == Status::kOk) status = vehicle_status;
  }
  if (config_.hold_dims == 3) {
    hal::DroneStateSample sample;
    if (vehicle_->latest_drone_state(&sample)) {
      drone_ = sample;
      position_m_[0] = sample.state.x_m;
      position_m_[1] = sample.state.y_m;
      position_m_[2] = sample.state.z_m;
      state_stamp_us_ = sample.stamp_us;
      have_state_ = true;
    }
  } else if (config_.car) {
    hal::CarStateSample sample;
    if (vehicle_->latest_car_state(&sample)) {
      car_ = sample;
      position_m_[0] = car_state_[planners::kCarX] = sample.state.x_m;
      position_m_[1] = car_state_[planners::kCarY] = sample.state.y_m;
      car_state_[planners::kCarCos] = cosf(sample.state.heading_rad);
      car_state_[planners::kCarSin] = sinf(sample.state.heading_rad);
      car_state_[planners::kCarSpeed] = sample.state.speed_mps;
      state_stamp_us_ = sample.stamp_us;
      have_state_ = true;
    }
  } else {
    hal::VehicleStateSample sample;
    if (vehicle_->latest_state(&sample)) {
      position_m_[0] = sample.state.x_m;
      position_m_[1] = sample.state.y_m;
      state_stamp_us_ = sample.stamp_us;
      have_state_ = true;
    }
  }
  const LinkHealth health = vehicle_->health(now_us);
  if (health != health_) {
    char detail[96];
    snprintf(detail, sizeof(detail), "health=%s from=%s", hal::link_health_name(health),
             hal::link_health_name(health_));
    emit(now_us, "link", detail);
    if (health == LinkHealth::kOk) health_ok_since_us_ = now_us;
    health_ = health;
  }
  return status;
}

void VehicleSession::enter(PlanState state, PlanReason reason, uint64_t now_us) {
  if (state == state_ && reason == reason_) return;
  // At most 11 conversions per format: glibc's printf allocates for longer ones.
  char detail[224];
  int n =
      snprintf(detail, sizeof(detail), "state=%s reason=%s mission=%u from=%s x=%.3f y=%.3f",
               plan_state_name(state), plan_reason_name(reason), mission_.mission_id, plan_state_name(state_),
               static_cast<double>(position_m_[0]), static_cast<double>(position_m_[1]));
  if (n > 0 && config_.hold_dims == 3 && static_cast<size_t>(n) < sizeof(detail)) {
    n += snprintf(detail + n, sizeof(detail) - static_cast<size_t>(n), " z=%.3f",
                  static_cast<double>(position_m_[2]));
  }
  if (n > 0 && static_cast<size_t>(n) + 1 < sizeof(detail)) {
    detail[n++] = ' ';
    detail[n] = '\0';
    char* tail = detail + n;
    const size_t left = sizeof(detail) - static_cast<size_t>(n);
    if (note_ != nullptr) {
      note_(note_context_, tail, left);
    } else {
      snprintf(tail, left, "dist_m=%.2f", static_cast<double>(distance_to_goal_m()));
    }
  }
  state_ = state;
  reason_ = reason;
  status_dirty_ = true;
  emit(now_us, "status", detail);
}

void VehicleSession::hold_here() {
  holding_ = have_state_;
  memcpy(hold_m_, position_m_, sizeof(hold_m_));
  setpoint_sent_once_ = false;  // forces the hold setpoint out at the next output
}

void VehicleSession::hold_at(const float* position) {
  holding_ = true;
  for (uint32_t d = 0; d < config_.hold_dims; ++d) hold_m_[d] = position[d];
  setpoint_sent_once_ = false;
}

void VehicleSession::release_hold() {
  holding_ = false;
  setpoint_sent_once_ = false;  // the flown setpoint goes out now
}

// The stop of the safety rule: held, counted, its latency checked against the bound.
void VehicleSession::safe_stop(PlanReason reason, uint64_t now_us) {
  hold_here();
  ++counters_->safe_stops;
  const uint64_t latency = now_us > state_stamp_us_ ? now_us - state_stamp_us_ : 0;
  if (have_state_ && latency > counters_->max_stop_latency_us) counters_->max_stop_latency_us = latency;
  if (have_state_ && latency > config_.safe_stop_bound_us) {
    ++counters_->stop_bound_violations;
    emit(now_us, "stop_bound_exceeded", "the stop came later than safe_stop_bound_us");
  }
  char detail[160];
  const double since_ms = have_state_ ? static_cast<double>(latency) / 1000.0 : -1.0;
  if (config_.hold_dims == 3) {
    snprintf(detail, sizeof(detail), "reason=%s since_last_state_ms=%.1f hold_x=%.3f hold_y=%.3f hold_z=%.3f",
             plan_reason_name(reason), since_ms, static_cast<double>(hold_m_[0]),
             static_cast<double>(hold_m_[1]), static_cast<double>(hold_m_[2]));
  } else {
    snprintf(detail, sizeof(detail), "reason=%s since_last_state_ms=%.1f hold_x=%.3f hold_y=%.3f",
             plan_reason_name(reason), since_ms, static_cast<double>(hold_m_[0]),
             static_cast<double>(hold_m_[1]));
  }
  emit(now_us, "safe_stop", detail);
  enter(PlanState::kSafeStop, reason, now_us);
}

SafetyAction VehicleSession::apply_safety(uint64_t now_us) {
  if (moving() && !link_ok()) {
    safe_stop(health_ == LinkHealth::kStateStale ? PlanReason::kStateStale : PlanReason::kLinkLost, now_us);
    return SafetyAction::kStopped;
  }
  if (state_ == PlanState::kSafeStop && link_ok() &&
      (reason_ == PlanReason::kLinkLost || reason_ == PlanReason::kStateStale) &&
      now_us - health_ok_since_us_ >= config_.resume_after_us && mission_.have_goal) {
    ++counters_->resumes;
    emit(now_us, "resume", "why=link_ok");
    enter(PlanState::kPlanning, PlanReason::kNone, now_us);
    return SafetyAction::kResumed;
  }
  return SafetyAction::kNone;
}

bool VehicleSession::next_command(uint64_t now_us, CommandOutcome* out) {
  MissionCommand command;
  if (link_->pop_command(&command) != Status::kOk) return false;
  ++counters_->commands;
  out->was_moving = moving();
  const Mission before = mission_;
  CommandEffect effect = apply_command(command, state_, reason_, &mission_);
  out->effect = effect;
  if (effect == CommandEffect::kDuplicate) {
    ++counters_->duplicate_commands;
    return true;
  }
  char detail[128];
  describe_command(effect, command, mission_, "", detail, sizeof(detail));
  if (effect == CommandEffect::kNewGoal && !config_.accepts_goals) {
    mission_ = before;  // a 2-D goal means nothing to a preloaded mission
    snprintf(detail, sizeof(detail), "cmd=set_goal mission=%u rejected=flies_its_preloaded_mission",
             command.mission_id);
    effect = out->effect = CommandEffect::kRejected;
  }
  emit(now_us, "command", detail);
  switch (effect) {
    case CommandEffect::kDuplicate: break;
    case CommandEffect::kRejected:
      ++counters_->rejected_commands;
      status_dirty_ = true;
      break;
    case CommandEffect::kNewGoal:
      if (config_.car) {
        // A car's goal state needs a heading: facing away from where it is, at rest (the
        // evaluation's rule; reaching it is positional, any heading).
        const float away = atan2f(mission_.goal[1] - position_m_[1], mission_.goal[0] - position_m_[0]);
        const float goal[planners::kCarStateDim] = {mission_.goal[0], mission_.goal[1], cosf(away),
                                                    sinf(away), 0.0f};
        follower_.begin_mission(goal, planners::kCarStateDim);
      } else {
        follower_.begin_mission(mission_.goal, 2);
      }
      plan_ = planners::Plan();
      if (out->was_moving) hold_here();  // stop and wait for its start
      enter(PlanState::kIdle, PlanReason::kNone, now_us);
      status_dirty_ = true;
      break;
    case CommandEffect::kStart: enter(PlanState::kPlanning, PlanReason::kNone, now_us); break;
    case CommandEffect::kAbort:
      hold_here();
      enter(PlanState::kSafeStop, PlanReason::kAborted, now_us);
      break;
  }
  return true;
}

bool VehicleSession::fly(const planners::Plan& plan, PlanReason reason, uint64_t now_us) {
  if (plan.steps < 2 || plan.state_dim < 2 || plan.states.size() != size_t{plan.steps} * plan.state_dim ||
      plan.states.size() > plan_states_.size() || (config_.car && plan.state_dim != planners::kCarStateDim)) {
    return false;
  }
  memcpy(plan_states_.data(), plan.states.data(), plan.states.size_bytes());
  plan_ = plan;
  plan_.states = Span<const float>(plan_states_.data(), plan.states.size());
  plan_.times_s = Span<const float>();
  plan_.waypoints = Span<const planners::Waypoint>();
  follower_.follow(plan_, now_us);
  ++plan_id_;
  chunks_total_ = chunk_count(plan_.steps);
  chunks_next_ = 0;
  release_hold();  // the plan's first setpoint goes out now
  enter(PlanState::kExecuting, reason, now_us);
  return true;
}

void VehicleSession::fail_plan(PlanReason reason, uint64_t now_us) {
  ++counters_->plan_failures;
  plan_ = planners::Plan();
  enter(PlanState::kFailed, reason, now_us);
}

planners::FollowDecision VehicleSession::track(uint64_t now_us) {
  const planners::FollowDecision decision = follower_.check(plan_start(), now_us);
  switch (decision) {
    case planners::FollowDecision::kNoPlan:
    case planners::FollowDecision::kFollow: break;
    case planners::FollowDecision::kReached:
      ++counters_->missions_reached;
      hold_here();
      enter(PlanState::kReached, PlanReason::kNone, now_us);
      break;
    case planners::FollowDecision::kGiveUp:
      ++counters_->plan_failures;
      hold_here();
      enter(PlanState::kFailed, PlanReason::kNoPath, now_us);
      break;
    case planners::FollowDecision::kReplanDrift:
    case planners::FollowDecision::kReplanStuck:  // next_request() carries the block
    case planners::FollowDecision::kReplanExhausted: {
      char detail[96];
      snprintf(detail, sizeof(detail), "why=%s drift_m=%.2f index=%u",
               planners::follow_decision_name(decision), static_cast<double>(follower_.last_drift_m()),
               follower_.due_index(now_us));
      emit(now_us, "replan_needed", detail);
      follower_.count_replan();
      enter(PlanState::kPlanning, PlanReason::kNone, now_us);
      break;
    }
  }
  return decision;
}

SetpointDue VehicleSession::setpoint_due(uint64_t now_us, bool flying) const {
  const bool fly = state_ == PlanState::kExecuting && flying && !holding_ && have_state_;
  if (!fly && !holding_) return SetpointDue::kNone;
  if (setpoint_sent_once_ && now_us - last_setpoint_us_ < config_.setpoint_period_us)
    return SetpointDue::kNone;
  return fly ? SetpointDue::kFly : SetpointDue::kHold;
}

void VehicleSession::setpoint_sent(Status written, uint64_t now_us) {
  if (written != Status::kOk) {
    ++counters_->tx_failures;
    return;
  }
  ++counters_->setpoints_sent;
  setpoint_sent_once_ = true;
  last_setpoint_us_ = now_us;
}

void VehicleSession::send_drone_setpoint(const hal::can::DroneSetpoint& setpoint, uint64_t now_us) {
  const Status written = vehicle_->write_drone_setpoint(setpoint, now_us);
  if (written == Status::kOk) last_drone_setpoint_ = setpoint;
  setpoint_sent(written, now_us);
}

void VehicleSession::write_status(uint64_t now_us, uint8_t progress_pct, float distance_to_goal_m) {
  hal::can::PlanStatus status;
  status.state = state_;
  status.mission_id = mission_.mission_id;
  status.reason = reason_;
  status.progress_pct = progress_pct;
  status.distance_to_goal_m = clampf(distance_to_goal_m, 0.0f, 600.0f);
  if (link_->write_status(status, now_us) != Status::kOk) {
    ++counters_->tx_failures;
    return;
  }
  ++counters_->status_sent;
  status_dirty_ = false;
  last_status_us_ = now_us;
}

// The car's setpoint: the control law on the newest state while flying; a stop (speed 0, the
// steering held where the last setpoint left it) while holding.
void VehicleSession::write_car_setpoint(SetpointDue due, uint64_t now_us) {
  hal::can::CarSetpoint sp;
  if (due == SetpointDue::kFly) {
    const planners::CarCommand command = follower_.car_command(car_state_, now_us);
    sp.speed_mps = clampf(command.target_speed_mps, -4.0f, 4.0f);
    sp.steer_rad = clampf(command.control.steer_rad, -1.5708f, 1.5708f);
  } else {
    sp.steer_rad = last_car_setpoint_.steer_rad;
    sp.flags = hal::can::kCarSetpointFlagStop;
  }
  const Status written = vehicle_->write_car_setpoint(sp, now_us);
  if (written == Status::kOk) last_car_setpoint_ = sp;
  setpoint_sent(written, now_us);
}

void VehicleSession::write_outputs(uint64_t now_us) {
  const bool has_plan = plan_.steps >= 2;
  const SetpointDue due = setpoint_due(now_us, has_plan);
  if (due != SetpointDue::kNone && config_.car) {
    write_car_setpoint(due, now_us);
  } else if (due != SetpointDue::kNone) {
    const hal::can::Setpoint sp =
        due == SetpointDue::kFly ? follow_setpoint(follower_.setpoint(now_us)) : hold_setpoint(hold_m_);
    const Status written = vehicle_->write_setpoint(sp, now_us);
    if (written == Status::kOk) last_setpoint_ = sp;
    setpoint_sent(written, now_us);
  }
  // Trajectory chunks of the plan flown, a few per step.
  const bool executing = state_ == PlanState::kExecuting && has_plan && !holding_ && have_state_;
  for (uint32_t n = 0; executing && n < config_.chunks_per_step && chunks_next_ < chunks_total_; ++n) {
    if (link_->write_chunk(plan_chunk(plan_, plan_id_, chunks_next_), now_us) != Status::kOk) {
      ++counters_->tx_failures;
      break;  // queue full: the rest goes next step
    }
    ++counters_->chunks_sent;
    ++chunks_next_;
  }
  if (status_due(now_us)) {
    const uint8_t progress = state_ == PlanState::kReached     ? 100
                             : state_ == PlanState::kExecuting ? follower_.progress_pct(now_us)
                                                               : 0;
    write_status(now_us, progress, distance_to_goal_m());
  }
}

}  // namespace xd::targets
