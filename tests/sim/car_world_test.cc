// The car world: the bicycle's closed-form arc, the limits, wall and car contacts, NaN
// controls, determinism.
#include "xd/sim/car_world.h"

#include <gtest/gtest.h>

#include <cmath>

#include "xd/sim/car_footprint.h"

namespace xd::sim {
namespace {

using planners::CarControl;

// The medium maze's free 8 m x 8 m square [-2, 6] x [-2, 6] (rows 1-2, columns 1-2); the wall
// cell (1, 3) starts at x = 6 for y in [-2, 2].
const MazeLayout& medium() { return MazeLayout::get(MazeKind::kMedium); }

void drive(CarWorld& world, CarControl c, int steps) {
  for (int k = 0; k < steps; ++k) ASSERT_EQ(world.step(c), Status::kOk);
}

TEST(CarWorld, ConstantSteeringFollowsTheClosedFormArc) {
  CarWorld world(medium());
  ASSERT_EQ(world.set_state(0, CarState{0.0f, 2.0f, 0.0f, 1.0f}), Status::kOk);
  // Full left lock: curvature tan(atan 0.5) / 1.0 m = 0.5 / m; 20 steps at 1 m/s = 2 m of arc.
  drive(world, CarControl{0.0f, 0.463647609f}, 20);
  const CarState s = world.state(0);
  EXPECT_NEAR(s.heading_rad, 1.0, 1e-5);
  EXPECT_NEAR(s.x_m, 2.0 * std::sin(1.0), 1e-4);
  EXPECT_NEAR(s.y_m, 2.0 + 2.0 * (1.0 - std::cos(1.0)), 1e-4);
  EXPECT_FLOAT_EQ(s.speed_mps, 1.0f);
  EXPECT_EQ(world.contact_steps(0), 0u);
}

TEST(CarWorld, ReversingOnTheArcTurnsTheOtherWay) {
  CarWorld world(medium());
  ASSERT_EQ(world.set_state(0, CarState{2.0f, 2.0f, 0.0f, -1.0f}), Status::kOk);
  drive(world, CarControl{0.0f, 0.463647609f}, 10);  // 1 m backwards, steering left
  const CarState s = world.state(0);
  EXPECT_NEAR(s.heading_rad, -0.5, 1e-5);
  EXPECT_NEAR(s.x_m, 2.0 - 2.0 * std::sin(0.5), 1e-4);
  EXPECT_NEAR(s.y_m, 2.0 + 2.0 * (1.0 - std::cos(0.5)), 1e-4);
}

TEST(CarWorld, AccelerationSteeringAndSpeedAreClampedToTheModel) {
  CarWorld world(medium());
  ASSERT_EQ(world.set_state(0, CarState{-1.0f, 0.0f, 0.0f, 0.0f}), Status::kOk);
  // a = 10 is clamped to 2: the speed reaches 2 m/s after 1 s having covered 1 m, then holds.
  drive(world, CarControl{10.0f, 0.0f}, 10);
  EXPECT_NEAR(world.state(0).x_m, 0.0, 1e-4);
  EXPECT_NEAR(world.state(0).speed_mps, 2.0f, 1e-5);  // 50 float substeps of +0.04 m/s
  drive(world, CarControl{10.0f, 0.0f}, 5);
  EXPECT_NEAR(world.state(0).x_m, 1.0, 1e-4);
  EXPECT_FLOAT_EQ(world.state(0).speed_mps, 2.0f);

  // Reverse is capped at -1 m/s: from rest, -2 m/s^2 reaches it after 0.5 s (0.25 m), then
  // 0.5 s more at 1 m/s: 0.75 m backwards in 1 s.
  ASSERT_EQ(world.set_state(0, CarState{2.0f, 0.0f, 0.0f, 0.0f}), Status::kOk);
  drive(world, CarControl{-50.0f, 0.0f}, 10);
  EXPECT_NEAR(world.state(0).x_m, 1.25, 1e-4);
  EXPECT_FLOAT_EQ(world.state(0).speed_mps, -1.0f);

  // A steering angle past the lock turns as the lock does.
  CarWorld a(medium()), b(medium());
  ASSERT_EQ(a.set_state(0, CarState{0.0f, 2.0f, 0.0f, 1.0f}), Status::kOk);
  ASSERT_EQ(b.set_state(0, CarState{0.0f, 2.0f, 0.0f, 1.0f}), Status::kOk);
  drive(a, CarControl{0.0f, 1.2f}, 10);
  drive(b, CarControl{0.0f, 0.463647609f}, 10);
  EXPECT_EQ(a.state_hash(), b.state_hash());
}

TEST(CarWorld, AWallStopsTheCarAndTheContactIsCounted) {
  CarWorld world(medium());
  // Front bumper 1.1 m ahead of the rear axle: it meets the wall at x = 6 when the axle is at 4.9.
  ASSERT_EQ(world.set_state(0, CarState{3.0f, 0.0f, 0.0f, 1.0f}), Status::kOk);
  int contact_step = -1;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(world.step(CarControl{1.0f, 0.0f}), Status::kOk);
    if (world.contact(0) && contact_step < 0) contact_step = k;
    // Never inside the wall (Box2D's contact skin keeps the body about 2 cm off it).
    const CarState s = world.state(0);
    EXPECT_FALSE(car_hits_walls(medium(), world.model(), CarPose{s.x_m, s.y_m, s.heading_rad}, -0.01));
  }
  ASSERT_GE(contact_step, 0);
  const CarState s = world.state(0);
  EXPECT_EQ(s.speed_mps, 0.0f);
  EXPECT_GT(s.x_m, 4.85f);
  EXPECT_LT(s.x_m, 4.9f);
  EXPECT_NEAR(s.heading_rad, 0.0, 1e-3);
  // Still pushing: every step after the first touch is a contact step.
  EXPECT_EQ(world.contact_steps(0), static_cast<uint32_t>(30 - contact_step));
  // Backing away is free again.
  ASSERT_EQ(world.step(CarControl{-2.0f, 0.0f}), Status::kOk);
  EXPECT_FALSE(world.contact(0));
  EXPECT_LT(world.state(0).speed_mps, 0.0f);
}

TEST(CarWorld, CarsShareAWorldAndStopEachOther) {
  CarWorldDef def;
  def.car_count = 2;
  CarWorld world(medium(), def);
  ASSERT_EQ(world.set_state(0, CarState{-1.0f, 0.0f, 0.0f, 1.0f}), Status::kOk);
  // Overlapping bodies are refused.
  EXPECT_EQ(world.set_state(1, CarState{-0.5f, 0.2f, 0.3f, 0.0f}), Status::kInvalidArgument);
  ASSERT_EQ(world.set_state(1, CarState{2.0f, 0.0f, 3.14159265f, 1.0f}), Status::kOk);  // head-on
  const CarControl go[2] = {{0.0f, 0.0f}, {0.0f, 0.0f}};
  bool both = false;
  for (int k = 0; k < 20 && !both; ++k) {
    ASSERT_EQ(world.step(go, 2), Status::kOk);
    both = world.contact(0) && world.contact(1);
  }
  EXPECT_TRUE(both);
  EXPECT_EQ(world.state(0).speed_mps, 0.0f);
  EXPECT_EQ(world.state(1).speed_mps, 0.0f);
  EXPECT_EQ(world.step(go, 1), Status::kInvalidArgument);  // one control for two cars

  // Without car contacts they pass through each other.
  def.car_contacts = false;
  CarWorld ghosts(medium(), def);
  ASSERT_EQ(ghosts.set_state(0, CarState{-1.0f, 0.0f, 0.0f, 1.0f}), Status::kOk);
  ASSERT_EQ(ghosts.set_state(1, CarState{2.0f, 0.0f, 3.14159265f, 1.0f}), Status::kOk);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(ghosts.step(go, 2), Status::kOk);
  EXPECT_EQ(ghosts.contact_steps(0) + ghosts.contact_steps(1), 0u);
  EXPECT_NEAR(ghosts.state(0).x_m, 1.0, 1e-4);
}

TEST(CarWorld, BadStatesAndNanControlsAreRefused) {
  CarWorld world(medium());
  ASSERT_EQ(world.set_state(0, CarState{0.0f, 0.0f, 0.0f, 0.0f}), Status::kOk);
  EXPECT_EQ(world.set_state(1, CarState{}), Status::kOutOfRange);
  EXPECT_EQ(world.set_state(0, CarState{5.5f, 0.0f, 0.0f, 0.0f}),
            Status::kInvalidArgument);  // nose in the wall
  EXPECT_EQ(world.set_state(0, CarState{NAN, 0.0f, 0.0f, 0.0f}), Status::kInvalidArgument);
  EXPECT_EQ(world.set_state(0, CarState{0.0f, 0.0f, 0.0f, 2.5f}),
            Status::kInvalidArgument);  // over max speed
  EXPECT_EQ(world.set_state(0, CarState{0.0f, 0.0f, 0.0f, -1.5f}), Status::kInvalidArgument);
  const uint64_t before = world.state_hash();
  EXPECT_EQ(world.step(CarControl{NAN, 0.0f}), Status::kInvalidArgument);
  EXPECT_EQ(world.step(CarControl{1.0f, NAN}), Status::kInvalidArgument);
  EXPECT_EQ(world.state_hash(), before);
  EXPECT_EQ(world.step(nullptr, 1), Status::kInvalidArgument);
}

TEST(CarWorld, SameStatesAndControlsGiveTheSameBits) {
  auto run = [](float steer_bias) {
    CarWorld world(medium());
    EXPECT_EQ(world.set_state(0, CarState{0.0f, 0.0f, 0.3f, 0.0f}), Status::kOk);
    for (int k = 0; k < 200; ++k) {
      const float t = 0.05f * static_cast<float>(k);
      EXPECT_EQ(world.step(CarControl{2.0f * std::sin(t), 0.5f * std::cos(1.3f * t) + steer_bias}),
                Status::kOk);
    }
    return world.state_hash();
  };
  EXPECT_EQ(run(0.0f), run(0.0f));
  EXPECT_NE(run(0.0f), run(0.01f));
}

TEST(CarFootprint, TheBodyIsARectangleAroundTheRearAxle) {
  const planners::CarModel m;
  double c[4][2];
  car_corners(m, CarPose{1.0, 2.0, 0.0}, 0.0, c);
  EXPECT_NEAR(c[0][0], 0.9, 1e-6);  // rear bumper 0.1 m behind the axle
  EXPECT_NEAR(c[1][0], 2.1, 1e-6);  // front bumper 1.1 m ahead
  EXPECT_NEAR(c[0][1], 1.7, 1e-6);
  EXPECT_NEAR(c[2][1], 2.3, 1e-6);
  // Along the wall at x = 6 (cell (1, 3)): the nose at 5.95 is clear, at 6.05 it is not;
  // a 0.1 m margin makes 5.95 a hit.
  EXPECT_FALSE(car_hits_walls(medium(), m, CarPose{4.85, 0.0, 0.0}, 0.0));
  EXPECT_TRUE(car_hits_walls(medium(), m, CarPose{4.95, 0.0, 0.0}, 0.0));
  EXPECT_TRUE(car_hits_walls(medium(), m, CarPose{4.85, 0.0, 0.0}, 0.1));
  // Turned 90 degrees the same spot is free: the body is 0.6 m wide.
  EXPECT_FALSE(car_hits_walls(medium(), m, CarPose{5.0, 0.0, 1.5707963}, 0.0));
  EXPECT_TRUE(cars_overlap(m, CarPose{0, 0, 0}, CarPose{1.0, 0.5, 0.0}, 0.0));
  EXPECT_FALSE(cars_overlap(m, CarPose{0, 0, 0}, CarPose{1.0, 0.7, 0.0}, 0.0));
}

}  // namespace
}  // namespace xd::sim
