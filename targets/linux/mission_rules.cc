#include "mission_rules.h"

#include <stdio.h>

namespace xd::targets {

using hal::can::MissionCommandCode;
using hal::can::PlanReason;
using hal::can::PlanState;

CommandEffect apply_command(const hal::can::MissionCommand& command, PlanState state, PlanReason reason,
                            Mission* mission) {
  switch (command.command) {
    case MissionCommandCode::kSetGoal:
      if (mission->have_goal && command.mission_id == mission->mission_id &&
          command.goal_x_m == mission->goal[0] && command.goal_y_m == mission->goal[1]) {
        return CommandEffect::kDuplicate;
      }
      mission->have_goal = true;
      mission->mission_id = command.mission_id;
      mission->goal[0] = command.goal_x_m;
      mission->goal[1] = command.goal_y_m;
      return CommandEffect::kNewGoal;
    case MissionCommandCode::kStart:
      if (!mission->have_goal || command.mission_id != mission->mission_id) return CommandEffect::kRejected;
      // Already started (or finished) this mission.
      return state == PlanState::kIdle ? CommandEffect::kStart : CommandEffect::kDuplicate;
    case MissionCommandCode::kAbort:
      if (state == PlanState::kSafeStop && reason == PlanReason::kAborted &&
          command.mission_id == mission->mission_id) {
        return CommandEffect::kDuplicate;
      }
      mission->mission_id = command.mission_id;
      mission->have_goal = false;
      return CommandEffect::kAbort;
  }
  return CommandEffect::kRejected;
}

void describe_command(CommandEffect effect, const hal::can::MissionCommand& command, const Mission& mission,
                      const char* prefix, char* out, size_t size) {
  out[0] = '\0';
  switch (effect) {
    case CommandEffect::kDuplicate: return;
    case CommandEffect::kRejected:
      snprintf(out, size, "%scmd=start mission=%u rejected=no_goal_for_mission", prefix, command.mission_id);
      return;
    case CommandEffect::kNewGoal:
      snprintf(out, size, "%scmd=set_goal mission=%u goal_x=%.3f goal_y=%.3f", prefix, mission.mission_id,
               static_cast<double>(mission.goal[0]), static_cast<double>(mission.goal[1]));
      return;
    case CommandEffect::kStart:
      snprintf(out, size, "%scmd=start mission=%u", prefix, mission.mission_id);
      return;
    case CommandEffect::kAbort:
      snprintf(out, size, "%scmd=abort mission=%u", prefix, command.mission_id);
      return;
  }
}

}  // namespace xd::targets
