// The small rules DaemonCore, FleetCore, DroneCore and their VehicleSessions share, and the
// bookkeeping of a plan in flight. Pure, no heap, O(1).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_protocol.h"

namespace xd::targets {

float clampf(float v, float lo, float hi);
// Planning or executing: the states in which a link fault commands a safe stop.
bool moving(hal::can::PlanState state);
// The heartbeat's node state for a plan state: safe_stop in a safe stop, operational otherwise.
hal::can::NodeState node_state_of(hal::can::PlanState state);

// A plan handed to a worker and not collected yet: when it went out, whether its result still
// counts (discard: a stop or a new situation came meanwhile), and whether its overrun was reported.
struct PlanInFlight {
  bool active = false;
  bool discard = false;
  bool overrun_reported = false;
  uint64_t submitted_us = 0;
  void begin(uint64_t now_us) {
    active = true;
    discard = overrun_reported = false;
    submitted_us = now_us;
  }
  // True once: the result still counts and is grace_us past its deadline (the caller cancels and
  // reports; the planner's deadline is hard, this guards against a stalled thread).
  bool newly_overdue(uint64_t now_us, uint64_t deadline_us, uint64_t grace_us) {
    if (!active || overrun_reported || discard || now_us - submitted_us <= deadline_us + grace_us)
      return false;
    overrun_reported = true;
    return true;
  }
};

}  // namespace xd::targets
