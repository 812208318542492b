#include "daemon_core.h"

#include <stdio.h>
#include <string.h>

#include "core_output.h"

namespace xd::targets {

using hal::can::PlanReason;
using hal::can::PlanState;

bool is_car_pack(const planners::Planner& planner) {
  return planner.configured() && strncmp(planner.pack().meta().env, "carmaze-", 8) == 0;
}

size_t DaemonCore::arena_bytes(const planners::Planner& planner) {
  return VehicleSession::arena_bytes(size_t{planner.max_plan_steps()} * planner.pack().meta().state_dim);
}

Status DaemonCore::configure(hal::VehicleLink* link, hal::Vehicle* vehicle, PlanWorker* worker,
                             const Clock* clock, const DaemonConfig& config, EventSink* sink, Arena* arena) {
  if (link == nullptr || vehicle == nullptr || worker == nullptr || clock == nullptr || arena == nullptr ||
      config.plan_deadline_us == 0) {
    return Status::kInvalidArgument;
  }
  const planners::Planner& planner = worker->planner();
  if (!planner.configured()) return Status::kNotConfigured;
  SessionConfig session;
  static_cast<SessionParams&>(session) = config;
  // A car pack drives a car: its control law onboard, positional distances.
  session.car = is_car_pack(planner);
  if (session.car) session.follower.distance_dims = 2;
  if (!VehicleSession::valid(session)) return Status::kInvalidArgument;
  if (planner.pack().meta().state_dim < 2) return Status::kInvalidArgument;  // x, y at least
  if (session.car && planner.pack().meta().state_dim != planners::kCarStateDim)
    return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(planner.check_request(config.request));
  const size_t plan_floats = size_t{planner.max_plan_steps()} * planner.pack().meta().state_dim;
  stats_ = DaemonStats();
  XD_RETURN_IF_ERROR(session_.configure(link, vehicle, session, plan_floats, &stats_, sink, arena));
  link_ = link;
  worker_ = worker;
  clock_ = clock;
  config_ = config;
  sink_ = sink;
  flight_ = PlanInFlight();
  replanning_ = false;
  car_ = session.car;
  return Status::kOk;
}

void DaemonCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

// The result of the plan in flight will not be flown (stop, abort, new goal): ask the planner
// to stop, and drop the result when it comes.
void DaemonCore::drop_plan_in_flight() {
  if (!flight_.active) return;
  flight_.discard = true;
  worker_->cancel();
}

// Hands the next request to the worker; the vehicle holds until the plan is back.
void DaemonCore::submit_plan(uint64_t now_us) {
  if (flight_.active) return;  // the previous (dropped) result is still on its way
  planners::PlanRequest request = config_.request;
  session_.follower().next_request(session_.plan_start(), &request);
  request.seed = config_.request.seed + stats_.plans;
  if (!worker_->submit(request, config_.plan_deadline_us)) return;  // busy: next step
  if (!session_.holding()) session_.hold_here();                    // hold while the planner runs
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
      snprintf(detail, sizeof(detail), "mission=%u waited_ms=%.1f deadline_ms=%.1f", mission_id(),
               static_cast<double>(now_us - flight_.submitted_us) / 1000.0,
               static_cast<double>(config_.plan_deadline_us) / 1000.0);
      emit(now_us, "plan_overrun", detail);
      session_.enter(PlanState::kPlanning, PlanReason::kBudget, now_us);
    }
    return;
  }
  flight_.active = false;
  ++stats_.plans;
  if (result.latency_us > stats_.max_plan_us) stats_.max_plan_us = result.latency_us;
  if (flight_.discard || session_.state() != PlanState::kPlanning) {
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
           mission_id(), planners::plan_outcome_name(plan.outcome), planners::plan_source_name(plan.source),
           plan.cut_short ? 1 : 0, status_name(result.status), plan.steps, plan.stats.segments,
           static_cast<double>(result.latency_us) / 1000.0, static_cast<double>(session_.position()[0]),
           static_cast<double>(session_.position()[1]), plan.stats.blocks, plan.stats.block_added ? 1 : 0);
  emit(now_us, replanning_ ? "replan" : "plan", detail);

  const bool flyable = result.status == Status::kOk && (plan.outcome == planners::PlanOutcome::kExact ||
                                                        plan.outcome == planners::PlanOutcome::kApproximate ||
                                                        plan.outcome == planners::PlanOutcome::kUnreachable);
  if (!flyable || !session_.fly(plan, plan.cut_short ? PlanReason::kBudget : PlanReason::kNone, now_us)) {
    session_.fail_plan(
        plan.outcome == planners::PlanOutcome::kTimeout ? PlanReason::kBudget : PlanReason::kNoPath, now_us);
    return;
  }
  if (plan.cut_short) ++stats_.plans_cut_short;
}

Status DaemonCore::step() {
  if (link_ == nullptr) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  const Status read_status = session_.read(now_us);

  CommandOutcome command;
  while (session_.next_command(now_us, &command)) {
    const CommandEffect e = command.effect;
    if (e == CommandEffect::kAbort || (e == CommandEffect::kNewGoal && command.was_moving))
      drop_plan_in_flight();
    if (e == CommandEffect::kStart) replanning_ = false;
  }

  const SafetyAction safety = session_.apply_safety(now_us);
  if (safety == SafetyAction::kStopped) drop_plan_in_flight();
  if (safety == SafetyAction::kResumed) replanning_ = true;

  poll_plan(now_us);
  if (session_.state() == PlanState::kPlanning && session_.link_ok()) {
    submit_plan(now_us);
  } else if (session_.state() == PlanState::kExecuting && session_.link_ok()) {
    const planners::FollowDecision decision = session_.track(now_us);
    if (decision == planners::FollowDecision::kReplanDrift ||
        decision == planners::FollowDecision::kReplanStuck ||
        decision == planners::FollowDecision::kReplanExhausted) {
      ++stats_.replans;
      replanning_ = true;
      submit_plan(now_us);
    }
  }
  const uint64_t out_us = clock_->now_us();
  session_.write_outputs(out_us);
  if (link_->write_heartbeat(node_state_of(session_.state()), out_us) != Status::kOk) ++stats_.tx_failures;
  return read_status;
}

}  // namespace xd::targets
