// FleetPlanWorker: where FleetCore's joint plans run (the fleet's PlanWorker, plan_worker.h).
// A job is one MultiAgentPlanner::plan call: the agents' starts and goals, which of them are
// parked obstacles, and the request template (method, sampler and search settings). The
// result's plans are the planner's own (MultiAgentPlanner::agent), valid until the next
// submit(): FleetCore copies what it flies. Two implementations:
//   - ThreadFleetWorker (fleet_thread.h): a JobThread; what xdiffuserd --vehicles N runs;
//   - InlineFleetWorker (below): runs the plan inside submit(), for deterministic tests.
// submit/collect/cancel are real-time (no heap); the plan itself allocates nothing either.
#pragma once
#include <stdint.h>

#include "inline_job.h"
#include "xd/hal/can_protocol.h"
#include "xd/planners/multi_agent_planner.h"

namespace xd::targets {

constexpr uint32_t kMaxFleet = hal::can::kMaxVehicles;

struct FleetJob {
  planners::MultiAgentRequest request;  // template: agents, starts, goals, parked are set from below
  uint32_t agents = 0;                  // 1 .. kMaxFleet
  uint32_t state_dim = 2;               // floats per start / goal, 2 .. planners::kMaxStateDim
  float starts[kMaxFleet * planners::kMaxStateDim] = {};
  float goals[kMaxFleet * planners::kMaxStateDim] = {};
  uint8_t parked[kMaxFleet] = {};
  // The request with its spans on this job's arrays (valid while the job lives).
  planners::MultiAgentRequest bound() const;
};

struct FleetResult {
  Status status = Status::kNotConfigured;
  uint64_t latency_us = 0;  // submit -> finished, on the worker's clock
  planners::MultiAgentStats stats;
};

// Runs one job on `planner` (the JobThread's Run signature).
Status run_fleet_job(void* planner, const FleetJob& job, const Budget& budget, FleetResult* out);

class FleetPlanWorker {
 public:
  // False (nothing started) while a plan runs or its result was not collected. Real-time.
  virtual bool submit(const FleetJob& job, uint64_t deadline_us) = 0;
  // True once the plan finished; then planner().agent(a) holds agent a's plan.
  virtual bool collect(FleetResult* out) = 0;
  virtual void cancel() = 0;
  virtual bool busy() const = 0;
  virtual const planners::MultiAgentPlanner& planner() const = 0;

 protected:
  ~FleetPlanWorker() = default;
};

class InlineFleetWorker final : public FleetPlanWorker {
 public:
  // planner: configured, outlives the worker. clock: the deadline's clock.
  InlineFleetWorker(planners::MultiAgentPlanner* planner, const Clock* clock)
      : planner_(planner), job_(&run_fleet_job, planner, clock) {}
  bool submit(const FleetJob& job, uint64_t deadline_us) override { return job_.submit(job, deadline_us); }
  bool collect(FleetResult* out) override { return job_.collect(out); }
  void cancel() override { job_.cancel(); }
  bool busy() const override { return job_.busy(); }
  const planners::MultiAgentPlanner& planner() const override { return *planner_; }

 private:
  planners::MultiAgentPlanner* planner_;
  InlineJob<FleetJob, FleetResult> job_;
};

}  // namespace xd::targets
