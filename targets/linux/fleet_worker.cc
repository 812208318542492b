#include "fleet_worker.h"

namespace xd::targets {

planners::MultiAgentRequest FleetJob::bound() const {
  planners::MultiAgentRequest r = request;
  r.agents = agents;
  r.starts = Span<const float>(starts, size_t{agents} * state_dim);
  r.goals = Span<const float>(goals, size_t{agents} * state_dim);
  r.parked = Span<const uint8_t>(parked, agents);
  return r;
}

Status run_fleet_job(void* planner, const FleetJob& job, const Budget& budget, FleetResult* out) {
  if (job.agents == 0 || job.agents > kMaxFleet || job.state_dim < 2 || job.state_dim > planners::kMaxStateDim) {
    return Status::kInvalidArgument;
  }
  return static_cast<planners::MultiAgentPlanner*>(planner)->plan(job.bound(), budget, &out->stats);
}

bool InlineFleetWorker::submit(const FleetJob& job, uint64_t deadline_us) {
  if (busy_) return false;
  busy_ = true;
  cancel_.store(false, std::memory_order_relaxed);
  Budget budget;
  budget.clock = clock_;
  budget.deadline = Deadline::after(*clock_, deadline_us);
  budget.cancel = &cancel_;
  const uint64_t t0 = clock_->now_us();
  result_.status = run_fleet_job(planner_, job, budget, &result_);
  result_.latency_us = clock_->now_us() - t0;
  return true;
}

bool InlineFleetWorker::collect(FleetResult* out) {
  if (!busy_) return false;
  *out = result_;
  busy_ = false;
  return true;
}

}  // namespace xd::targets
