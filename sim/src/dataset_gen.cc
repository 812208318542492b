#include "xd/sim/dataset_gen.h"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "xd/rtcore/random.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/oracle.h"
#include "xd/sim/tasks.h"

namespace xd::sim {
namespace {

// Goal cells exactly `cells` BFS steps from `from`, in row-major order.
void cells_at_distance(const MazeLayout& layout, Cell from, int cells, std::vector<Cell>* out) {
  out->clear();
  for (const Cell& c : layout.free_cells()) {
    if (layout.bfs_distance(from, c) == cells) out->push_back(c);
  }
}

template <typename T>
const T& pick(const std::vector<T>& items, Pcg32& rng) {
  return items[rng.bounded(static_cast<uint32_t>(items.size()))];
}

}  // namespace

bool parse_dataset_kind(const char* name, DatasetKind* out) {
  if (name == nullptr) return false;
  if (std::strcmp(name, "stitch") == 0) {
    *out = DatasetKind::kStitch;
  } else if (std::strcmp(name, "navigate") == 0) {
    *out = DatasetKind::kNavigate;
  } else if (std::strcmp(name, "explore") == 0) {
    *out = DatasetKind::kExplore;
  } else {
    return false;
  }
  return true;
}

const char* dataset_kind_name(DatasetKind kind) {
  switch (kind) {
    case DatasetKind::kStitch: return "stitch";
    case DatasetKind::kNavigate: return "navigate";
    case DatasetKind::kExplore: return "explore";
  }
  return "unknown";
}

DatasetRecipe ogbench_recipe(MazeKind maze, DatasetKind kind) {
  DatasetRecipe r;
  r.kind = kind;
  switch (kind) {
    case DatasetKind::kStitch:
      r.episodes = 5000;
      r.rows_per_episode = 201;
      r.action_noise = 0.5f;
      break;
    case DatasetKind::kNavigate:
      r.episodes = maze == MazeKind::kGiant ? 500 : 1000;
      r.rows_per_episode = maze == MazeKind::kGiant ? 2001 : 1001;
      r.action_noise = 0.5f;
      break;
    case DatasetKind::kExplore:
      // Ant explore is 10000 x 501 (5M rows); every point dataset is ~1M rows, so keep the
      // 501-row episodes and the 1M total: 2000 episodes.
      r.episodes = 2000;
      r.rows_per_episode = 501;
      r.action_noise = 1.0f;
      break;
  }
  return r;
}

Status generate_dataset(MazeKind maze, const DatasetRecipe& recipe, uint64_t seed, Dataset* out,
                        ProgressFn progress, void* progress_user) {
  if (out == nullptr || recipe.episodes == 0 || recipe.rows_per_episode == 0) return Status::kInvalidArgument;
  if (!std::isfinite(recipe.action_noise) || recipe.action_noise < 0.0f) return Status::kInvalidArgument;
  if (recipe.explore_hold_steps <= 0 || recipe.stitch_goal_cells < 0) return Status::kInvalidArgument;
  const uint64_t total_rows = static_cast<uint64_t>(recipe.episodes) * recipe.rows_per_episode;
  if (total_rows > (1ull << 31)) return Status::kOutOfRange;

  const MazeLayout& layout = MazeLayout::get(maze);
  MazeWorld world(layout);
  const PointOracle oracle(layout);
  Pcg32 rng(seed, 0x5eed5eedULL);
  Gaussian gaussian;

  out->env = std::string("pointmaze-") + maze_kind_name(maze) + "-" + dataset_kind_name(recipe.kind);
  out->observation_dim = 2;
  out->action_dim = 2;
  out->observations.resize(total_rows * 2);
  out->actions.resize(total_rows * 2);
  out->episode_ends.resize(recipe.episodes);

  std::vector<Cell> goal_choices;
  size_t row = 0;
  for (uint32_t e = 0; e < recipe.episodes; ++e) {
    const Cell init = pick(layout.free_cells(), rng);
    Cell goal_cell = init;
    if (recipe.kind == DatasetKind::kStitch) {
      cells_at_distance(layout, init, recipe.stitch_goal_cells, &goal_choices);
      if (!goal_choices.empty()) goal_cell = pick(goal_choices, rng);
    } else if (recipe.kind == DatasetKind::kNavigate) {
      goal_cell = pick(layout.vertex_cells(), rng);
    }
    XD_RETURN_IF_ERROR(world.set_position(0, noisy_cell_point(init, rng)));
    Vec2 goal = noisy_cell_point(goal_cell, rng);
    Vec2 explore_dir;

    for (uint32_t t = 0; t < recipe.rows_per_episode; ++t, ++row) {
      const Vec2 xy = world.position(0);
      Vec2 action;
      if (recipe.kind == DatasetKind::kExplore) {
        if (t % static_cast<uint32_t>(recipe.explore_hold_steps) == 0) {
          const double gx = gaussian.next(rng);
          const double gy = gaussian.next(rng);
          explore_dir = soft_normalize(gx, gy);
        }
        action = explore_dir;
        if (recipe.action_noise > 0.0f) {
          action.x += recipe.action_noise * gaussian.next_f(rng);
          action.y += recipe.action_noise * gaussian.next_f(rng);
        }
        action = clip_action(action);
      } else {
        action = oracle.action(xy, goal, recipe.action_noise, rng, gaussian);
      }
      out->observations[2 * row] = xy.x;
      out->observations[2 * row + 1] = xy.y;
      out->actions[2 * row] = action.x;
      out->actions[2 * row + 1] = action.y;
      XD_RETURN_IF_ERROR(world.step(action));
      // OGBench checks success after the step and, for navigate, moves the goal at once.
      if (recipe.kind == DatasetKind::kNavigate && is_success(world.position(0), goal)) {
        goal = noisy_cell_point(pick(layout.vertex_cells(), rng), rng);
      }
    }
    out->episode_ends[e] = static_cast<uint32_t>(row);
    if (progress != nullptr) progress(e + 1, recipe.episodes, progress_user);
  }
  return Status::kOk;
}

}  // namespace xd::sim
