#include "xd/sim/oracle.h"

#include <cmath>

#include "xd/sim/maze_world.h"

namespace xd::sim {
namespace {
constexpr int kNeighbourDi[4] = {-1, 0, 1, 0};
constexpr int kNeighbourDj[4] = {0, -1, 0, 1};
}  // namespace

Vec2 soft_normalize(double ux, double uy) {
  const double norm = std::sqrt(ux * ux + uy * uy) + 1e-6;
  return {static_cast<float>(ux / norm), static_cast<float>(uy / norm)};
}

Vec2 PointOracle::subgoal(Vec2 xy, Vec2 goal_xy) const {
  const Cell here = MazeLayout::cell_of(xy);
  const Cell goal = MazeLayout::cell_of(goal_xy);
  Cell best = here;
  int best_dist = layout_.bfs_distance(here, goal);
  if (best_dist == 0 && exact_goal_) return goal_xy;
  if (best_dist > 0) {
    for (int k = 0; k < 4; ++k) {
      const Cell next{here.i + kNeighbourDi[k], here.j + kNeighbourDj[k]};
      const int d = layout_.bfs_distance(next, goal);
      if (d >= 0 && d < best_dist) {
        best = next;
        best_dist = d;
      }
    }
  }
  return MazeLayout::cell_center(best);
}

Vec2 PointOracle::direction(Vec2 xy, Vec2 goal_xy) const {
  const Vec2 target = subgoal(xy, goal_xy);
  return soft_normalize(static_cast<double>(target.x) - xy.x, static_cast<double>(target.y) - xy.y);
}

Vec2 PointOracle::action(Vec2 xy, Vec2 goal_xy, float noise_std, Pcg32& rng, Gaussian& gaussian) const {
  Vec2 a = direction(xy, goal_xy);
  if (noise_std > 0.0f) {
    a.x += noise_std * gaussian.next_f(rng);
    a.y += noise_std * gaussian.next_f(rng);
  }
  return clip_action(a);
}

}  // namespace xd::sim
