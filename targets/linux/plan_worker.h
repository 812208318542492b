// PlanWorker: where DaemonCore's plans run, so that its control loop never waits for one.
// The loop submits a request and polls for the result; heartbeats, PlanStatus and hold
// setpoints keep their rates meanwhile. Two implementations:
//   - ThreadPlanWorker (plan_thread.h): a planner thread with the planner's own pre-allocated
//     arena; what xdiffuserd runs.
//   - InlinePlanWorker (below): runs the plan inside submit() on the caller's thread; for
//     deterministic tests with a ManualClock (test doubles delay its result in simulated time).
// The result (a Plan whose views point into the planner's arena) is valid until the next
// submit(): the daemon copies what it flies into its own buffer before submitting again.
#pragma once
#include <stdint.h>

#include "inline_job.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

struct PlanResult {
  planners::Plan plan;
  Status status = Status::kNotConfigured;
  uint64_t latency_us = 0;  // submit -> finished, on the worker's clock
};

class PlanWorker {
 public:
  // Starts planning `request` with a deadline deadline_us from now. False (nothing started)
  // while a plan is running or its result has not been collected. Real-time: no heap.
  virtual bool submit(const planners::PlanRequest& request, uint64_t deadline_us) = 0;
  // True once the submitted plan finished; *out then holds it (see above). Real-time.
  virtual bool collect(PlanResult* out) = 0;
  // Asks the running plan to stop at its next budget check (the planner's cancel flag).
  virtual void cancel() = 0;
  // A plan was submitted and not collected yet.
  virtual bool busy() const = 0;
  // The planner plans run on (its caps, its pack); configured.
  virtual const planners::Planner& planner() const = 0;

 protected:
  ~PlanWorker() = default;  // not deletable through the interface
};

// Runs one plan on `planner` (a planners::Planner*): the Run of InlineJob and JobThread.
Status run_plan_job(void* planner, const planners::PlanRequest& request, const Budget& budget,
                    PlanResult* out);

class InlinePlanWorker final : public PlanWorker {
 public:
  // planner: configured, outlives the worker. clock: the deadline's clock.
  InlinePlanWorker(planners::Planner* planner, const Clock* clock)
      : planner_(planner), job_(&run_plan_job, planner, clock) {}

  bool submit(const planners::PlanRequest& request, uint64_t deadline_us) override {
    return job_.submit(request, deadline_us);
  }
  bool collect(PlanResult* out) override { return job_.collect(out); }
  void cancel() override { job_.cancel(); }
  bool busy() const override { return job_.busy(); }
  const planners::Planner& planner() const override { return *planner_; }

 private:
  planners::Planner* planner_;
  InlineJob<planners::PlanRequest, PlanResult> job_;
};

}  // namespace xd::targets
