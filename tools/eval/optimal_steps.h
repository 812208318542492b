// The map-aware optimum of a goal-reaching problem, for judging how fast plans execute: the
// fewest env steps a point that moves at most step_m per axis per env step (PointMaze:
// 0.2 * clip(a, -1, 1)) needs to come within the success radius of the goal while keeping
// clearance_m from every wall. The evaluator knows the map; the planner never sees this.
//
// Method: BFS with king moves on a lattice of pitch step_m (one lattice move per axis is one
// env step), seeded from every free node within the success radius of the goal. A diagonal move
// also needs its midpoint free, so it never cuts a wall corner. Start and goal snap to the
// nearest lattice node: the result is within about one env step of the continuous optimum.
// Works on any WallMap: a maze, or an occupancy map (sim/occupancy_map.h), whose lattice covers
// the map's bounds (the map limits in occupancy_map.h keep it <= 4M nodes, ~50 MB).
// Host only (allocates the lattice at construction: ~44k nodes for the giant maze).
#pragma once
#include <cstdint>
#include <vector>

#include "xd/sim/maze_layout.h"

namespace xd::eval {

class OptimalSteps {
 public:
  explicit OptimalSteps(const sim::WallMap& walls, float clearance_m = 0.7f, float step_m = 0.2f);
  explicit OptimalSteps(const sim::MazeLayout& layout, float clearance_m = 0.7f, float step_m = 0.2f)
      : OptimalSteps(layout.wall_map(), clearance_m, step_m) {}

  // Env steps from start until within success_radius_m of goal; -1 when the start is not in
  // free space (no free lattice node within one pitch) or no free node is near the goal, or
  // the goal region is unreachable. Cost: one BFS over the lattice (milliseconds).
  int steps(sim::Vec2 start, sim::Vec2 goal, float success_radius_m = 1.0f) const;

  // The same search as a field: for every lattice node, the env steps to the goal region
  // (-1: blocked or unreachable), and the step a point at xy should take to go down it (the
  // free king move to the neighbour with the smallest value, as a displacement in metres; at a
  // goal-region node, the move onto it; {0, 0} where no node leads on). This is the map-aware expert that
  // drives the point optimally on the lattice. Empty field: the goal has no free node near it.
  std::vector<int32_t> goal_field(sim::Vec2 goal, float success_radius_m = 1.0f) const;
  sim::Vec2 descent_step(const std::vector<int32_t>& field, sim::Vec2 xy) const;

  int lattice_width() const { return width_; }
  int lattice_height() const { return height_; }

 private:
  int node_of(sim::Vec2 xy) const;  // nearest lattice node, -1 outside the lattice
  int nearest_free_node(sim::Vec2 xy) const;  // the nearest free node within one pitch, or -1
  bool move_ok(int x, int y, int dx, int dy) const;
  void seed_goal(sim::Vec2 goal, float success_radius_m, std::vector<int32_t>* dist,
                 std::vector<int>* queue) const;
  sim::Vec2 position(int node) const;
  bool free(int x, int y) const;

  sim::Vec2 origin_;
  float step_m_;
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> free_;       // lattice node has the clearance
  std::vector<uint8_t> free_half_;  // the half-pitch lattice (midpoints of diagonal moves)
};

}  // namespace xd::eval
