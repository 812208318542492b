// The Reeds-Shepp expert and the car tracker (PlanFollower::car_command) closed loop on the
// car world: expert paths are free and deterministic, their timing respects the car, and the
// tracker drives them to the goal without touching a wall, reversing where the path does.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "alloc_counter.h"
#include "xd/planners/plan_follower.h"
#include "xd/rtcore/random.h"
#include "xd/sim/car_expert.h"
#include "xd/sim/car_reference.h"
#include "xd/sim/car_world.h"
#include "xd/sim/tasks.h"

namespace xd::sim {
namespace {

using planners::CarCommand;
using planners::FollowDecision;
using planners::kCarStateDim;

planners::Plan plan_view(const std::vector<float>& states) {
  planners::Plan plan;
  plan.outcome = planners::PlanOutcome::kExact;
  plan.source = planners::PlanSource::kDenoiser;
  plan.state_dim = kCarStateDim;
  plan.steps = static_cast<uint32_t>(states.size() / kCarStateDim);
  plan.states = Span<const float>(states.data(), states.size());
  return plan;
}

struct Drive {
  bool reached = false;
  int steps = 0;
  int reversing_steps = 0;
  uint32_t contact_steps = 0;
  uint64_t allocations = 0;  // inside the follower's calls
  FollowDecision last = FollowDecision::kNoPlan;
};

// Follows the timed states from `start` with the onboard follower; no replanning (a replan
// decision ends the run as a failure).
Drive follow(CarWorld& world, const CarState& start, const std::vector<float>& states, Vec2 goal,
             int max_steps) {
  Drive run;
  EXPECT_EQ(world.set_state(0, start), Status::kOk);
  planners::FollowerParams params;
  params.distance_dims = 2;
  planners::PlanFollower follower(params);
  const float goal_state[kCarStateDim] = {goal.x, goal.y, 1.0f, 0.0f, 0.0f};
  follower.begin_mission(goal_state, kCarStateDim);
  const planners::Plan plan = plan_view(states);
  follower.follow(plan, 0);
  for (int k = 0; k < max_steps; ++k) {
    const uint64_t now_us = static_cast<uint64_t>(k) * 100000u;
    float s[kCarStateDim];
    car_plan_state(world.state(0), s);
    FollowDecision decision;
    CarCommand cmd;
    {
      test::AllocCounter counter;
      decision = follower.check(s, now_us);
      cmd = follower.car_command(s, now_us);
      run.allocations += counter.allocations();
    }
    if (decision == FollowDecision::kReached) {
      run.reached = true;
      run.steps = k;
      break;
    }
    run.last = decision;
    if (decision != FollowDecision::kFollow) break;
    EXPECT_EQ(world.step(cmd.control), Status::kOk);
    if (world.state(0).speed_mps < -0.05f) ++run.reversing_steps;
  }
  run.contact_steps = world.contact_steps(0);
  return run;
}

const MazeLayout& medium() { return MazeLayout::get(MazeKind::kMedium); }

TEST(CarExpert, PathsAreFreeDeterministicAndTimedWithinTheCarsLimits) {
  const planners::CarModel model;
  CarExpert expert(MazeLayout::get(MazeKind::kLarge), model);
  const CarPose start{0.0, 0.0, 0.5};
  CarPath a, b;
  ASSERT_EQ(expert.plan(start, 12.0, 8.0, 7, &a), Status::kOk);
  ASSERT_EQ(expert.plan(start, 12.0, 8.0, 7, &b), Status::kOk);
  ASSERT_EQ(a.pieces.size(), b.pieces.size());
  for (size_t k = 0; k < a.pieces.size(); ++k) {
    EXPECT_EQ(a.pieces[k].length_m, b.pieces[k].length_m);
    EXPECT_EQ(a.pieces[k].start.x_m, b.pieces[k].start.x_m);
  }
  std::vector<float> states;
  const uint32_t n = time_car_path(a, expert.params(), &states);
  ASSERT_GE(n, 2u);
  ASSERT_EQ(states.size(), size_t{n} * kCarStateDim);
  const float* first = &states[0];
  const float* last = &states[(n - 1) * kCarStateDim];
  EXPECT_NEAR(first[0], 0.0f, 1e-5);
  EXPECT_NEAR(first[2], std::cos(0.5f), 1e-5);
  EXPECT_NEAR(last[0], 12.0f, 1e-3);
  EXPECT_NEAR(last[1], 8.0f, 1e-3);
  EXPECT_EQ(last[4], 0.0f);
  for (uint32_t k = 0; k < n; ++k) {
    const float* s = &states[k * kCarStateDim];
    EXPECT_LE(s[4], 1.5f + 1e-5f);
    EXPECT_GE(s[4], -0.8f - 1e-5f);
    const double heading = std::atan2(s[3], s[2]);
    EXPECT_FALSE(car_hits_walls(MazeLayout::get(MazeKind::kLarge), model, CarPose{s[0], s[1], heading}, 0.1));
    if (k > 0) {  // no state moves farther than the top speed allows
      const float* p = s - kCarStateDim;
      EXPECT_LE(std::hypot(s[0] - p[0], s[1] - p[1]), 0.1 * 1.5 + 1e-4);
    }
  }
}

TEST(CarTracker, DrivesAReversingPathToTheGoalWithoutContact) {
  // Facing the wall at x = -2 (0.9 m ahead of the nose), goal behind and to the left: the path
  // starts in reverse.
  const planners::CarModel model;
  CarExpert expert(medium(), model);
  const CarState start{0.0f, 0.0f, 3.14159265f, 0.0f};
  CarPath path;
  ASSERT_EQ(expert.plan(CarPose{0.0, 0.0, 3.14159265}, 4.0, 4.0, 3, &path), Status::kOk);
  EXPECT_GT(path.reverse_m, 1.0);
  std::vector<float> states;
  time_car_path(path, expert.params(), &states);
  CarWorld world(medium());
  const Drive run = follow(world, start, states, Vec2{4.0f, 4.0f}, 400);
  EXPECT_TRUE(run.reached);
  EXPECT_EQ(run.contact_steps, 0u);
  EXPECT_GE(run.reversing_steps, 10);
  EXPECT_EQ(run.allocations, 0u);
}

// Stitch-style problems (start anywhere with a random heading, goal 4 cells away) in the
// large maze: every expert path is driven to the goal, none touches a wall.
TEST(CarTracker, DrivesExpertPathsInTheLargeMazeWithoutContact) {
  const MazeLayout& large = MazeLayout::get(MazeKind::kLarge);
  const planners::CarModel model;
  CarExpert expert(large, model);
  CarWorld world(large);
  Pcg32 rng(11, 1);
  int runs = 0, reached = 0, with_reverse = 0;
  uint32_t contacts = 0;
  std::vector<float> states;
  for (int attempt = 0; attempt < 60 && runs < 20; ++attempt) {
    const Cell from = large.free_cells()[rng.bounded(static_cast<uint32_t>(large.free_cells().size()))];
    std::vector<Cell> goals;
    for (const Cell& c : large.free_cells()) {
      if (large.bfs_distance(from, c) == 4) goals.push_back(c);
    }
    if (goals.empty()) continue;
    const Vec2 s = noisy_cell_point(from, rng);
    const Vec2 g = noisy_cell_point(goals[rng.bounded(static_cast<uint32_t>(goals.size()))], rng);
    const float heading = static_cast<float>(rng.uniform(-3.14159265, 3.14159265));
    CarPath path;
    if (expert.plan(CarPose{s.x, s.y, heading}, g.x, g.y, attempt, &path) != Status::kOk) continue;
    time_car_path(path, expert.params(), &states);
    const Drive run = follow(world, CarState{s.x, s.y, heading, 0.0f}, states, g, 600);
    ++runs;
    reached += run.reached ? 1 : 0;
    contacts += run.contact_steps;
    with_reverse += run.reversing_steps > 0 ? 1 : 0;
  }
  ASSERT_EQ(runs, 20);
  EXPECT_EQ(reached, 20);
  EXPECT_EQ(contacts, 0u);
  EXPECT_GT(with_reverse, 0);
}

// The reference optimum: a straight 4 m at the car's limits, and the same goal behind a car
// facing away (reversing at half speed, or turning in the 8 m square, takes longer).
TEST(CarReference, TheOptimumIsTheFastestTimedExpertPath) {
  const planners::CarModel model;
  // 1 s to reach 2 m/s (1 m), then 2 m more at 2 m/s: within 1 m of x = 4 after 2 s.
  const int ahead = car_optimal_steps(medium(), model, CarPose{0.0, 0.0, 0.0}, 4.0, 0.0);
  EXPECT_GE(ahead, 20);
  EXPECT_LE(ahead, 21);
  const int behind = car_optimal_steps(medium(), model, CarPose{0.0, 0.0, 3.14159265}, 4.0, 0.0);
  EXPECT_GT(behind, ahead);
  EXPECT_LE(behind, 34);  // reversing all the way: 0.5 s to -1 m/s, then 2.75 m at 1 m/s
  CarReferenceParams one;
  one.attempts = 1;
  const int far =
      car_optimal_steps(MazeLayout::get(MazeKind::kLarge), model, CarPose{0.0, 0.0, 1.0}, 12.0, 8.0);
  const int far_one = car_optimal_steps(MazeLayout::get(MazeKind::kLarge), model, CarPose{0.0, 0.0, 1.0},
                                        12.0, 8.0, 1.0f, 0, one);
  EXPECT_GT(far, 0);
  EXPECT_LE(far, far_one);  // the best of 8 includes the first attempt
  EXPECT_EQ(car_optimal_steps(medium(), model, CarPose{5.5, 0.0, 0.0}, 4.0, 0.0), -1);  // nose in a wall
}

}  // namespace
}  // namespace xd::sim
