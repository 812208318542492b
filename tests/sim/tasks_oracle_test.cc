// The OGBench tasks, their noise and success test, and the scripted oracle.
#include <gtest/gtest.h>

#include <cmath>

#include "xd/sim/maze_world.h"
#include "xd/sim/oracle.h"
#include "xd/sim/tasks.h"

namespace xd::sim {
namespace {

TEST(Tasks, BfsLengthsMatchTheReferenceTable) {
  // facts.md A.3 [derived]: BFS lengths in cells of the five tasks per maze.
  const int expected[3][5] = {{10, 10, 6, 10, 8}, {15, 19, 12, 14, 15}, {30, 26, 30, 26, 17}};
  const MazeKind kinds[3] = {MazeKind::kMedium, MazeKind::kLarge, MazeKind::kGiant};
  for (int m = 0; m < 3; ++m) {
    const MazeLayout& layout = MazeLayout::get(kinds[m]);
    for (int t = 0; t < kTaskCount; ++t) {
      const TaskSpec& spec = ogbench_tasks(kinds[m])[t];
      EXPECT_EQ(layout.bfs_distance(spec.init, spec.goal), expected[m][t]) << maze_kind_name(kinds[m]) << " task " << t + 1;
    }
  }
}

TEST(Tasks, NoiseIsUniformWithinOneMetrePerAxis) {
  Pcg32 rng(5);
  float max_dx = 0, min_dx = 0;
  double sum = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    Problem p;
    ASSERT_EQ(sample_task_problem(MazeKind::kGiant, 1 + k % 5, rng, &p), Status::kOk);
    const TaskSpec& spec = ogbench_tasks(MazeKind::kGiant)[k % 5];
    const Vec2 ds = p.start - MazeLayout::cell_center(spec.init);
    const Vec2 dg = p.goal - MazeLayout::cell_center(spec.goal);
    for (float d : {ds.x, ds.y, dg.x, dg.y}) {
      ASSERT_GE(d, -1.0f);
      ASSERT_LE(d, 1.0f);
      max_dx = std::fmax(max_dx, d);
      min_dx = std::fmin(min_dx, d);
      sum += d;
    }
    ASSERT_EQ(validate_problem(MazeLayout::get(MazeKind::kGiant), p, nullptr), Status::kOk);
  }
  EXPECT_GT(max_dx, 0.99f);  // the whole range is used
  EXPECT_LT(min_dx, -0.99f);
  EXPECT_NEAR(sum / (4.0 * n), 0.0, 0.01);  // mean 0 (std of the mean ~0.002)
  Problem p;
  EXPECT_EQ(sample_task_problem(MazeKind::kGiant, 0, rng, &p), Status::kOutOfRange);
  EXPECT_EQ(sample_task_problem(MazeKind::kGiant, 6, rng, &p), Status::kOutOfRange);
}

TEST(Tasks, SuccessIsWithinOneMetre) {
  EXPECT_TRUE(is_success({0, 0}, {1.0f, 0}));
  EXPECT_TRUE(is_success({0, 0}, {0.7f, 0.7f}));
  EXPECT_FALSE(is_success({0, 0}, {0.71f, 0.71f}));
  EXPECT_FALSE(is_success({0, 0}, {1.001f, 0}));
}

TEST(Tasks, ValidateProblemRejectsWallsAndNaN) {
  const MazeLayout& g = MazeLayout::get(MazeKind::kGiant);
  std::string why;
  EXPECT_EQ(validate_problem(g, {{0, 0}, {4.0f, 0}, 0}, &why), Status::kInvalidArgument);  // goal in wall (1,2)
  EXPECT_NE(why.find("goal"), std::string::npos);
  EXPECT_EQ(validate_problem(g, {{NAN, 0}, {0, 0}, 0}, &why), Status::kInvalidArgument);
  EXPECT_NE(why.find("start"), std::string::npos);
  EXPECT_EQ(validate_problem(g, {{0, 0}, {0.5f, 0.5f}, 0}, &why), Status::kOk);
}

TEST(Oracle, HeadsToTheBfsBestNeighbourCentre) {
  const MazeLayout& g = MazeLayout::get(MazeKind::kGiant);
  const PointOracle oracle(g);
  for (const Cell& here : g.free_cells()) {
    for (const Cell& goal : {Cell{10, 14}, Cell{1, 1}, Cell{5, 9}}) {
      const Vec2 xy = MazeLayout::cell_center(here) + Vec2{0.3f, -0.2f};
      const Cell sub = MazeLayout::cell_of(oracle.subgoal(xy, MazeLayout::cell_center(goal)));
      const int d = g.bfs_distance(here, goal);
      if (d == 0) {
        EXPECT_EQ(sub, here);
      } else {
        // One step closer and a 4-neighbour.
        EXPECT_EQ(g.bfs_distance(sub, goal), d - 1);
        EXPECT_EQ(std::abs(sub.i - here.i) + std::abs(sub.j - here.j), 1);
      }
    }
  }
  const Vec2 dir = oracle.direction({0.3f, 0.4f}, {52.0f, 36.0f});
  EXPECT_NEAR(std::sqrt(dir.x * dir.x + dir.y * dir.y), 1.0f, 1e-5f);
}

TEST(Oracle, NoiselessControllerSolvesEveryTaskOfEveryMaze) {
  for (MazeKind kind : {MazeKind::kMedium, MazeKind::kLarge, MazeKind::kGiant}) {
    const MazeLayout& m = MazeLayout::get(kind);
    MazeWorld world(m);
    const PointOracle controller(m, true);
    Pcg32 rng(17);
    Gaussian gaussian;
    for (int t = 1; t <= kTaskCount; ++t) {
      Problem p;
      ASSERT_EQ(sample_task_problem(kind, t, rng, &p), Status::kOk);
      ASSERT_EQ(world.set_position(0, p.start), Status::kOk);
      int steps = 0;
      while (steps < kEvalEpisodeSteps && !is_success(world.position(0), p.goal)) {
        ASSERT_EQ(world.step(controller.action(world.position(0), p.goal, 0.0f, rng, gaussian)), Status::kOk);
        ++steps;
      }
      EXPECT_LT(steps, kEvalEpisodeSteps) << maze_kind_name(kind) << " task " << t;
      // It cannot be faster than the straight-line distance at 0.2 m per step.
      const Vec2 d = p.goal - p.start;
      EXPECT_GE(steps * kActionScale_m, std::sqrt(d.x * d.x + d.y * d.y) - kGoalTolerance_m - 1e-3f);
    }
  }
}

}  // namespace
}  // namespace xd::sim
