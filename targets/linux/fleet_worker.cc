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
  if (job.agents == 0 || job.agents > kMaxFleet || job.state_dim < 2 ||
      job.state_dim > planners::kMaxStateDim) {
    return Status::kInvalidArgument;
  }
  return static_cast<planners::MultiAgentPlanner*>(planner)->plan(job.bound(), budget, &out->stats);
}

}  // namespace xd::targets
