// One start/goal problem for a point in a maze (metres).
#pragma once
#include "xd/sim/vec2.h"

namespace xd::sim {

// task is the OGBench task id 1..5, or 0 when the problem is not one of the tasks.
struct Problem {
  Vec2 start;
  Vec2 goal;
  int task = 0;
};

}  // namespace xd::sim
