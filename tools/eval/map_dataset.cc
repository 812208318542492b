#include "map_dataset.h"

#include <cmath>
#include <vector>

#include "xd/rtcore/random.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/oracle.h"

namespace xd::eval {
namespace {

constexpr float kPlaceMargin_m = 0.1f;
constexpr uint32_t kDrawsPerPlace = 100000;
constexpr int kGoalTries = 200;

bool draw_free_point(const sim::WallMap& walls, Pcg32& rng, sim::Vec2* out) {
  const sim::Vec2 lo = walls.min_corner(), hi = walls.max_corner();
  for (uint32_t k = 0; k < kDrawsPerPlace; ++k) {
    const sim::Vec2 p{static_cast<float>(rng.uniform(lo.x, hi.x)),
                      static_cast<float>(rng.uniform(lo.y, hi.y))};
    if (walls.distance_to_walls_m(p) >= sim::kAgentRadius_m + kPlaceMargin_m) {
      *out = p;
      return true;
    }
  }
  return false;
}

}  // namespace

MapDatasetRecipe map_recipe(sim::DatasetKind kind) {
  MapDatasetRecipe r;
  r.kind = kind;
  if (kind == sim::DatasetKind::kExplore) {
    r.episodes = 2000;
    r.rows_per_episode = 501;
    r.action_noise = 1.0f;
  }
  return r;
}

Status generate_map_dataset(const sim::WallMap& walls, const OptimalSteps& optimum,
                            const std::string& map_name, const MapDatasetRecipe& recipe, uint64_t seed,
                            sim::Dataset* out, std::string* error, sim::ProgressFn progress,
                            void* progress_user) {
  if (out == nullptr || recipe.episodes == 0 || recipe.rows_per_episode == 0) return Status::kInvalidArgument;
  if (recipe.kind == sim::DatasetKind::kNavigate || !std::isfinite(recipe.action_noise) ||
      recipe.action_noise < 0.0f || recipe.explore_hold_steps <= 0 || recipe.stitch_min_steps < 1 ||
      recipe.stitch_max_steps < recipe.stitch_min_steps) {
    return Status::kInvalidArgument;
  }
  const uint64_t total_rows = static_cast<uint64_t>(recipe.episodes) * recipe.rows_per_episode;
  if (total_rows > (1ull << 31)) return Status::kOutOfRange;

  sim::MazeWorld world(walls);
  Pcg32 rng(seed, 0x3a95eedULL);
  Gaussian gaussian;
  out->env = "pointmap-" + map_name + "-" + sim::dataset_kind_name(recipe.kind);
  out->observation_dim = 2;
  out->action_dim = 2;
  out->observations.assign(total_rows * 2, 0.0f);
  out->actions.assign(total_rows * 2, 0.0f);
  out->episode_ends.assign(recipe.episodes, 0);

  size_t row = 0;
  std::vector<int32_t> field;
  for (uint32_t e = 0; e < recipe.episodes; ++e) {
    sim::Vec2 start;
    if (!draw_free_point(walls, rng, &start)) {
      if (error != nullptr) *error = "no free place for the point on the map";
      return Status::kNotFound;
    }
    if (recipe.kind == sim::DatasetKind::kStitch) {
      bool found = false;
      sim::Vec2 goal;
      for (int k = 0; k < kGoalTries && !found; ++k) {
        if (!draw_free_point(walls, rng, &goal)) break;
        const int steps = optimum.steps(start, goal);
        found = steps >= recipe.stitch_min_steps && steps <= recipe.stitch_max_steps;
      }
      if (!found) {
        if (error != nullptr) {
          *error = "no goal " + std::to_string(recipe.stitch_min_steps) + ".." +
                   std::to_string(recipe.stitch_max_steps) + " steps from a start in " +
                   std::to_string(kGoalTries) + " tries: the map is too small or too split for these bounds";
        }
        return Status::kNotFound;
      }
      field = optimum.goal_field(goal);
    }
    XD_RETURN_IF_ERROR(world.set_position(0, start));
    sim::Vec2 explore_dir;
    for (uint32_t t = 0; t < recipe.rows_per_episode; ++t, ++row) {
      const sim::Vec2 xy = world.position(0);
      sim::Vec2 action;
      if (recipe.kind == sim::DatasetKind::kExplore) {
        if (t % static_cast<uint32_t>(recipe.explore_hold_steps) == 0) {
          const double gx = gaussian.next(rng);
          const double gy = gaussian.next(rng);
          explore_dir = sim::soft_normalize(gx, gy);
        }
        action = explore_dir;
      } else {
        const sim::Vec2 d = optimum.descent_step(field, xy);
        action = {d.x / sim::kActionScale_m, d.y / sim::kActionScale_m};
      }
      if (recipe.action_noise > 0.0f) {
        action.x += recipe.action_noise * gaussian.next_f(rng);
        action.y += recipe.action_noise * gaussian.next_f(rng);
      }
      action = sim::clip_action(action);
      out->observations[2 * row] = xy.x;
      out->observations[2 * row + 1] = xy.y;
      out->actions[2 * row] = action.x;
      out->actions[2 * row + 1] = action.y;
      XD_RETURN_IF_ERROR(world.step(action));
    }
    out->episode_ends[e] = static_cast<uint32_t>(row);
    if (progress != nullptr) progress(e + 1, recipe.episodes, progress_user);
  }
  return Status::kOk;
}

}  // namespace xd::eval
