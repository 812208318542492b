#include "fleet_core.h"

#include <stdio.h>

#include "core_output.h"

namespace xd::targets {

using hal::LinkHealth;
using hal::can::PlanReason;
using hal::can::PlanState;

size_t FleetCore::arena_bytes(const planners::MultiAgentPlanner& planner, uint32_t vehicles) {
  return size_t{vehicles} *
         VehicleSession::arena_bytes(size_t{planner.max_agent_steps()} * planner.pack().meta().state_dim);
}

Status FleetCore::configure(hal::VehicleLink* const* links, uint32_t vehicles, FleetPlanWorker* worker,
                            const Clock* clock, const FleetConfig& config, EventSink* sink, Arena* arena) {
  SessionConfig session;
  static_cast<SessionParams&>(session) = config;
  if (links == nullptr || worker == nullptr || clock == nullptr || arena == nullptr || vehicles == 0 ||
      vehicles > kMaxFleet || vehicles != config.vehicles || !VehicleSession::valid(session) ||
      config.plan_deadline_us == 0) {
    return Status::kInvalidArgument;
  }
  const planners::MultiAgentPlanner& planner = worker->planner();
  if (planner.max_agent_steps() == 0) return Status::kNotConfigured;
  if (vehicles > planner.max_agents() || planner.pack().meta().state_dim < 2) return Status::kInvalidArgument;
  for (uint32_t v = 0; v < vehicles; ++v) {
    if (links[v] == nullptr || links[v]->vehicle_index() != v) return Status::kInvalidArgument;
  }
  state_dim_ = planner.pack().meta().state_dim;
  stats_ = FleetStats();
  for (uint32_t v = 0; v < vehicles; ++v) {
    vehicles_[v].agent = false;
    session.vehicle_label = static_cast<int32_t>(v);
    XD_RETURN_IF_ERROR(vehicles_[v].session.configure(
        links[v], links[v], session, size_t{planner.max_agent_steps()} * state_dim_, &stats_, sink, arena));
  }
  heartbeat_link_ = links[0];
  count_ = vehicles;
  worker_ = worker;
  clock_ = clock;
  sink_ = sink;
  config_ = config;
  flight_ = PlanInFlight();
  replan_wanted_ = planned_once_ = false;
  return Status::kOk;
}

void FleetCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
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

// The fleet's part of a command the session applied: the others planned with this vehicle
// moving (or parked), so a change of that means a joint replan.
void FleetCore::react(const CommandOutcome& command) {
  switch (command.effect) {
    case CommandEffect::kDuplicate:
    case CommandEffect::kRejected: return;
    case CommandEffect::kNewGoal:  // it stops and waits for its start
    case CommandEffect::kAbort:    // it now stays where it is
      if (command.was_moving) want_replan();
      return;
    case CommandEffect::kStart: want_replan(); return;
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
    const VehicleSession& s = veh.session;
    veh.agent = false;
    if (!s.have_state()) continue;
    const bool under_way = s.moving() && s.link_ok() && s.mission().have_goal;
    float* start = job.starts + size_t{agents} * state_dim_;
    float* goal = job.goals + size_t{agents} * state_dim_;
    start[0] = s.position()[0];
    start[1] = s.position()[1];
    goal[0] = under_way ? s.mission().goal[0] : start[0];
    goal[1] = under_way ? s.mission().goal[1] : start[1];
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
    VehicleSession& s = vehicles_[v].session;
    s.enter(PlanState::kPlanning, PlanReason::kNone, now_us);
    if (!s.holding()) s.hold_here();  // hold while the planner runs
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
        VehicleSession& s = vehicles_[v].session;
        if (vehicles_[v].agent && s.state() == PlanState::kPlanning) {
          s.enter(PlanState::kPlanning, PlanReason::kBudget, now_us);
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
    if (!veh.agent || veh.session.state() != PlanState::kPlanning) continue;
    if (result.status != Status::kOk) {
      veh.session.fail_plan(PlanReason::kNoPath, now_us);
      continue;
    }
    adopt(v, planner.agent(veh.agent_index), now_us);
  }
}

void FleetCore::adopt(uint32_t v, const planners::AgentPlan& agent_plan, uint64_t now_us) {
  VehicleSession& s = vehicles_[v].session;
  char detail[160];
  snprintf(detail, sizeof(detail), "vehicle=%u mission=%u outcome=%s steps=%u from_x=%.3f from_y=%.3f", v,
           s.mission().mission_id, planners::plan_outcome_name(agent_plan.outcome), agent_plan.steps,
           static_cast<double>(s.position()[0]), static_cast<double>(s.position()[1]));
  emit(now_us, "vehicle_plan", detail);
  planners::Plan plan;
  plan.outcome = agent_plan.outcome;
  plan.steps = agent_plan.steps;
  plan.state_dim = state_dim_;
  plan.states = agent_plan.states;
  // Every agent's plan starts now: the plans share one clock, which is what keeps them apart.
  const bool flyable =
      plan.outcome == planners::PlanOutcome::kExact || plan.outcome == planners::PlanOutcome::kApproximate;
  if (!flyable || !s.fly(plan, PlanReason::kNone, now_us)) {
    // It stays put (held); the others planned with it where it is, so they need no replan.
    s.fail_plan(plan.outcome == planners::PlanOutcome::kTimeout ? PlanReason::kBudget : PlanReason::kNoPath,
                now_us);
  }
}

Status FleetCore::step() {
  if (count_ == 0) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  Status read_status = Status::kOk;
  for (uint32_t v = 0; v < count_; ++v) {
    const Status s = vehicles_[v].session.read(now_us);
    if (read_status == Status::kOk) read_status = s;
  }
  for (uint32_t v = 0; v < count_; ++v) {
    CommandOutcome command;
    while (vehicles_[v].session.next_command(now_us, &command)) react(command);
  }
  // Safety first, per vehicle, in the same step. A stopped vehicle is a parked obstacle where
  // it was last seen and the others go on around it; a resumed one plans jointly again.
  for (uint32_t v = 0; v < count_; ++v) {
    if (vehicles_[v].session.apply_safety(now_us) != SafetyAction::kNone) want_replan();
  }
  poll_plan(now_us);
  for (uint32_t v = 0; v < count_; ++v) {
    VehicleSession& s = vehicles_[v].session;
    if (s.state() != PlanState::kExecuting || !s.link_ok() || flight_.active) continue;
    switch (s.track(now_us)) {
      case planners::FollowDecision::kNoPlan:
      case planners::FollowDecision::kFollow:
      case planners::FollowDecision::kReached:  // its plan parks it there: the others already keep away
        break;
      case planners::FollowDecision::kGiveUp:  // it stops short of its goal: the others planned with it
                                               // arriving
        want_replan();
        break;
      case planners::FollowDecision::kReplanDrift:
      case planners::FollowDecision::kReplanStuck:  // no route blocks here: the prioritized planner has none
      case planners::FollowDecision::kReplanExhausted:
        s.hold_here();
        want_replan();
        break;
    }
  }
  if (replan_wanted_ && !flight_.active) submit_plan(now_us);
  const uint64_t out_us = clock_->now_us();
  uint8_t health_flags = 0;
  bool any_safe_stop = false;
  for (uint32_t v = 0; v < count_; ++v) {
    const VehicleSession& s = vehicles_[v].session;
    vehicles_[v].session.write_outputs(out_us);
    if (s.health() == LinkHealth::kOk) health_flags = static_cast<uint8_t>(health_flags | (1u << v));
    any_safe_stop = any_safe_stop || s.state() == PlanState::kSafeStop;
  }
  const hal::can::NodeState node =
      any_safe_stop ? hal::can::NodeState::kSafeStop : hal::can::NodeState::kOperational;
  if (heartbeat_link_->write_heartbeat_flags(node, health_flags, out_us) != Status::kOk) ++stats_.tx_failures;
  return read_status;
}

}  // namespace xd::targets
