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

// Several vehicles in one world (xdtool eval --agents): one world step moves every agent, each
// toward its own setpoint, and a vehicle without a fresh setpoint holds still.
TEST(MazeVehicle, VehiclesOfOneWorldStepTogetherEachTowardItsOwnSetpoint) {
  MazeWorldDef def;
  def.agent_count = 3;
  def.agent_contacts = true;
  MazeWorld world(MazeLayout::get(MazeKind::kMedium), def);
  const Vec2 starts[3] = {{1.0f, 1.0f}, {5.0f, 1.0f}, {1.0f, 5.0f}};
  MazeVehicle v[3];
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(world.set_position(k, starts[k]), Status::kOk);
    MazeVehicleConfig config;
    config.agent = k;
    ASSERT_EQ(v[k].configure(&world, config, 0), Status::kOk);
  }
  hal::can::Setpoint east, north;
  east.x_m = starts[0].x + 0.1f;
  east.y_m = starts[0].y;
  north.x_m = starts[1].x;
  north.y_m = starts[1].y + 0.15f;
  ASSERT_EQ(v[0].write_setpoint(east, 0), Status::kOk);
  ASSERT_EQ(v[1].write_setpoint(north, 0), Status::kOk);  // agent 2: no setpoint
  ASSERT_EQ(step_together(&world, v, 3, kStep_us), Status::kOk);
  EXPECT_NEAR(v[0].position().x, starts[0].x + 0.1f, 1e-4);
  EXPECT_NEAR(v[0].position().y, starts[0].y, 1e-4);
  EXPECT_NEAR(v[1].position().y, starts[1].y + 0.15f, 1e-4);
  EXPECT_NEAR(v[1].position().x, starts[1].x, 1e-4);
  EXPECT_EQ(v[2].position().x, starts[2].x);
  EXPECT_EQ(v[2].position().y, starts[2].y);
  hal::VehicleStateSample s;
  ASSERT_TRUE(v[1].latest_state(&s));
  EXPECT_NEAR(s.state.vy_mps, 1.5f, 1e-3);
  EXPECT_EQ(s.stamp_us, kStep_us);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(v[k].env_steps(), 1u);
  // The fleet must be the world's agents in order, all of them.
  EXPECT_EQ(step_together(&world, v, 2, 2 * kStep_us), Status::kInvalidArgument);
  MazeVehicle swapped[3] = {v[1], v[0], v[2]};
  EXPECT_EQ(step_together(&world, swapped, 3, 2 * kStep_us), Status::kInvalidArgument);
  MazeVehicleConfig no_such_agent;
  no_such_agent.agent = 3;
  MazeVehicle extra;
  EXPECT_EQ(extra.configure(&world, no_such_agent, 0), Status::kInvalidArgument);
}

}  // namespace
}  // namespace xd::sim
