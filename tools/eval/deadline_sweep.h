// xdtool eval --deadline-sweep (deadline_sweep.cc): the measured hardness of the plan deadline.
#pragma once
#include <cstdint>

#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/clock.h"
#include "xd/sim/maze_layout.h"

namespace xd::eval {

// Prints one row per method and deadline; returns the exit code (0).
int run_deadline_sweep(planners::Planner& planner, sim::MazeKind maze, const Clock& clock, uint32_t cd_candidates);

}  // namespace xd::eval
