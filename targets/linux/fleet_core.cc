#include "fleet_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core_output.h"

namespace xd::targets {

using hal::LinkHealth;
using hal::can::MissionCommand;
using hal::can::plan_reason_name;
using hal::can::plan_state_name;
using hal::can::PlanReason;
using hal::can::PlanState;

size_t FleetCore::arena_bytes(const planners::MultiAgentPlanner& planner, uint32_t vehicles) {
  const size_t per_vehicle =
      sizeof(float) * size_t{planner.max_agent_steps()} * planner.pack().meta().state_dim;
  return size_t{vehicles} * (per_vehicle + alignof(float));
}

Status FleetCore::configure(hal::VehicleLink* const* links, uint32_t vehicles, FleetPlanWorker* worker,
                            const Clock* clock, const FleetConfig& config, EventSink* sink, Arena* arena) {
  const planners::FollowerParams& f = config.follower;
  if (links == nullptr || worker == nullptr || clock == nullptr || arena == nullptr || vehicles == 0 ||
      vehicles > kMaxFleet || vehicles != config.vehicles || f.env_step_us == 0 ||
      config.setpoint_period_us == 0 || config.status_period_us == 0 || config.chunks_per_step == 0 ||
      config.plan_deadline_us == 0 || !(f.goal_tolerance_m > 0.0f) || !(f.replan_distance_m > 0.0f)) {
    return Status::kInvalidArgument;
  }
  const planners::MultiAgentPlanner& planner = worker->planner();
  if (planner.max_agent_steps() == 0) return Status::kNotConfigured;
  if (vehicles > planner.max_agents() || planner.pack().meta().state_dim < 2) return Status::kInvalidArgument;
  for (uint32_t v = 0; v < vehicles; ++v) {
    if (links[v] == nullptr || links[v]->vehicle_index() != v) return Status::kInvalidArgument;
  }
  state_dim_ = planner.pack().meta().state_dim;
  for (uint32_t v = 0; v < vehicles; ++v) {
    vehicles_[v] = Vehicle();
    vehicles_[v].link = links[v];
    vehicles_[v].follower = planners::PlanFollower(config.follower);
    XD_RETURN_IF_ERROR(
        arena->persistent_array(size_t{planner.max_agent_steps()} * state_dim_, &vehicles_[v].plan_states));
  }
  count_ = vehicles;
  worker_ = worker;
  clock_ = clock;
  sink_ = sink;
  config_ = config;
  stats_ = FleetStats();
  flight_ = PlanInFlight();
  replan_wanted_ = planned_once_ = false;
  return Status::kOk;
}

void FleetCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

float FleetCore::distance_to_goal(const Vehicle& v) const {
  if (!v.mission.have_goal || !v.have_state) return 0.0f;
  return hypotf(v.sample.state.x_m - v.mission.goal[0], v.sample.state.y_m - v.mission.goal[1]);
}

void FleetCore::enter(uint32_t v, PlanState state, PlanReason reason, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  if (state == veh.state && reason == veh.reason) return;
  char detail[176];
  snprintf(detail, sizeof(detail),
           "vehicle=%u state=%s reason=%s mission=%u from=%s x=%.3f y=%.3f dist_m=%.2f", v,
           plan_state_name(state), plan_reason_name(reason), veh.mission.mission_id,
           plan_state_name(veh.state), static_cast<double>(veh.sample.state.x_m),
           static_cast<double>(veh.sample.state.y_m), static_cast<double>(distance_to_goal(veh)));
  veh.state = state;
  veh.reason = reason;
  veh.status_dirty = true;
  emit(now_us, "status", detail);
}

// A stop: hold the last known position with zero velocity, sent now. Without a state yet there
// is no position to hold: nothing is sent (the vehicle stops on its own on stale setpoints).
void FleetCore::command_stop(uint32_t v, PlanReason reason, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  veh.holding = veh.have_state;
  veh.hold[0] = veh.sample.state.x_m;
  veh.hold[1] = veh.sample.state.y_m;
  veh.setpoint_sent_once = false;  // forces the hold setpoint out in write_outputs()
  if (reason != PlanReason::kLinkLost && reason != PlanReason::kStateStale) return;
  ++stats_.safe_stops;
  const uint64_t latency = now_us > veh.sample.stamp_us ? now_us - veh.sample.stamp_us : 0;
  if (veh.have_state && latency > stats_.max_stop_latency_us) stats_.max_stop_latency_us = latency;
  if (veh.have_state && latency > config_.safe_stop_bound_us) {
    ++stats_.stop_bound_violations;
    emit(now_us, "stop_bound_exceeded", "the stop came later than safe_stop_bound_us");
  }
  char detail[144];
  snprintf(detail, sizeof(detail), "vehicle=%u reason=%s since_last_state_ms=%.1f hold_x=%.3f hold_y=%.3f", v,
           plan_reason_name(reason), veh.have_state ? static_cast<double>(latency) / 1000.0 : -1.0,
           static_cast<double>(veh.hold[0]), static_cast<double>(veh.hold[1]));
  emit(now_us, "safe_stop", detail);
  enter(v, PlanState::kSafeStop, reason, now_us);
}

// Something changed that the plans in force did not foresee: plan everyone under way again.
// A plan in flight is cancelled (its result will be dropped) and the next step submits anew.
void FleetCore::want_replan() {
  replan_wanted_ = true;
  if (flight_.active && !flight_.discard) {
    flight_.discard = true;
    worker_->cancel();
  }
}

void FleetCore::handle_command(uint32_t v, const MissionCommand& command, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  ++stats_.commands;
  const bool was_moving = moving(veh.state);
  const CommandEffect effect = apply_command(command, veh.state, veh.reason, &veh.mission);
  if (effect == CommandEffect::kDuplicate) {
    ++stats_.duplicate_commands;
    return;
  }
  char prefix[16], detail[144];
  snprintf(prefix, sizeof(prefix), "vehicle=%u ", v);
  describe_command(effect, command, veh.mission, prefix, detail, sizeof(detail));
  emit(now_us, "command", detail);
  switch (effect) {
    case CommandEffect::kDuplicate: return;
    case CommandEffect::kRejected:
      ++stats_.rejected_commands;
      veh.status_dirty = true;
      return;
    case CommandEffect::kNewGoal:
      veh.follower.begin_mission(veh.mission.goal, 2);
      veh.plan = planners::Plan();
      if (was_moving) {
        command_stop(v, PlanReason::kNone, now_us);  // stop and wait for its start
        want_replan();                               // the others planned with it moving
      }
      enter(v, PlanState::kIdle, PlanReason::kNone, now_us);
      veh.status_dirty = true;
      return;
    case CommandEffect::kStart:
      enter(v, PlanState::kPlanning, PlanReason::kNone, now_us);
      want_replan();
      return;
    case CommandEffect::kAbort:
      command_stop(v, PlanReason::kAborted, now_us);
      enter(v, PlanState::kSafeStop, PlanReason::kAborted, now_us);
      if (was_moving) want_replan();  // the others planned with it moving: it now stays here
      return;
  }
}

// One joint request: every vehicle under way with a fresh state is an agent from where it is;
// every other vehicle with a known position is a parked obstacle. Vehicles never heard from
// are not in the plan (there is no position to keep away from).
void FleetCore::submit_plan(uint64_t now_us) {
  FleetJob job;
  job.request = config_.request;
  job.request.seed = config_.request.seed + stats_.plans + stats_.plans_discarded;
  job.state_dim = state_dim_;
  uint32_t agents = 0, planned = 0;
  for (uint32_t v = 0; v < count_; ++v) {
    Vehicle& veh = vehicles_[v];
    veh.agent = false;
    if (!veh.have_state) continue;
    const bool under_way = moving(veh.state) && link_ok(veh) && veh.mission.have_goal;
    float* start = job.starts + size_t{agents} * state_dim_;
    float* goal = job.goals + size_t{agents} * state_dim_;
    start[0] = veh.sample.state.x_m;
    start[1] = veh.sample.state.y_m;
    goal[0] = under_way ? veh.mission.goal[0] : start[0];
    goal[1] = under_way ? veh.mission.goal[1] : start[1];
    job.parked[agents] = under_way ? 0 : 1;  // higher state dims stay 0 (the point maze's are x, y)
    veh.agent = under_way;
    veh.agent_index = agents;
    planned += under_way ? 1u : 0u;
    ++agents;
  }
  if (planned == 0) return;  // nobody under way: nothing to plan
  job.agents = agents;
  if (!worker_->submit(job, config_.plan_deadline_us)) return;  // still busy: the next step retries
  replan_wanted_ = false;
  flight_.begin(now_us);
  stats_.parked_agents += agents - planned;
  for (uint32_t v = 0; v < count_; ++v) {
    if (!vehicles_[v].agent) continue;
    enter(v, PlanState::kPlanning, PlanReason::kNone, now_us);
    if (!vehicles_[v].holding) command_stop(v, PlanReason::kNone, now_us);  // hold while the planner runs
  }
  char detail[96];
  snprintf(detail, sizeof(detail), "agents=%u parked=%u", planned, agents - planned);
  emit(now_us, planned_once_ ? "joint_replan" : "joint_plan", detail);
}

void FleetCore::poll_plan(uint64_t now_us) {
  if (!flight_.active) return;
  FleetResult result;
  if (!worker_->collect(&result)) {
    if (flight_.newly_overdue(now_us, config_.plan_deadline_us, config_.plan_overrun_grace_us)) {
      ++stats_.plan_overruns;
      worker_->cancel();
      emit(now_us, "plan_overrun", "the joint plan is late: cancelled, the vehicles hold");
      for (uint32_t v = 0; v < count_; ++v) {
        if (vehicles_[v].agent && vehicles_[v].state == PlanState::kPlanning) {
          enter(v, PlanState::kPlanning, PlanReason::kBudget, now_us);
        }
      }
    }
    return;
  }
  flight_.active = false;
  ++stats_.plans;
  if (planned_once_) ++stats_.replans;
  planned_once_ = true;
  if (result.latency_us > stats_.max_plan_us) stats_.max_plan_us = result.latency_us;
  char detail[192];
  snprintf(detail, sizeof(detail),
           "status=%s latency_ms=%.1f search_ms=%.1f denoise_ms=%.1f min_separation_m=%.2f conflicts_left=%u "
           "discarded=%d",
           status_name(result.status), static_cast<double>(result.latency_us) / 1000.0,
           static_cast<double>(result.stats.search_us) / 1000.0,
           static_cast<double>(result.stats.denoise_us) / 1000.0,
           static_cast<double>(result.stats.min_separation_m), result.stats.conflicting_pairs_left,
           flight_.discard ? 1 : 0);
  emit(now_us, "plan", detail);
  if (flight_.discard) {
    ++stats_.plans_discarded;
    return;  // replan_wanted_ is set: the next step plans from the new situation
  }
  const planners::MultiAgentPlanner& planner = worker_->planner();
  for (uint32_t v = 0; v < count_; ++v) {
    Vehicle& veh = vehicles_[v];
    if (!veh.agent || veh.state != PlanState::kPlanning) continue;
    if (result.status != Status::kOk) {
      ++stats_.plan_failures;
      enter(v, PlanState::kFailed, PlanReason::kNoPath, now_us);
      continue;
    }
    adopt(v, planner.agent(veh.agent_index), now_us);
  }
}

void FleetCore::adopt(uint32_t v, const planners::AgentPlan& plan, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  char detail[160];
  snprintf(detail, sizeof(detail), "vehicle=%u mission=%u outcome=%s steps=%u from_x=%.3f from_y=%.3f", v,
           veh.mission.mission_id, planners::plan_outcome_name(plan.outcome), plan.steps,
           static_cast<double>(veh.sample.state.x_m), static_cast<double>(veh.sample.state.y_m));
  emit(now_us, "vehicle_plan", detail);
  const bool usable =
      plan.steps >= 2 && plan.states.size() == size_t{plan.steps} * state_dim_ &&
      plan.states.size() <= veh.plan_states.size() &&
      (plan.outcome == planners::PlanOutcome::kExact || plan.outcome == planners::PlanOutcome::kApproximate);
  if (!usable) {
    // It stays put (held); the others planned with it where it is, so they need no replan.
    ++stats_.plan_failures;
    veh.plan = planners::Plan();
    enter(v, PlanState::kFailed,
          plan.outcome == planners::PlanOutcome::kTimeout ? PlanReason::kBudget : PlanReason::kNoPath,
          now_us);
    return;
  }
  memcpy(veh.plan_states.data(), plan.states.data(), plan.states.size_bytes());
  veh.plan = planners::Plan();
  veh.plan.outcome = plan.outcome;
  veh.plan.steps = plan.steps;
  veh.plan.state_dim = state_dim_;
  veh.plan.states = Span<const float>(veh.plan_states.data(), plan.states.size());
  veh.follower.follow(veh.plan, now_us);  // one instant for every agent: the plans share a clock
  ++veh.plan_id;
  veh.chunks_total = chunk_count(plan.steps);
  veh.chunks_next = 0;
  veh.holding = false;
  veh.setpoint_sent_once = false;
  enter(v, PlanState::kExecuting, PlanReason::kNone, now_us);
}

void FleetCore::track(uint32_t v, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  const float s[2] = {veh.sample.state.x_m, veh.sample.state.y_m};
  const planners::FollowDecision decision = veh.follower.check(s, now_us);
  switch (decision) {
    case planners::FollowDecision::kNoPlan:
    case planners::FollowDecision::kFollow: return;
    case planners::FollowDecision::kReached:
      // Its plan parks it here: the others' plans already keep away, no replan needed.
      ++stats_.missions_reached;
      command_stop(v, PlanReason::kNone, now_us);
      enter(v, PlanState::kReached, PlanReason::kNone, now_us);
      return;
    case planners::FollowDecision::kGiveUp:
      ++stats_.plan_failures;
      command_stop(v, PlanReason::kNone, now_us);
      enter(v, PlanState::kFailed, PlanReason::kNoPath, now_us);
      want_replan();  // it stops short of its goal: the others planned with it arriving
      return;
    case planners::FollowDecision::kReplanDrift:
    case planners::FollowDecision::kReplanStuck:  // no route blocks here: the prioritized planner has none
    case planners::FollowDecision::kReplanExhausted: {
      char detail[112];
      snprintf(detail, sizeof(detail), "vehicle=%u why=%s drift_m=%.2f index=%u", v,
               planners::follow_decision_name(decision), static_cast<double>(veh.follower.last_drift_m()),
               veh.follower.due_index(now_us));
      emit(now_us, "replan_needed", detail);
      veh.follower.count_replan();
      enter(v, PlanState::kPlanning, PlanReason::kNone, now_us);
      command_stop(v, PlanReason::kNone, now_us);
      want_replan();
      return;
    }
  }
}

void FleetCore::write_outputs(uint32_t v, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  const bool executing =
      veh.state == PlanState::kExecuting && veh.plan.steps >= 2 && !veh.holding && veh.have_state;
  if ((executing || veh.holding) &&
      (!veh.setpoint_sent_once || now_us - veh.last_setpoint_us >= config_.setpoint_period_us)) {
    const hal::can::Setpoint sp =
        executing ? follow_setpoint(veh.follower.setpoint(now_us)) : hold_setpoint(veh.hold);
    if (veh.link->write_setpoint(sp, now_us) == Status::kOk) {
      ++stats_.setpoints_sent;
      veh.last_setpoint = sp;
      veh.setpoint_sent_once = true;
      veh.last_setpoint_us = now_us;
    } else {
      ++stats_.tx_failures;
    }
  }
  for (uint32_t n = 0; executing && n < config_.chunks_per_step && veh.chunks_next < veh.chunks_total; ++n) {
    if (veh.link->write_chunk(plan_chunk(veh.plan, veh.plan_id, veh.chunks_next), now_us) != Status::kOk) {
      ++stats_.tx_failures;
      break;  // queue full: the rest goes next step
    }
    ++stats_.chunks_sent;
    ++veh.chunks_next;
  }
  if (veh.status_dirty || now_us - veh.last_status_us >= config_.status_period_us) {
    hal::can::PlanStatus status;
    status.state = veh.state;
    status.mission_id = veh.mission.mission_id;
    status.reason = veh.reason;
    status.progress_pct = veh.state == PlanState::kReached     ? 100
                          : veh.state == PlanState::kExecuting ? veh.follower.progress_pct(now_us)
                                                               : 0;
    status.distance_to_goal_m = clampf(distance_to_goal(veh), 0.0f, 600.0f);
    if (veh.link->write_status(status, now_us) == Status::kOk) {
      ++stats_.status_sent;
      veh.status_dirty = false;
      veh.last_status_us = now_us;
    } else {
      ++stats_.tx_failures;
    }
  }
}

void FleetCore::read_vehicle(uint32_t v, uint64_t now_us) {
  Vehicle& veh = vehicles_[v];
  hal::VehicleStateSample sample;
  if (veh.link->latest_state(&sample)) {
    veh.sample = sample;
    veh.have_state = true;
  }
  const LinkHealth health = veh.link->health(now_us);
  if (health == veh.health) return;
  char detail[112];
  snprintf(detail, sizeof(detail), "vehicle=%u health=%s from=%s", v, hal::link_health_name(health),
           hal::link_health_name(veh.health));
  emit(now_us, "link", detail);
  if (health == LinkHealth::kOk) veh.health_ok_since_us = now_us;
  veh.health = health;
}

Status FleetCore::step() {
  if (count_ == 0) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  Status read_status = Status::kOk;
  for (uint32_t v = 0; v < count_; ++v) {
    const Status s = vehicles_[v].link->read(now_us);
    if (read_status == Status::kOk) read_status = s;
    read_vehicle(v, now_us);
  }
  for (uint32_t v = 0; v < count_; ++v) {
    MissionCommand command;
    while (vehicles_[v].link->pop_command(&command) == Status::kOk) handle_command(v, command, now_us);
  }
  // Safety first, per vehicle, in the same step.
  for (uint32_t v = 0; v < count_; ++v) {
    Vehicle& veh = vehicles_[v];
    if (moving(veh.state) && !link_ok(veh)) {
      command_stop(v, stop_reason_of(veh.health), now_us);
      want_replan();  // the others go on around it, parked where it was last seen
    } else if (veh.state == PlanState::kSafeStop && link_ok(veh) &&
               (veh.reason == PlanReason::kLinkLost || veh.reason == PlanReason::kStateStale) &&
               now_us - veh.health_ok_since_us >= config_.resume_after_us && veh.mission.have_goal) {
      ++stats_.resumes;
      char detail[48];
      snprintf(detail, sizeof(detail), "vehicle=%u why=link_ok", v);
      emit(now_us, "resume", detail);
      enter(v, PlanState::kPlanning, PlanReason::kNone, now_us);
      want_replan();
    }
  }
  poll_plan(now_us);
  for (uint32_t v = 0; v < count_; ++v) {
    if (vehicles_[v].state == PlanState::kExecuting && link_ok(vehicles_[v]) && !flight_.active)
      track(v, now_us);
  }
  if (replan_wanted_ && !flight_.active) submit_plan(now_us);
  const uint64_t out_us = clock_->now_us();
  uint8_t health_flags = 0;
  bool any_safe_stop = false;
  for (uint32_t v = 0; v < count_; ++v) {
    write_outputs(v, out_us);
    if (vehicles_[v].health == LinkHealth::kOk) health_flags = static_cast<uint8_t>(health_flags | (1u << v));
    any_safe_stop = any_safe_stop || vehicles_[v].state == PlanState::kSafeStop;
  }
  const hal::can::NodeState node =
      any_safe_stop ? hal::can::NodeState::kSafeStop : hal::can::NodeState::kOperational;
  if (vehicles_[0].link->write_heartbeat_flags(node, health_flags, out_us) != Status::kOk)
    ++stats_.tx_failures;
  return read_status;
}

}  // namespace xd::targets
