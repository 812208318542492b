// The five OGBench evaluation tasks per maze (ogbench/locomaze/maze.py: set_tasks), how a
// problem is drawn from a task (uniform +-1 m noise per axis on start and goal), and the
// success test (within 1.0 m of the goal, checked after each step; 1000 steps per episode).
// Pure functions of their inputs; nothing allocates except validate_problem's message.
#pragma once
#include <array>
#include <string>

#include "xd/rtcore/random.h"
#include "xd/rtcore/status.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/problem.h"
#include "xd/sim/vec2.h"

namespace xd::sim {

constexpr int kTaskCount = 5;
constexpr int kEvalEpisodeSteps = 1000;  // max_episode_steps of every pointmaze env
constexpr float kGoalTolerance_m = 1.0f; // point: ||xy - goal|| <= 1.0
constexpr float kResetNoise_m = 1.0f;    // uniform in [-1, 1) per axis, start and goal

struct TaskSpec {
  Cell init;
  Cell goal;
};

// Tasks 1..5 at indices 0..4.
const std::array<TaskSpec, kTaskCount>& ogbench_tasks(MazeKind kind);

// Adds uniform noise in [-kResetNoise_m, kResetNoise_m) to both axes of a cell centre.
Vec2 noisy_cell_point(Cell c, Pcg32& rng);

// A problem for task_id (1..5): noisy start, then noisy goal, drawn from rng in that order.
// task_id outside 1..5 gives kOutOfRange.
Status sample_task_problem(MazeKind kind, int task_id, Pcg32& rng, Problem* out);

inline bool is_success(Vec2 xy, Vec2 goal) {
  const float dx = xy.x - goal.x, dy = xy.y - goal.y;
  return dx * dx + dy * dy <= kGoalTolerance_m * kGoalTolerance_m;
}

// A problem is usable in a maze when both points are finite and the point's disk at each
// fits in free space. On failure *why says which point and why.
Status validate_problem(const MazeLayout& layout, const Problem& p, std::string* why);

}  // namespace xd::sim
