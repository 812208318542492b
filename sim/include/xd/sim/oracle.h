// OGBench's scripted point oracle (data_gen_scripts/generate_locomaze.py with
// MazeEnv.get_oracle_subgoal): head for the centre of the 4-neighbour cell that is closest
// to the goal cell by BFS (the goal cell's centre once inside it), then add Gaussian noise.
//
// This oracle reads the map: it collects data and serves as a reference controller. It is
// not the learned planner. O(1) per call (the layout tabulates BFS distances); no allocation.
#pragma once
#include "xd/rtcore/random.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/vec2.h"

namespace xd::sim {

class PointOracle {
 public:
  // exact_goal_in_goal_cell = false is OGBench's data-collection oracle. true makes it head
  // for goal_xy itself once inside the goal cell: the cell centre can be up to 1.41 m from a
  // noisy goal, outside the 1.0 m success radius, so a controller needs the final approach.
  explicit PointOracle(const MazeLayout& layout, bool exact_goal_in_goal_cell = false)
      : layout_(layout), exact_goal_(exact_goal_in_goal_cell) {}

  // The subgoal: scan the neighbours up, left, down, right (OGBench's order) and keep the
  // first with a strictly smaller BFS distance to the goal cell; no better neighbour (or
  // an unreachable goal) keeps the current cell's centre. In the goal cell: its centre,
  // or goal_xy with exact_goal_in_goal_cell.
  Vec2 subgoal(Vec2 xy, Vec2 goal_xy) const;

  // (subgoal - xy) / (||subgoal - xy|| + 1e-6), like OGBench.
  Vec2 direction(Vec2 xy, Vec2 goal_xy) const;

  // clip(direction + N(0, noise_std^2) per axis, -1, 1). noise_std = 0 draws nothing.
  Vec2 action(Vec2 xy, Vec2 goal_xy, float noise_std, Pcg32& rng, Gaussian& gaussian) const;

 private:
  const MazeLayout& layout_;
  bool exact_goal_;
};

// u / (||u|| + 1e-6): OGBench's normalisation, shared by the oracle and the explore recipe.
Vec2 soft_normalize(double ux, double uy);

}  // namespace xd::sim
