#include "plan_worker.h"

namespace xd::targets {

Status run_plan_job(void* planner, const planners::PlanRequest& request, const Budget& budget,
                    PlanResult* out) {
  return static_cast<planners::Planner*>(planner)->plan(request, budget, &out->plan);
}

}  // namespace xd::targets
