#include "daemon_core.h"

#include <math.h>
#include <stdio.h>

namespace xd::targets {

using hal::LinkHealth;
using hal::can::MissionCommand;
using hal::can::MissionCommandCode;
using hal::can::PlanReason;
using hal::can::PlanState;

namespace {

constexpr float kPlanStep_s = 0.1f;  // one plan state per OGBench env step

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

float distance(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1];
  return sqrtf(dx * dx + dy * dy);
}

PlanReason reason_of(LinkHealth health) {
  return health == LinkHealth::kStateStale ? PlanReason::kStateStale : PlanReason::kLinkLost;
}

bool moving(PlanState s) { return s == PlanState::kPlanning || s == PlanState::kExecuting; }

}  // namespace

const char* plan_state_name(PlanState state) {
  switch (state) {
    case PlanState::kIdle: return "idle";
    case PlanState::kPlanning: return "planning";
    case PlanState::kExecuting: return "executing";
    case PlanState::kReached: return "reached";
    case PlanState::kFailed: return "failed";
    case PlanState::kSafeStop: return "safe_stop";
  }
  return "unknown";
}

const char* plan_reason_name(PlanReason reason) {
  switch (reason) {
    case PlanReason::kNone: return "none";
    case PlanReason::kLinkLost: return "link_lost";
    case PlanReason::kStateStale: return "state_stale";
    case PlanReason::kAborted: return "aborted";
    case PlanReason::kNoPath: return "no_path";
    case PlanReason::kBudget: return "budget";
  }
  return "unknown";
}

Status DaemonCore::configure(hal::VehicleLink* link, planners::Planner* planner, const Clock* clock,
                             const DaemonConfig& config, EventSink* sink) {
  if (link == nullptr || planner == nullptr || clock == nullptr || config.env_step_us == 0 ||
      config.setpoint_period_us == 0 || config.status_period_us == 0 || config.chunks_per_step == 0 ||
      !(config.goal_tolerance_m > 0.0f) || !(config.replan_distance_m > 0.0f)) {
    return Status::kInvalidArgument;
  }
  if (!planner->configured()) return Status::kNotConfigured;
  link_ = link;
  planner_ = planner;
  clock_ = clock;
  config_ = config;
  sink_ = sink;
  stats_ = DaemonStats();
  state_ = PlanState::kIdle;
  reason_ = PlanReason::kNone;
  health_ = LinkHealth::kNotConfigured;
  have_goal_ = have_state_ = holding_ = setpoint_sent_once_ = false;
  plan_ = planners::Plan();
  status_dirty_ = true;
  return Status::kOk;
}

void DaemonCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

void DaemonCore::enter(PlanState state, PlanReason reason, uint64_t now_us) {
  if (state == state_ && reason == reason_) return;
  char detail[160];
  snprintf(detail, sizeof(detail), "state=%s reason=%s mission=%u from=%s x=%.3f y=%.3f dist_m=%.2f",
           plan_state_name(state), plan_reason_name(reason), mission_id_, plan_state_name(state_),
           static_cast<double>(vehicle_.state.x_m), static_cast<double>(vehicle_.state.y_m),
           static_cast<double>(distance_to_goal()));
  state_ = state;
  reason_ = reason;
  status_dirty_ = true;
  emit(now_us, "status", detail);
}

// A stop: hold the last known position with zero velocity, sent now (not at the next period).
// Without any state yet there is no position to hold: send nothing (the vehicle stops on its
// own when setpoints are stale) rather than a setpoint at a made-up position.
void DaemonCore::command_stop(PlanReason reason, uint64_t now_us) {
  holding_ = have_state_;
  hold_[0] = vehicle_.state.x_m;
  hold_[1] = vehicle_.state.y_m;
  last_setpoint_us_ = 0;
  setpoint_sent_once_ = false;  // forces the hold setpoint out in write_outputs()
  if (reason == PlanReason::kLinkLost || reason == PlanReason::kStateStale) {
    ++stats_.safe_stops;
    const uint64_t latency = now_us > vehicle_.stamp_us ? now_us - vehicle_.stamp_us : 0;
    if (have_state_ && latency > stats_.max_stop_latency_us) stats_.max_stop_latency_us = latency;
    char detail[128];
    snprintf(detail, sizeof(detail), "reason=%s since_last_state_ms=%.1f hold_x=%.3f hold_y=%.3f",
             plan_reason_name(reason), have_state_ ? static_cast<double>(latency) / 1000.0 : -1.0,
             static_cast<double>(hold_[0]), static_cast<double>(hold_[1]));
    emit(now_us, "safe_stop", detail);
    enter(PlanState::kSafeStop, reason, now_us);
  }
}

float DaemonCore::distance_to_goal() const {
  if (!have_goal_ || !have_state_) return 0.0f;
  const float s[2] = {vehicle_.state.x_m, vehicle_.state.y_m};
  return distance(s, goal_);
}

uint32_t DaemonCore::due_index(uint64_t now_us) const {
  if (plan_.steps == 0) return 0;
  const uint64_t elapsed = now_us > plan_t0_us_ ? now_us - plan_t0_us_ : 0;
  const uint64_t i = 1 + elapsed / config_.env_step_us;
  return static_cast<uint32_t>(i < plan_.steps ? i : plan_.steps - 1);
}

uint8_t DaemonCore::progress_pct(uint64_t now_us) const {
  if (state_ == PlanState::kReached) return 100;
  if (state_ != PlanState::kExecuting || plan_.steps < 2) return 0;
  return static_cast<uint8_t>(100u * due_index(now_us) / (plan_.steps - 1));
}

void DaemonCore::handle_command(const MissionCommand& command, uint64_t now_us) {
  ++stats_.commands;
  char detail[128];
  switch (command.command) {
    case MissionCommandCode::kSetGoal: {
      const bool same = have_goal_ && command.mission_id == mission_id_ && command.goal_x_m == goal_[0] &&
                        command.goal_y_m == goal_[1];
      if (same) {
        ++stats_.duplicate_commands;
        return;
      }
      have_goal_ = true;
      mission_id_ = command.mission_id;
      goal_[0] = command.goal_x_m;
      goal_[1] = command.goal_y_m;
      mission_replans_ = 0;
      snprintf(detail, sizeof(detail), "cmd=set_goal mission=%u goal_x=%.3f goal_y=%.3f", mission_id_,
               static_cast<double>(goal_[0]), static_cast<double>(goal_[1]));
      emit(now_us, "command", detail);
      if (moving(state_)) {
        // A new goal while moving: stop and wait for its start.
        command_stop(PlanReason::kNone, now_us);
      }
      enter(PlanState::kIdle, PlanReason::kNone, now_us);
      status_dirty_ = true;
      return;
    }
    case MissionCommandCode::kStart: {
      if (!have_goal_ || command.mission_id != mission_id_) {
        ++stats_.rejected_commands;
        snprintf(detail, sizeof(detail), "cmd=start mission=%u rejected=no_goal_for_mission", command.mission_id);
        emit(now_us, "command", detail);
        status_dirty_ = true;
        return;
      }
      if (state_ != PlanState::kIdle) {
        ++stats_.duplicate_commands;  // already started (or finished) this mission
        return;
      }
      snprintf(detail, sizeof(detail), "cmd=start mission=%u", mission_id_);
      emit(now_us, "command", detail);
      enter(PlanState::kPlanning, PlanReason::kNone, now_us);
      return;
    }
    case MissionCommandCode::kAbort: {
      if (state_ == PlanState::kSafeStop && reason_ == PlanReason::kAborted &&
          command.mission_id == mission_id_) {
        ++stats_.duplicate_commands;
        return;
      }
      snprintf(detail, sizeof(detail), "cmd=abort mission=%u", command.mission_id);
      emit(now_us, "command", detail);
      if (command.mission_id != mission_id_) mission_id_ = command.mission_id;
      have_goal_ = false;
      command_stop(PlanReason::kAborted, now_us);
      enter(PlanState::kSafeStop, PlanReason::kAborted, now_us);
      return;
    }
  }
}

void DaemonCore::plan_from_here(uint64_t now_us) {
  // Hold while the planner runs: the vehicle must not coast on an old plan's setpoints.
  command_stop(PlanReason::kNone, now_us);
  write_outputs(now_us);

  planners::PlanRequest request = config_.request;
  request.start[0] = vehicle_.state.x_m;
  request.start[1] = vehicle_.state.y_m;
  request.goal[0] = goal_[0];
  request.goal[1] = goal_[1];
  request.seed = config_.request.seed + stats_.plans;
  const bool replan = mission_replans_ > 0 || state_ == PlanState::kExecuting;
  if (replan && plan_.steps > 0 && first_plan_steps_ > 0 && first_plan_segments_ > 0 && request.segments == 0) {
    // K shrinks with what is left of the current plan, as in tools/eval/closed_loop.cc.
    const uint32_t due = due_index(now_us);
    const uint32_t remaining = plan_.steps > due ? plan_.steps - due : 1;
    const uint32_t k = (first_plan_segments_ * remaining + first_plan_steps_ - 1) / first_plan_steps_;
    request.segments = k < 1 ? 1 : (k > first_plan_segments_ ? first_plan_segments_ : k);
  }
  Budget budget;
  budget.clock = clock_;
  budget.deadline = Deadline::after(*clock_, config_.plan_deadline_us);
  const uint64_t t0 = clock_->now_us();
  const Status status = planner_->plan(request, budget, &plan_);
  const uint64_t t1 = clock_->now_us();
  ++stats_.plans;
  if (t1 - t0 > stats_.max_plan_us) stats_.max_plan_us = t1 - t0;

  char detail[200];
  snprintf(detail, sizeof(detail),
           "mission=%u outcome=%s status=%s steps=%u segments=%u latency_ms=%.1f from_x=%.3f from_y=%.3f",
           mission_id_, planners::plan_outcome_name(plan_.outcome), status_name(status), plan_.steps,
           plan_.stats.segments, static_cast<double>(t1 - t0) / 1000.0, static_cast<double>(request.start[0]),
           static_cast<double>(request.start[1]));
  emit(t1, replan ? "replan" : "plan", detail);

  const bool usable = status == Status::kOk && plan_.steps >= 2 && plan_.state_dim >= 2 &&
                      (plan_.outcome == planners::PlanOutcome::kExact ||
                       plan_.outcome == planners::PlanOutcome::kApproximate ||
                       plan_.outcome == planners::PlanOutcome::kUnreachable);
  if (!usable) {
    ++stats_.plan_failures;
    plan_.steps = 0;
    enter(PlanState::kFailed,
          plan_.outcome == planners::PlanOutcome::kTimeout ? PlanReason::kBudget : PlanReason::kNoPath, t1);
    return;
  }
  // A long plan() call left a backlog of (now stale) frames: read it all, so that the state
  // the plan is tracked from and the link health are current. Bounded: 16 reads.
  for (int n = 0; n < 16; ++n) {
    const uint32_t before = link_->stats().rx_frames;
    (void)link_->read(clock_->now_us());
    if (link_->stats().rx_frames == before) break;
  }
  hal::VehicleStateSample sample;
  if (link_->latest_state(&sample)) vehicle_ = sample;
  if (!replan) {
    first_plan_steps_ = plan_.steps;
    first_plan_segments_ = plan_.stats.segments;
  }
  plan_t0_us_ = clock_->now_us();
  ++plan_id_;
  chunks_total_ = (plan_.steps + hal::can::kTrajectoryPointsPerChunk - 1) / hal::can::kTrajectoryPointsPerChunk;
  if (chunks_total_ > 65535u / hal::can::kTrajectoryPointsPerChunk) {
    chunks_total_ = 65535u / hal::can::kTrajectoryPointsPerChunk;
  }
  chunks_next_ = 0;
  holding_ = false;
  setpoint_sent_once_ = false;  // first setpoint of the plan goes out now
  enter(PlanState::kExecuting, PlanReason::kNone, t1);
}

void DaemonCore::track(uint64_t now_us) {
  const float s[2] = {vehicle_.state.x_m, vehicle_.state.y_m};
  if (distance(s, goal_) <= config_.goal_tolerance_m) {
    ++stats_.missions_reached;
    command_stop(PlanReason::kNone, now_us);
    enter(PlanState::kReached, PlanReason::kNone, now_us);
    return;
  }
  const uint32_t i = due_index(now_us);
  const float drift = distance(s, plan_.state(i));
  const uint64_t exhausted_at = plan_t0_us_ + uint64_t{plan_.steps} * config_.env_step_us;
  const bool exhausted = now_us > exhausted_at + uint64_t{config_.exhausted_steps} * config_.env_step_us;
  if (drift > config_.replan_distance_m || exhausted) {
    if (mission_replans_ >= config_.max_replans) {
      ++stats_.plan_failures;
      command_stop(PlanReason::kNone, now_us);
      enter(PlanState::kFailed, PlanReason::kNoPath, now_us);
      return;
    }
    char detail[96];
    snprintf(detail, sizeof(detail), "why=%s drift_m=%.2f index=%u", exhausted ? "exhausted" : "drift",
             static_cast<double>(drift), i);
    emit(now_us, "replan_needed", detail);
    ++mission_replans_;
    ++stats_.replans;
    plan_from_here(now_us);
  }
}

void DaemonCore::write_outputs(uint64_t now_us) {
  using hal::can::Setpoint;
  const bool executing = state_ == PlanState::kExecuting && plan_.steps >= 2 && !holding_ && have_state_;
  if ((executing || holding_) &&
      (!setpoint_sent_once_ || now_us - last_setpoint_us_ >= config_.setpoint_period_us)) {
    Setpoint sp;
    if (executing) {
      const uint32_t i = due_index(now_us);
      const uint32_t j = i + 1 < plan_.steps ? i + 1 : i;
      sp.x_m = plan_.state(i)[0];
      sp.y_m = plan_.state(i)[1];
      sp.vx_mps = clampf((plan_.state(j)[0] - sp.x_m) / kPlanStep_s, -2.5f, 2.5f);
      sp.vy_mps = clampf((plan_.state(j)[1] - sp.y_m) / kPlanStep_s, -2.5f, 2.5f);
    } else {
      sp.x_m = hold_[0];
      sp.y_m = hold_[1];
    }
    sp.x_m = clampf(sp.x_m, -60.0f, 60.0f);
    sp.y_m = clampf(sp.y_m, -60.0f, 60.0f);
    if (link_->write_setpoint(sp, now_us) == Status::kOk) {
      ++stats_.setpoints_sent;
      last_setpoint_ = sp;
      setpoint_sent_once_ = true;
      last_setpoint_us_ = now_us;
    } else {
      ++stats_.tx_failures;
    }
  }
  // Trajectory chunks of the current plan, a few per step.
  for (uint32_t n = 0; executing && n < config_.chunks_per_step && chunks_next_ < chunks_total_; ++n) {
    hal::can::TrajectoryChunk chunk;
    chunk.plan_id = plan_id_;
    const uint32_t first = chunks_next_ * hal::can::kTrajectoryPointsPerChunk;
    chunk.start_index = static_cast<uint16_t>(first);
    const uint32_t left = plan_.steps - first;
    chunk.point_count = static_cast<uint8_t>(left < hal::can::kTrajectoryPointsPerChunk
                                                 ? left : hal::can::kTrajectoryPointsPerChunk);
    chunk.point_dt_ms = 100;
    for (uint32_t k = 0; k < chunk.point_count; ++k) {
      chunk.x_m[k] = clampf(plan_.state(first + k)[0], -60.0f, 60.0f);
      chunk.y_m[k] = clampf(plan_.state(first + k)[1], -60.0f, 60.0f);
    }
    if (link_->write_chunk(chunk, now_us) != Status::kOk) {
      ++stats_.tx_failures;
      break;  // queue full: the rest goes next step
    }
    ++stats_.chunks_sent;
    ++chunks_next_;
  }
  if (status_dirty_ || now_us - last_status_us_ >= config_.status_period_us) {
    hal::can::PlanStatus status;
    status.state = state_;
    status.mission_id = mission_id_;
    status.reason = reason_;
    status.progress_pct = progress_pct(now_us);
    status.distance_to_goal_m = clampf(distance_to_goal(), 0.0f, 600.0f);
    if (link_->write_status(status, now_us) == Status::kOk) {
      ++stats_.status_sent;
      status_dirty_ = false;
      last_status_us_ = now_us;
    } else {
      ++stats_.tx_failures;
    }
  }
  const hal::can::NodeState node = state_ == PlanState::kSafeStop ? hal::can::NodeState::kSafeStop
                                                                   : hal::can::NodeState::kOperational;
  if (link_->write_heartbeat(node, now_us) != Status::kOk) ++stats_.tx_failures;
}

Status DaemonCore::step() {
  if (link_ == nullptr) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  const Status read_status = link_->read(now_us);

  hal::VehicleStateSample sample;
  if (link_->latest_state(&sample)) {
    vehicle_ = sample;
    have_state_ = true;
  }
  const LinkHealth health = link_->health(now_us);
  if (health != health_) {
    char detail[96];
    snprintf(detail, sizeof(detail), "health=%s from=%s", hal::link_health_name(health), hal::link_health_name(health_));
    emit(now_us, "link", detail);
    if (health == LinkHealth::kOk) health_ok_since_us_ = now_us;
    health_ = health;
  }

  MissionCommand command;
  while (link_->pop_command(&command) == Status::kOk) handle_command(command, now_us);

  const bool link_ok = health == LinkHealth::kOk && have_state_;
  if (moving(state_) && !link_ok) {
    command_stop(reason_of(health), now_us);
  } else if (state_ == PlanState::kSafeStop && link_ok &&
             (reason_ == PlanReason::kLinkLost || reason_ == PlanReason::kStateStale) &&
             now_us - health_ok_since_us_ >= config_.resume_after_us && have_goal_) {
    ++stats_.resumes;
    emit(now_us, "resume", "why=link_ok");
    enter(PlanState::kPlanning, PlanReason::kNone, now_us);
  }

  if (state_ == PlanState::kPlanning && link_ok) {
    plan_from_here(now_us);
  } else if (state_ == PlanState::kExecuting && link_ok) {
    track(now_us);
  }
  write_outputs(clock_->now_us());
  return read_status;
}

}  // namespace xd::targets
