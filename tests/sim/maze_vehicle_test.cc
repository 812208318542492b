// MazeVehicle: the in-process backend of hal::Vehicle (the model eval and the CAN vehicle
// simulator share): PD on the newest fresh setpoint, one env step per env_step_us.
#include "xd/sim/maze_vehicle.h"

#include <gtest/gtest.h>

#include <cmath>

namespace xd::sim {
namespace {

constexpr uint64_t kStep_us = 100000;

TEST(MazeVehicle, StepsOncePerEnvStepTowardTheSetpoint) {
  MazeWorld world(MazeLayout::get(MazeKind::kMedium));
  ASSERT_EQ(world.set_position(0, {1.0f, 1.0f}), Status::kOk);
  MazeVehicle v;
  ASSERT_EQ(v.configure(&world, MazeVehicleConfig(), 0), Status::kOk);
  EXPECT_EQ(v.health(0), hal::LinkHealth::kOk);
  hal::can::Setpoint sp;
  sp.x_m = 1.1f;  // within 0.2 m: reached in one step (gain 5 undoes 0.2 m per unit action)
  sp.y_m = 1.0f;
  ASSERT_EQ(v.write_setpoint(sp, 0), Status::kOk);
  ASSERT_EQ(v.read(kStep_us - 1), Status::kOk);
  EXPECT_EQ(v.env_steps(), 0u);
  ASSERT_EQ(v.read(kStep_us), Status::kOk);
  EXPECT_EQ(v.env_steps(), 1u);
  hal::VehicleStateSample s;
  ASSERT_TRUE(v.latest_state(&s));
  EXPECT_NEAR(s.state.x_m, 1.1f, 1e-4);
  EXPECT_NEAR(s.state.vx_mps, 1.0f, 1e-3);  // 0.1 m in 0.1 s
  EXPECT_EQ(s.stamp_us, kStep_us);
}

TEST(MazeVehicle, AStaleSetpointGivesAZeroActionAndANonFiniteOneIsRefused) {
  MazeWorld world(MazeLayout::get(MazeKind::kMedium));
  ASSERT_EQ(world.set_position(0, {1.0f, 1.0f}), Status::kOk);
  MazeVehicleConfig config;
  config.setpoint_timeout_us = 250000;
  MazeVehicle v;
  ASSERT_EQ(v.configure(&world, config, 0), Status::kOk);
  hal::can::Setpoint sp;
  sp.x_m = 3.0f;
  sp.y_m = 1.0f;
  ASSERT_EQ(v.write_setpoint(sp, 0), Status::kOk);
  ASSERT_EQ(v.read(2 * kStep_us), Status::kOk);  // two fresh steps: 0.2 m each
  EXPECT_NEAR(v.position().x, 1.4f, 1e-4);
  ASSERT_EQ(v.read(5 * kStep_us), Status::kOk);  // setpoint 300+ ms old: stopped
  EXPECT_NEAR(v.position().x, 1.4f, 1e-4);
  sp.x_m = NAN;
  EXPECT_EQ(v.write_setpoint(sp, 5 * kStep_us), Status::kOutOfRange);
  MazeVehicle unconfigured;
  EXPECT_EQ(unconfigured.read(0), Status::kNotConfigured);
  EXPECT_EQ(unconfigured.health(0), hal::LinkHealth::kNotConfigured);
  EXPECT_EQ(v.configure(nullptr, config, 0), Status::kInvalidArgument);
}

// GIVEN a step overdue when a setpoint arrives WHEN the catch-up step runs at its earlier nominal
// time THEN the setpoint counts as fresh (before the fix its age wrapped around and the step got
// a zero action).
TEST(MazeVehicle, ASetpointNewerThanAnOverdueStepIsFresh) {
  MazeWorld world(MazeLayout::get(MazeKind::kMedium));
  ASSERT_EQ(world.set_position(0, {1.0f, 1.0f}), Status::kOk);
  MazeVehicle v;
  ASSERT_EQ(v.configure(&world, MazeVehicleConfig(), 0), Status::kOk);
  hal::can::Setpoint sp;
  sp.x_m = 1.1f;
  sp.y_m = 1.0f;
  ASSERT_EQ(v.write_setpoint(sp, kStep_us + kStep_us / 2), Status::kOk);  // the step due at kStep_us is late
  ASSERT_EQ(v.read(kStep_us + kStep_us / 2), Status::kOk);
  EXPECT_EQ(v.env_steps(), 1u);
  EXPECT_NEAR(v.position().x, 1.1f, 1e-4);
}

}  // namespace
}  // namespace xd::sim
