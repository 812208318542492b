#include "xd/planners/pd_tracker.h"

#include "xd/rtcore/det_math.h"

namespace xd::planners {

void PdTracker::reset(const Plan& plan) {
  plan_ = &plan;
  index_ = 0;
  wants_replan_ = false;
}

bool PdTracker::act(const float* state, float* action) {
  if (plan_ == nullptr || plan_->steps == 0) return false;
  const uint32_t dim = plan_->state_dim;
  const uint32_t last = plan_->steps - 1;
  // Drift is measured against the state the point should have reached by now.
  const float* expected = plan_->state(index_ < last ? index_ : last);
  double drift_sq = 0.0;
  for (uint32_t d = 0; d < dim; ++d) drift_sq += double{state[d] - expected[d]} * (state[d] - expected[d]);
  const bool exhausted_long = index_ > last + params_.exhausted_steps;
  wants_replan_ = det_sqrt(drift_sq) > params_.replan_distance_m || exhausted_long;
  const uint32_t next = index_ + 1 < last ? index_ + 1 : last;
  const float* target = plan_->state(next);
  for (uint32_t d = 0; d < dim; ++d) {
    const float a = params_.gain * (target[d] - state[d]);
    action[d] = a < -params_.action_limit ? -params_.action_limit : (a > params_.action_limit ? params_.action_limit : a);
  }
  ++index_;
  return true;
}

}  // namespace xd::planners
