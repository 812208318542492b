// Shared by `xdtool eval` and `xdtool bench --pack`: load a pack file and configure the
// onboard planner on a heap buffer sized by a measuring dry run of configure (hal/arena_sizing.h).
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "xd/planners/xdiffuser_planner.h"
#include "xd/sim/maze_layout.h"

namespace xd::eval {

struct LoadedPlanner {
  std::vector<uint8_t> pack_bytes;
  std::vector<std::max_align_t> arena_buffer;  // the arena's memory, aligned to kArenaSizingAlign
  std::unique_ptr<Arena> arena;
  planners::Planner planner;
  sim::MazeKind maze = sim::MazeKind::kGiant;
};

// "" or a message naming what failed (file, pack validation, arena, and with require_maze a pack
// env that names no OGBench maze; without it, as for a user's map, out->maze stays as it is).
std::string load_planner(const std::string& pack_path, const planners::PlannerConfig& config,
                         const Clock* clock, LoadedPlanner* out, bool require_maze = true);

bool parse_method(const char* name, planners::Method* out);

}  // namespace xd::eval
