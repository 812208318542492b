// The evaluator's map-aware optimum (tools/eval/optimal_steps.h) on the real medium maze.
#include "optimal_steps.h"

#include <gtest/gtest.h>

#include <cmath>

namespace xd::eval {
namespace {

const sim::MazeLayout& medium() { return sim::MazeLayout::get(sim::MazeKind::kMedium); }

// GIVEN two points in one straight free corridor WHEN the optimum is asked THEN it is the
// straight-line step count to the 1 m success disc (0.2 m per step), within one step of snapping.
TEST(OptimalSteps, StraightCorridorIsTheStraightLine) {
  const OptimalSteps opt(medium());
  // Row i = 1 of the medium maze is free from j = 1 to j = 2 (x = 0 .. 4 m, y = 0).
  ASSERT_TRUE(medium().is_free({1, 1}) && medium().is_free({1, 2}));
  const int steps = opt.steps({0.0f, 0.0f}, {4.0f, 0.0f});
  EXPECT_NEAR(steps, (4.0 - 1.0) / 0.2, 1.0);
  EXPECT_EQ(opt.steps({0.0f, 0.0f}, {0.5f, 0.0f}), 0);  // already inside the success disc
}

// A diagonal move covers 0.2 m on both axes in one step (the dynamics clip per axis).
TEST(OptimalSteps, DiagonalsCostOneStepPerPitch) {
  const OptimalSteps opt(medium());
  const int straight = opt.steps({0.0f, 0.0f}, {4.0f, 0.0f});
  ASSERT_GT(straight, 0);
  // Cell (1, 1) is 4 m wide: a 2 m diagonal inside it takes as many steps as 2 m straight.
  const int diagonal = opt.steps({-1.0f, -1.0f}, {1.0f, 1.0f}, 0.2f);
  const int axis = opt.steps({-1.0f, -1.0f}, {1.0f, -1.0f}, 0.2f);
  EXPECT_GE(diagonal, 0);
  EXPECT_NEAR(diagonal, axis, 1);
}

// Walls make the optimum longer than the straight line, and a point inside a wall has none.
TEST(OptimalSteps, WallsLengthenTheOptimumAndBlockInvalidPoints) {
  const OptimalSteps opt(medium());
  // Find two free cells two apart in a row with a wall cell between them (the map decides).
  const sim::MazeLayout& m = medium();
  bool found = false;
  for (int i = 0; i < m.rows() && !found; ++i) {
    for (int j = 0; j + 2 < m.cols() && !found; ++j) {
      if (!(m.is_free({i, j}) && m.is_wall({i, j + 1}) && m.is_free({i, j + 2}))) continue;
      if (m.bfs_distance({i, j}, {i, j + 2}) < 0) continue;
      found = true;
      const sim::Vec2 a = sim::MazeLayout::cell_center({i, j}), b = sim::MazeLayout::cell_center({i, j + 2});
      const int around = opt.steps(a, b);
      EXPECT_GT(around, (8.0 - 1.0) / 0.2 + 5) << "the straight line crosses a wall";
      // No longer than walking the BFS cell path centre to centre at 0.2 m per step.
      EXPECT_LE(around, m.bfs_distance({i, j}, {i, j + 2}) * 4.0 / 0.2);
      EXPECT_EQ(opt.steps(sim::MazeLayout::cell_center({i, j + 1}), b), -1);  // start in the wall
    }
  }
  ASSERT_TRUE(found);
}

}  // namespace
}  // namespace xd::eval

#include "path_metrics.h"

namespace xd::eval {
namespace {

// A straight line at constant speed has no jerk; a cubic x = t^3 has jerk 6 everywhere; a sharp
// corner has a large jerk at the corner only.
TEST(PathMetrics, MeanSquaredJerkOfKnownPaths) {
  std::vector<sim::Vec2> line, cubic, corner;
  for (int i = 0; i < 50; ++i) {
    const double t = 0.1 * i;
    line.push_back({static_cast<float>(0.2 * i), 1.0f});
    cubic.push_back({static_cast<float>(t * t * t), 0.0f});
    corner.push_back(i < 25 ? sim::Vec2{0.2f * i, 0.0f} : sim::Vec2{0.2f * 24, 0.2f * (i - 24)});
  }
  EXPECT_NEAR(mean_squared_jerk(line, 0.1), 0.0, 1e-3);
  EXPECT_NEAR(mean_squared_jerk(cubic, 0.1), 36.0, 0.5);  // float rounding of t^3 up to 117
  EXPECT_GT(mean_squared_jerk(corner, 0.1), 100.0);
  EXPECT_EQ(mean_squared_jerk({{0, 0}, {1, 1}, {2, 2}}, 0.1), 0.0);
}

}  // namespace
}  // namespace xd::eval
