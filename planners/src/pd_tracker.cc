#include "xd/planners/pd_tracker.h"

namespace xd::planners {

void PdTracker::reset(const Plan& plan) {
  // The goal is the plan's last state: the tracker knows no mission, only the plan.
  static const float kNowhere[kMaxStateDim] = {};
  follower_.begin_mission(plan.steps > 0 ? plan.state(plan.steps - 1) : kNowhere, plan.state_dim);
  follower_.follow(plan, 0);
  index_ = 0;
  wants_replan_ = false;
}

bool PdTracker::act(const float* state, float* action) {
  if (!follower_.following()) return false;
  const uint64_t now_us = uint64_t{index_} * follower_.params().env_step_us;
  const FollowDecision decision = follower_.check(state, now_us);
  wants_replan_ = decision == FollowDecision::kReplanDrift || decision == FollowDecision::kReplanExhausted ||
                  decision == FollowDecision::kGiveUp;
  const FollowSetpoint sp = follower_.setpoint(now_us);
  for (uint32_t d = 0; d < follower_.plan().state_dim; ++d) {
    const float a = params_.gain * (sp.position[d] - state[d]);
    action[d] = a < -params_.action_limit ? -params_.action_limit : (a > params_.action_limit ? params_.action_limit : a);
  }
  ++index_;
  return true;
}

}  // namespace xd::planners
