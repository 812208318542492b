// ThreadFleetWorker: xdiffuserd's planner thread for a fleet (fleet_worker.h): a JobThread
// (job_thread.h) running MultiAgentPlanner::plan. Host library (it creates a thread); no heap
// after start(); the thread runs at nice JobThread::kNice, below the control loop.
#pragma once
#include "fleet_worker.h"
#include "job_thread.h"

namespace xd::targets {

class ThreadFleetWorker final : public FleetPlanWorker {
 public:
  // planner: configured, outlives the worker. Errors: kInvalidArgument (null), kIoError.
  Status start(planners::MultiAgentPlanner* planner, const Clock* clock) {
    if (planner == nullptr) return Status::kInvalidArgument;
    planner_ = planner;
    return thread_.start(&run_fleet_job, planner, clock);
  }
  void stop() { thread_.stop(); }
  bool submit(const FleetJob& job, uint64_t deadline_us) override { return thread_.submit(job, deadline_us); }
  bool collect(FleetResult* out) override { return thread_.collect(out); }
  void cancel() override { thread_.cancel(); }
  bool busy() const override { return thread_.busy(); }
  const planners::MultiAgentPlanner& planner() const override { return *planner_; }

 private:
  planners::MultiAgentPlanner* planner_ = nullptr;
  JobThread<FleetJob, FleetResult> thread_;
};

}  // namespace xd::targets
