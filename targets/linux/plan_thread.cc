#include "plan_thread.h"

namespace xd::targets {
namespace {

Status run_plan(void* context, const planners::PlanRequest& request, const Budget& budget, PlanResult* out) {
  return static_cast<planners::Planner*>(context)->plan(request, budget, &out->plan);
}

}  // namespace

Status ThreadPlanWorker::start(planners::Planner* planner, const Clock* clock) {
  if (planner == nullptr) return Status::kInvalidArgument;
  planner_ = planner;
  return thread_.start(&run_plan, planner, clock);
}

}  // namespace xd::targets
