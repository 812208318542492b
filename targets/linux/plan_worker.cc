#include "plan_worker.h"

namespace xd::targets {

bool InlinePlanWorker::submit(const planners::PlanRequest& request, uint64_t deadline_us) {
  if (busy_) return false;
  busy_ = true;
  cancel_.store(false, std::memory_order_relaxed);
  Budget budget;
  budget.clock = clock_;
  budget.deadline = Deadline::after(*clock_, deadline_us);
  budget.cancel = &cancel_;
  const uint64_t t0 = clock_->now_us();
  result_.status = planner_->plan(request, budget, &result_.plan);
  result_.latency_us = clock_->now_us() - t0;
  return true;
}

bool InlinePlanWorker::collect(PlanResult* out) {
  if (!busy_) return false;
  *out = result_;
  busy_ = false;
  return true;
}

}  // namespace xd::targets
