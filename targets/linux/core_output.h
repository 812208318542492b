// What DaemonCore and FleetCore send a vehicle, built the same way for both: the setpoint from
// the plan follower or a hold, the trajectory chunks of a plan, and the small rules they share.
// Pure functions, no heap, O(points).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_protocol.h"
#include "xd/hal/vehicle.h"
#include "xd/hal/vehicle_link.h"
#include "xd/planners/plan_follower.h"

namespace xd::targets {

float clampf(float v, float lo, float hi);
// Planning or executing: the states in which a link fault commands a safe stop.
bool moving(hal::can::PlanState state);
// The PlanStatus reason of a safe stop for a link health other than ok.
hal::can::PlanReason stop_reason_of(hal::LinkHealth health);

// The heartbeat's node state for a plan state: safe_stop in a safe stop, operational otherwise.
hal::can::NodeState node_state_of(hal::can::PlanState state);
// Reads the mission link and, when the vehicle is another object, the vehicle: the first error.
Status read_links(hal::VehicleLink* link, hal::Vehicle* vehicle, uint64_t now_us);
// The detail of a "link" event when the vehicle link's health changed: "health=NOW from=BEFORE".
void health_change_detail(hal::LinkHealth now, hal::LinkHealth before, char* out, size_t out_bytes);

// The setpoint due now (position and velocity from the follower), or a hold at xy with zero
// velocity; positions clamped to the protocol's +-60 m.
hal::can::Setpoint follow_setpoint(const planners::FollowSetpoint& due);
hal::can::Setpoint hold_setpoint(const float* xy);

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

// Chunks a plan of `steps` states takes (14 points each, start_index within u16).
uint32_t chunk_count(uint32_t steps);
// Chunk `index` of `plan` (x, y of each state, 100 ms apart), tagged with plan_id.
hal::can::TrajectoryChunk plan_chunk(const planners::Plan& plan, uint8_t plan_id, uint32_t index);

}  // namespace xd::targets
