#include "plan_thread.h"

namespace xd::targets {

Status ThreadPlanWorker::start(planners::Planner* planner, const Clock* clock) {
  if (planner == nullptr) return Status::kInvalidArgument;
  planner_ = planner;
  return thread_.start(&run_plan_job, planner, clock);
}

}  // namespace xd::targets
