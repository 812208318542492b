// ThreadPlanWorker: xdiffuserd's planner thread (see plan_worker.h) for one vehicle: a
// JobThread (job_thread.h) running Planner::plan. No heap after start(); the thread runs at
// nice kPlannerNice, below the control loop.
#pragma once
#include "job_thread.h"
#include "plan_worker.h"

namespace xd::targets {

class ThreadPlanWorker final : public PlanWorker {
 public:
  static constexpr int kPlannerNice = JobThread<planners::PlanRequest, PlanResult>::kNice;

  ThreadPlanWorker() = default;
  ThreadPlanWorker(const ThreadPlanWorker&) = delete;
  ThreadPlanWorker& operator=(const ThreadPlanWorker&) = delete;
  ~ThreadPlanWorker() { stop(); }

  // planner: configured, outlives the worker. Errors: kInvalidArgument (null), kIoError (no thread).
  Status start(planners::Planner* planner, const Clock* clock);
  // Cancels a running plan and joins the thread.
  void stop() { thread_.stop(); }

  bool submit(const planners::PlanRequest& request, uint64_t deadline_us) override {
    return thread_.submit(request, deadline_us);
  }
  bool collect(PlanResult* out) override { return thread_.collect(out); }
  void cancel() override { thread_.cancel(); }
  bool busy() const override { return thread_.busy(); }
  const planners::Planner& planner() const override { return *planner_; }

 private:
  planners::Planner* planner_ = nullptr;
  JobThread<planners::PlanRequest, PlanResult> thread_;
};

}  // namespace xd::targets
