#include "core_output.h"

namespace xd::targets {

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

bool moving(hal::can::PlanState s) {
  return s == hal::can::PlanState::kPlanning || s == hal::can::PlanState::kExecuting;
}

hal::can::NodeState node_state_of(hal::can::PlanState state) {
  return state == hal::can::PlanState::kSafeStop ? hal::can::NodeState::kSafeStop
                                                 : hal::can::NodeState::kOperational;
}

}  // namespace xd::targets
