// PdTracker: step 5 of XDiffuser for the point maze. Tracks a plan with one env step per plan
// state, as CompDiffuser does: a = clip(gain * (w_t - s_t), -1, 1), gain 5 undoing OGBench's
// 0.2 m per unit action, the last plan state held once the plan is exhausted.
// Replanning is signalled when the point drifts off the plan (facts §B.4, ada_dist): the
// distance to the current plan state exceeds replan_distance_m, or the plan has been
// exhausted for more than exhausted_steps steps.
// Cost: O(state_dim) per step. No memory of its own beyond the plan view.
#pragma once
#include <stdint.h>

#include "xd/planners/xdiffuser_planner.h"

namespace xd::planners {

struct TrackerParams {
  float gain = 5.0f;
  float action_limit = 1.0f;
  float replan_distance_m = 1.0f;    // OGBench point: 1
  uint32_t exhausted_steps = 150;
};

class PdTracker {
 public:
  explicit PdTracker(const TrackerParams& params = TrackerParams()) : params_(params) {}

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
  const Plan* plan_ = nullptr;
  uint32_t index_ = 0;
  bool wants_replan_ = false;
};

}  // namespace xd::planners
