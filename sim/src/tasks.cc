#include "xd/sim/tasks.h"

#include <cmath>
#include <cstdio>

#include "xd/sim/maze_world.h"

namespace xd::sim {

const std::array<TaskSpec, kTaskCount>& ogbench_tasks(MazeKind kind) {
  // (init_ij, goal_ij) per task, from ogbench/locomaze/maze.py.
  static const std::array<TaskSpec, kTaskCount> medium = {{
      {{1, 1}, {6, 6}}, {{6, 1}, {1, 6}}, {{5, 3}, {4, 2}}, {{6, 5}, {6, 1}}, {{2, 6}, {1, 1}}}};
  static const std::array<TaskSpec, kTaskCount> large = {{
      {{1, 1}, {7, 10}}, {{5, 4}, {7, 1}}, {{7, 4}, {1, 10}}, {{3, 8}, {5, 4}}, {{1, 1}, {5, 4}}}};
  static const std::array<TaskSpec, kTaskCount> giant = {{
      {{1, 1}, {10, 14}}, {{1, 14}, {10, 1}}, {{8, 14}, {1, 1}}, {{8, 3}, {5, 12}}, {{5, 9}, {3, 8}}}};
  switch (kind) {
    case MazeKind::kMedium: return medium;
    case MazeKind::kLarge: return large;
    case MazeKind::kGiant: break;
  }
  return giant;
}

Vec2 noisy_cell_point(Cell c, Pcg32& rng) {
  const Vec2 centre = MazeLayout::cell_center(c);
  const float nx = static_cast<float>(rng.uniform(-kResetNoise_m, kResetNoise_m));
  const float ny = static_cast<float>(rng.uniform(-kResetNoise_m, kResetNoise_m));
  return {centre.x + nx, centre.y + ny};
}

Status sample_task_problem(MazeKind kind, int task_id, Pcg32& rng, Problem* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  if (task_id < 1 || task_id > kTaskCount) return Status::kOutOfRange;
  const TaskSpec& t = ogbench_tasks(kind)[task_id - 1];
  out->start = noisy_cell_point(t.init, rng);
  out->goal = noisy_cell_point(t.goal, rng);
  out->task = task_id;
  return Status::kOk;
}

Status validate_problem(const MazeLayout& layout, const Problem& p, std::string* why) {
  const Vec2 points[2] = {p.start, p.goal};
  const char* names[2] = {"start", "goal"};
  for (int k = 0; k < 2; ++k) {
    char buf[160];
    if (!std::isfinite(points[k].x) || !std::isfinite(points[k].y)) {
      std::snprintf(buf, sizeof(buf), "%s is not a finite point", names[k]);
      if (why != nullptr) *why = buf;
      return Status::kInvalidArgument;
    }
    const float clearance_m = layout.distance_to_walls_m(points[k]);
    if (clearance_m < kAgentRadius_m) {
      std::snprintf(buf, sizeof(buf), "%s (%.3f, %.3f) is %.3f m from a wall, closer than the point's radius %.1f m",
                    names[k], points[k].x, points[k].y, clearance_m, kAgentRadius_m);
      if (why != nullptr) *why = buf;
      return Status::kInvalidArgument;
    }
  }
  return Status::kOk;
}

}  // namespace xd::sim
