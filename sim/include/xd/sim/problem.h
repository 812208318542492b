// One start/goal problem for a point or a car in a maze (metres).
#pragma once
#include "xd/sim/vec2.h"

namespace xd::sim {

// task is the OGBench task id 1..5, or 0 when the problem is not one of the tasks.
// A car's problem also has the start heading (radians, counter-clockwise from +x); its goal
// is a position, any heading.
struct Problem {
  Vec2 start;
  Vec2 goal;
  int task = 0;
  bool has_start_heading = false;
  float start_heading_rad = 0.0f;
};

}  // namespace xd::sim
