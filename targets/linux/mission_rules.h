// The mission-command rules of one vehicle, shared by DaemonCore and FleetCore: what set_goal,
// start and abort mean in each state, and which repeats are an operator's retries (counted as
// duplicates, never acted on twice). Pure: no I/O, no heap, O(1).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_protocol.h"

namespace xd::targets {

struct Mission {
  bool have_goal = false;
  uint8_t mission_id = 0;
  float goal[2] = {0.0f, 0.0f};
};

enum class CommandEffect : uint8_t {
  kDuplicate,  // the same set_goal again, a start of a mission already started, a repeated abort
  kRejected,   // a start without a goal for that mission id
  kNewGoal,    // set_goal: the mission now has this id and goal (stop if moving, wait for start)
  kStart,      // start the idle mission: plan and execute
  kAbort,      // stop and forget the goal (the mission takes the abort's id)
};

// Decides what `command` means for a vehicle in (state, reason) and updates *mission for kNewGoal
// and kAbort.
CommandEffect apply_command(const hal::can::MissionCommand& command, hal::can::PlanState state,
                            hal::can::PlanReason reason, Mission* mission);

// The `command` event's detail ("cmd=set_goal mission=7 goal_x=... goal_y=...", ...), after
// `prefix` (e.g. "vehicle=1 ", or ""). Nothing for kDuplicate.
void describe_command(CommandEffect effect, const hal::can::MissionCommand& command, const Mission& mission,
                      const char* prefix, char* out, size_t size);

}  // namespace xd::targets
