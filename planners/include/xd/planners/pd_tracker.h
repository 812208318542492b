// PdTracker: PlanFollower (plan_follower.h) plus the point maze's PD law in one object, for
// callers that step a simulated point themselves: a = clip(gain * (w_t - s_t), -1, 1), gain 5
// undoing OGBench's 0.2 m per unit action, w_t the follower's setpoint, one env step per act().
// Replanning is signalled by the follower's policy (drift, exhausted plan). The closed loop of
// `xdtool eval` uses the follower directly with the maze vehicle (sim/maze_vehicle.h).
// Cost: O(state_dim) per step. No memory of its own beyond the plan view.
#pragma once
#include <stdint.h>

#include "xd/planners/plan_follower.h"
#include "xd/planners/xdiffuser_planner.h"

namespace xd::planners {

struct TrackerParams {
  float gain = 5.0f;
  float action_limit = 1.0f;
  FollowerParams follower;  // the one policy's defaults
};

class PdTracker {
 public:
  explicit PdTracker(const TrackerParams& params = TrackerParams()) : params_(params), follower_(params.follower) {}

  // Starts tracking `plan` (its views must stay valid while tracking).
  void reset(const Plan& plan);
  // The action for the current state; advances to the next plan state.
  // action has plan.state_dim entries. Returns false if there is no plan to track.
  bool act(const float* state, float* action);
  // True when the last act() found the point off the plan or the plan long exhausted.
  bool wants_replan() const { return wants_replan_; }
  uint32_t index() const { return index_; }

 private:
  TrackerParams params_;
  PlanFollower follower_;
  uint32_t index_ = 0;
  bool wants_replan_ = false;
};

}  // namespace xd::planners
