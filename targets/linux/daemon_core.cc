#include "daemon_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core_output.h"
#include "mission_rules.h"

namespace xd::targets {

using hal::LinkHealth;
using hal::can::MissionCommand;
using hal::can::plan_reason_name;
using hal::can::plan_state_name;
using hal::can::PlanReason;
using hal::can::PlanState;

namespace {

float distance(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1];
  return sqrtf(dx * dx + dy * dy);
}

}  // namespace

size_t DaemonCore::arena_bytes(const planners::Planner& planner) {
  return sizeof(float) * size_t{planner.max_plan_steps()} * planner.pack().meta().state_dim + alignof(float);
}

Status DaemonCore::configure(hal::VehicleLink* link, hal::Vehicle* vehicle, PlanWorker* worker, const Clock* clock,
                             const DaemonConfig& config, EventSink* sink, Arena* arena) {
  const planners::FollowerParams& f = config.follower;
  if (link == nullptr || vehicle == nullptr || worker == nullptr || clock == nullptr || arena == nullptr ||
      f.env_step_us == 0 || config.setpoint_period_us == 0 || config.status_period_us == 0 ||
      config.chunks_per_step == 0 || config.plan_deadline_us == 0 || !(f.goal_tolerance_m > 0.0f) ||
      !(f.replan_distance_m > 0.0f)) {
    return Status::kInvalidArgument;
  }
  const planners::Planner& planner = worker->planner();
  if (!planner.configured()) return Status::kNotConfigured;
  if (planner.pack().meta().state_dim < 2) return Status::kInvalidArgument;  // x, y at least
  XD_RETURN_IF_ERROR(planner.check_request(config.request));
  XD_RETURN_IF_ERROR(arena->persistent_array(size_t{planner.max_plan_steps()} * planner.pack().meta().state_dim,
                                             &plan_states_));
  link_ = link;
  vehicle_link_ = vehicle;
  worker_ = worker;
  clock_ = clock;
  config_ = config;
  sink_ = sink;
  stats_ = DaemonStats();
  state_ = PlanState::kIdle;
  reason_ = PlanReason::kNone;
  health_ = LinkHealth::kNotConfigured;
  mission_.have_goal = have_state_ = holding_ = setpoint_sent_once_ = false;
  flight_ = PlanInFlight();
  replanning_ = false;
  plan_ = planners::Plan();
  follower_ = planners::PlanFollower(config.follower);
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
           plan_state_name(state), plan_reason_name(reason), mission_.mission_id, plan_state_name(state_),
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
    if (have_state_ && latency > config_.safe_stop_bound_us) {
      ++stats_.stop_bound_violations;
      emit(now_us, "stop_bound_exceeded", "the stop came later than safe_stop_bound_us");
    }
    char detail[128];
    snprintf(detail, sizeof(detail), "reason=%s since_last_state_ms=%.1f hold_x=%.3f hold_y=%.3f",
             plan_reason_name(reason), have_state_ ? static_cast<double>(latency) / 1000.0 : -1.0,
             static_cast<double>(hold_[0]), static_cast<double>(hold_[1]));
    emit(now_us, "safe_stop", detail);
    enter(PlanState::kSafeStop, reason, now_us);
  }
}

float DaemonCore::distance_to_goal() const {
  if (!mission_.have_goal || !have_state_) return 0.0f;
  const float s[2] = {vehicle_.state.x_m, vehicle_.state.y_m};
  return distance(s, mission_.goal);
}

uint8_t DaemonCore::progress_pct(uint64_t now_us) const {
  if (state_ == PlanState::kReached) return 100;
  if (state_ != PlanState::kExecuting) return 0;
  return follower_.progress_pct(now_us);
}

// The result of the plan in flight will not be flown (stop, abort, new goal): ask the planner
// to stop, and drop the result when it comes.
void DaemonCore::drop_plan_in_flight() {
  if (!flight_.active) return;
  flight_.discard = true;
  worker_->cancel();
}

void DaemonCore::handle_command(const MissionCommand& command, uint64_t now_us) {
  ++stats_.commands;
  const CommandEffect effect = apply_command(command, state_, reason_, &mission_);
  if (effect == CommandEffect::kDuplicate) {
    ++stats_.duplicate_commands;
    return;
  }
  char detail[128];
  describe_command(effect, command, mission_, "", detail, sizeof(detail));
  switch (effect) {
    case CommandEffect::kDuplicate: return;
    case CommandEffect::kRejected:
      ++stats_.rejected_commands;
      emit(now_us, "command", detail);
      status_dirty_ = true;
      return;
    case CommandEffect::kNewGoal:
      follower_.begin_mission(mission_.goal, 2);
      plan_ = planners::Plan();
      emit(now_us, "command", detail);
      if (moving(state_)) {
        // A new goal while moving: stop and wait for its start.
        command_stop(PlanReason::kNone, now_us);
        drop_plan_in_flight();
      }
      enter(PlanState::kIdle, PlanReason::kNone, now_us);
      status_dirty_ = true;
      return;
    case CommandEffect::kStart:
      emit(now_us, "command", detail);
      replanning_ = false;
      enter(PlanState::kPlanning, PlanReason::kNone, now_us);
      return;
    case CommandEffect::kAbort:
      emit(now_us, "command", detail);
      drop_plan_in_flight();
      command_stop(PlanReason::kAborted, now_us);
      enter(PlanState::kSafeStop, PlanReason::kAborted, now_us);
      return;
  }
}

// Hands the next request to the worker; the vehicle holds until the plan is back.
void DaemonCore::submit_plan(uint64_t now_us) {
  if (flight_.active) return;  // the previous (dropped) result is still on its way
  planners::PlanRequest request = config_.request;
  const float here[2] = {vehicle_.state.x_m, vehicle_.state.y_m};
  follower_.next_request(here, &request);
  request.seed = config_.request.seed + stats_.plans;
  if (!worker_->submit(request, config_.plan_deadline_us)) return;  // busy: next step
  if (!holding_) command_stop(PlanReason::kNone, now_us);  // hold while the planner runs
  flight_.begin(now_us);
}

void DaemonCore::poll_plan(uint64_t now_us) {
  if (!flight_.active) return;
  PlanResult result;
  if (!worker_->collect(&result)) {
    if (flight_.newly_overdue(now_us, config_.plan_deadline_us, config_.plan_overrun_grace_us)) {
      // The vehicle keeps holding; the result, when it comes, is judged as usual.
      ++stats_.plan_overruns;
      worker_->cancel();
      char detail[96];
      snprintf(detail, sizeof(detail), "mission=%u waited_ms=%.1f deadline_ms=%.1f", mission_.mission_id,
               static_cast<double>(now_us - flight_.submitted_us) / 1000.0,
               static_cast<double>(config_.plan_deadline_us) / 1000.0);
      emit(now_us, "plan_overrun", detail);
      enter(PlanState::kPlanning, PlanReason::kBudget, now_us);
    }
    return;
  }
  flight_.active = false;
  ++stats_.plans;
  if (result.latency_us > stats_.max_plan_us) stats_.max_plan_us = result.latency_us;
  if (flight_.discard || state_ != PlanState::kPlanning) {
    ++stats_.plans_discarded;
    emit(now_us, "plan_dropped", "why=stopped_while_planning");
    return;
  }
  adopt(result, now_us);
}

void DaemonCore::adopt(const PlanResult& result, uint64_t now_us) {
  const planners::Plan& plan = result.plan;
  char detail[256];
  snprintf(detail, sizeof(detail),
           "mission=%u outcome=%s source=%s cut_short=%d status=%s steps=%u segments=%u latency_ms=%.1f "
           "from_x=%.3f from_y=%.3f route_blocks=%u block_added=%d",
           mission_.mission_id, planners::plan_outcome_name(plan.outcome),
           planners::plan_source_name(plan.source), plan.cut_short ? 1 : 0, status_name(result.status),
           plan.steps, plan.stats.segments, static_cast<double>(result.latency_us) / 1000.0,
           static_cast<double>(vehicle_.state.x_m), static_cast<double>(vehicle_.state.y_m),
           plan.stats.blocks, plan.stats.block_added ? 1 : 0);
  emit(now_us, replanning_ ? "replan" : "plan", detail);

  const bool usable = result.status == Status::kOk && plan.steps >= 2 && plan.state_dim >= 2 &&
                      size_t{plan.steps} * plan.state_dim <= plan_states_.size() &&
                      (plan.outcome == planners::PlanOutcome::kExact ||
                       plan.outcome == planners::PlanOutcome::kApproximate ||
                       plan.outcome == planners::PlanOutcome::kUnreachable);
  if (!usable) {
    ++stats_.plan_failures;
    plan_ = planners::Plan();
    enter(PlanState::kFailed,
          plan.outcome == planners::PlanOutcome::kTimeout ? PlanReason::kBudget : PlanReason::kNoPath, now_us);
    return;
  }
  // Fly a copy: the planner's buffers belong to the worker from the next submit on.
  memcpy(plan_states_.data(), plan.states.data(), plan.states.size_bytes());
  plan_ = plan;
  plan_.states = Span<const float>(plan_states_.data(), plan.states.size());
  plan_.times_s = Span<const float>();
  plan_.waypoints = Span<const planners::Waypoint>();
  follower_.follow(plan_, now_us);
  if (plan.cut_short) ++stats_.plans_cut_short;
  ++plan_id_;
  chunks_total_ = chunk_count(plan_.steps);
  chunks_next_ = 0;
  holding_ = false;
  setpoint_sent_once_ = false;  // first setpoint of the plan goes out now
  enter(PlanState::kExecuting, plan.cut_short ? PlanReason::kBudget : PlanReason::kNone, now_us);
}

void DaemonCore::track(uint64_t now_us) {
  const float s[2] = {vehicle_.state.x_m, vehicle_.state.y_m};
  const planners::FollowDecision decision = follower_.check(s, now_us);
  switch (decision) {
    case planners::FollowDecision::kNoPlan:
    case planners::FollowDecision::kFollow:
      return;
    case planners::FollowDecision::kReached:
      ++stats_.missions_reached;
      command_stop(PlanReason::kNone, now_us);
      enter(PlanState::kReached, PlanReason::kNone, now_us);
      return;
    case planners::FollowDecision::kGiveUp:
      ++stats_.plan_failures;
      command_stop(PlanReason::kNone, now_us);
      enter(PlanState::kFailed, PlanReason::kNoPath, now_us);
      return;
    case planners::FollowDecision::kReplanDrift:
    case planners::FollowDecision::kReplanStuck:  // next_request() carries the block
    case planners::FollowDecision::kReplanExhausted: {
      char detail[96];
      snprintf(detail, sizeof(detail), "why=%s drift_m=%.2f index=%u", planners::follow_decision_name(decision),
               static_cast<double>(follower_.last_drift_m()), follower_.due_index(now_us));
      emit(now_us, "replan_needed", detail);
      follower_.count_replan();
      ++stats_.replans;
      replanning_ = true;
      enter(PlanState::kPlanning, PlanReason::kNone, now_us);
      submit_plan(now_us);
      return;
    }
  }
}

void DaemonCore::write_outputs(uint64_t now_us) {
  using hal::can::Setpoint;
  const bool executing = state_ == PlanState::kExecuting && plan_.steps >= 2 && !holding_ && have_state_;
  if ((executing || holding_) &&
      (!setpoint_sent_once_ || now_us - last_setpoint_us_ >= config_.setpoint_period_us)) {
    const Setpoint sp = executing ? follow_setpoint(follower_.setpoint(now_us)) : hold_setpoint(hold_);
    if (vehicle_link_->write_setpoint(sp, now_us) == Status::kOk) {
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
    if (link_->write_chunk(plan_chunk(plan_, plan_id_, chunks_next_), now_us) != Status::kOk) {
      ++stats_.tx_failures;
      break;  // queue full: the rest goes next step
    }
    ++stats_.chunks_sent;
    ++chunks_next_;
  }
  if (status_dirty_ || now_us - last_status_us_ >= config_.status_period_us) {
    hal::can::PlanStatus status;
    status.state = state_;
    status.mission_id = mission_.mission_id;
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
  if (link_->write_heartbeat(node_state_of(state_), now_us) != Status::kOk) ++stats_.tx_failures;
}

Status DaemonCore::step() {
  if (link_ == nullptr) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  const Status read_status = read_links(link_, vehicle_link_, now_us);

  hal::VehicleStateSample sample;
  if (vehicle_link_->latest_state(&sample)) {
    vehicle_ = sample;
    have_state_ = true;
  }
  const LinkHealth health = vehicle_link_->health(now_us);
  if (health != health_) {
    char detail[96];
    health_change_detail(health, health_, detail, sizeof(detail));
    emit(now_us, "link", detail);
    if (health == LinkHealth::kOk) health_ok_since_us_ = now_us;
    health_ = health;
  }

  MissionCommand command;
  while (link_->pop_command(&command) == Status::kOk) handle_command(command, now_us);

  const bool link_ok = health == LinkHealth::kOk && have_state_;
  if (moving(state_) && !link_ok) {
    drop_plan_in_flight();
    command_stop(stop_reason_of(health), now_us);
  } else if (state_ == PlanState::kSafeStop && link_ok &&
             (reason_ == PlanReason::kLinkLost || reason_ == PlanReason::kStateStale) &&
             now_us - health_ok_since_us_ >= config_.resume_after_us && mission_.have_goal) {
    ++stats_.resumes;
    emit(now_us, "resume", "why=link_ok");
    replanning_ = true;
    enter(PlanState::kPlanning, PlanReason::kNone, now_us);
  }

  poll_plan(now_us);
  if (state_ == PlanState::kPlanning && link_ok) {
    submit_plan(now_us);
  } else if (state_ == PlanState::kExecuting && link_ok) {
    track(now_us);
  }
  write_outputs(clock_->now_us());
  return read_status;
}

}  // namespace xd::targets
