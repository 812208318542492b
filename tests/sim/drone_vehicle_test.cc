// DroneVehicle: the 3-D drone as a hal::Vehicle backend. PidTracker3 follows the newest fresh
// setpoint; stale setpoints make it hold its position; contact with the bridge is counted.
#include "xd/sim/drone_vehicle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace xd::sim {
namespace {

constexpr uint64_t kTick_us = 20000;  // the planner's 50 Hz setpoint rate

Bridge empty_bridge() {
  Bridge b;
  b.params.world_size_m = 10.0f;
  return b;
}

// One 2 m box, top face at z = 3 m, centred at (5, 5).
Bridge one_box_bridge() {
  Bridge b = empty_bridge();
  ConvexPart box;
  box.center = Vec3{5.0f, 5.0f, 2.0f};
  box.half_extent_m = Vec3{1.0f, 1.0f, 1.0f};
  box.kind = "pier";
  b.parts.push_back(box);
  return b;
}

hal::can::DroneSetpoint setpoint(Vec3 p, Vec3 v = Vec3{}) {
  return hal::can::DroneSetpoint{p.x, p.y, p.z, v.x, v.y, v.z};
}

void place(DroneWorld* world, Vec3 p) { world->set_state(0, DroneState{p, Vec3{}}); }

TEST(DroneVehicle, FollowsASetpointRamp) {
  DroneWorld world(empty_bridge(), DroneParams(), 1);
  place(&world, Vec3{2.0f, 5.0f, 5.0f});
  DroneVehicle v;
  ASSERT_EQ(v.configure(&world, DroneVehicleConfig(), 0), Status::kOk);
  EXPECT_EQ(v.state_dim(), 6);
  EXPECT_EQ(v.health(0), hal::LinkHealth::kOk);
  // A ramp at 1 m/s along x and 0.5 m/s up, 4 s long, sent at 50 Hz with its velocity reference.
  const Vec3 start{2.0f, 5.0f, 5.0f}, rate{1.0f, 0.0f, 0.5f};
  float worst_after_settle_m = 0.0f;
  uint64_t t = 0;
  for (int i = 0; i <= 200; ++i, t += kTick_us) {
    const float s = 0.02f * static_cast<float>(i);
    ASSERT_EQ(v.write_drone_setpoint(setpoint(start + s * rate, rate), t), Status::kOk);
    ASSERT_EQ(v.read(t), Status::kOk);
    if (s >= 1.0f)
      worst_after_settle_m = std::max(worst_after_settle_m, distance(v.position_m(), start + s * rate));
    EXPECT_FALSE(v.holding() && i > 2) << "fresh setpoints are followed, tick " << i;
  }
  const Vec3 end = start + 4.0f * rate;
  for (int i = 0; i < 100; ++i, t += kTick_us) {  // 2 s at the end point
    ASSERT_EQ(v.write_drone_setpoint(setpoint(end), t), Status::kOk);
    ASSERT_EQ(v.read(t), Status::kOk);
  }
  EXPECT_LT(worst_after_settle_m, 0.15f) << "tracking error on the ramp after 1 s";
  std::printf("ramp: worst tracking error after 1 s %.4f m, end error %.4f m\n",
              static_cast<double>(worst_after_settle_m), static_cast<double>(distance(v.position_m(), end)));
  EXPECT_LT(distance(v.position_m(), end), 0.02f);
  EXPECT_EQ(v.steps(), static_cast<uint32_t>(t / v.step_us() - (t % v.step_us() == 0 ? 1 : 0)));
  hal::DroneStateSample s;
  ASSERT_TRUE(v.latest_drone_state(&s));
  EXPECT_NEAR(s.state.x_m, end.x, 0.02f);
  EXPECT_NEAR(s.state.z_m, end.z, 0.02f);
  EXPECT_EQ(s.state.flags, 0) << "not holding, no contact";
  EXPECT_EQ(s.stamp_us % v.step_us(), 0u);
  EXPECT_EQ(v.contact_steps(), 0u);
}

// A circle of 1 m radius at 1.5 m/s (2.25 m/s^2 toward the centre): the PID alone lags it by
// about a / kp; the reference's acceleration fed forward (the default) follows it closely.
TEST(DroneVehicle, TheReferenceAccelerationFedForwardFollowsATurnCloser) {
  float worst_m[2] = {0.0f, 0.0f};
  for (int with_feed_forward = 0; with_feed_forward < 2; ++with_feed_forward) {
    DroneWorld world(empty_bridge(), DroneParams(), 1);
    const Vec3 centre{5.0f, 5.0f, 5.0f};
    const float radius_m = 1.0f, omega = 1.5f;
    place(&world, centre + Vec3{radius_m, 0.0f, 0.0f});
    DroneVehicleConfig config;
    if (with_feed_forward == 0) config.feed_forward = 0.0f;
    DroneVehicle v;
    ASSERT_EQ(v.configure(&world, config, 0), Status::kOk);
    uint64_t t = 0;
    for (int i = 0; i <= 400; ++i, t += kTick_us) {  // 8 s, almost two laps
      const float s = 0.02f * static_cast<float>(i);
      const Vec3 p = centre + Vec3{radius_m * std::cos(omega * s), radius_m * std::sin(omega * s), 0.0f};
      const Vec3 vel{-radius_m * omega * std::sin(omega * s), radius_m * omega * std::cos(omega * s), 0.0f};
      ASSERT_EQ(v.write_drone_setpoint(setpoint(p, vel), t), Status::kOk);
      ASSERT_EQ(v.read(t), Status::kOk);
      if (s >= 2.0f)
        worst_m[with_feed_forward] = std::max(worst_m[with_feed_forward], distance(v.position_m(), p));
    }
  }
  std::printf(
      "circle at 2.25 m/s^2: worst tracking error after 2 s %.4f m (PID only) / %.4f m (fed forward)\n",
      static_cast<double>(worst_m[0]), static_cast<double>(worst_m[1]));
  EXPECT_LT(worst_m[1], 0.5f * worst_m[0]);
  DroneWorld world(empty_bridge(), DroneParams(), 1);
  DroneVehicleConfig bad;
  bad.feed_forward = -1.0f;
  DroneVehicle v;
  EXPECT_EQ(v.configure(&world, bad, 0), Status::kInvalidArgument);
  bad.feed_forward = NAN;
  EXPECT_EQ(v.configure(&world, bad, 0), Status::kInvalidArgument);
}

TEST(DroneVehicle, HoldsItsPositionWhenSetpointsGoStaleAndResumesOnAFreshOne) {
  DroneWorld world(empty_bridge(), DroneParams(), 1);
  place(&world, Vec3{2.0f, 2.0f, 2.0f});
  DroneVehicleConfig config;
  config.setpoint_timeout_us = 250000;
  DroneVehicle v;
  ASSERT_EQ(v.configure(&world, config, 0), Status::kOk);
  EXPECT_TRUE(v.holding()) << "no setpoint yet";
  // Flying at 1.5 m/s toward x = 8 when the planner goes quiet at 1 s.
  uint64_t t = 0;
  for (int i = 0; i < 50; ++i, t += kTick_us) {
    const float s = 0.02f * static_cast<float>(i);
    ASSERT_EQ(v.write_drone_setpoint(setpoint(Vec3{2.0f + 1.5f * s, 2.0f, 2.0f}, Vec3{1.5f, 0, 0}), t),
              Status::kOk);
    ASSERT_EQ(v.read(t), Status::kOk);
  }
  const uint64_t last_setpoint_us = t - kTick_us;
  ASSERT_EQ(v.read(last_setpoint_us + config.setpoint_timeout_us), Status::kOk);
  EXPECT_FALSE(v.holding()) << "still fresh at the limit";
  Vec3 hold{};
  bool latched = false;
  for (; t < 7000000; t += kTick_us) {
    ASSERT_EQ(v.read(t), Status::kOk);
    if (v.holding() && !latched) {
      hold = v.position_m();
      latched = true;
    }
  }
  ASSERT_TRUE(latched);
  std::printf("hold: latched at x %.3f m, drift after 6 s %.4f m\n", static_cast<double>(hold.x),
              static_cast<double>(distance(v.position_m(), hold)));
  EXPECT_GT(hold.x, 3.0f) << "it was moving when the setpoints stopped";
  // It overshoots by its stopping distance (1.5^2 / (2 x 3) = 0.375 m), then comes back; the
  // tracker's integral (ki 0.5, clamped at 1) makes the last centimetres slow.
  EXPECT_LT(distance(v.position_m(), hold), 0.2f) << "it hovers near where the setpoints went stale";
  EXPECT_LT(std::fabs(v.velocity_mps().x) + std::fabs(v.velocity_mps().y) + std::fabs(v.velocity_mps().z),
            0.02f);
  EXPECT_LT(v.position_m().x, 5.0f) << "it did not keep flying along the old reference";
  hal::DroneStateSample s;
  ASSERT_TRUE(v.latest_drone_state(&s));
  EXPECT_EQ(s.state.flags & hal::can::kDroneFlagHolding, hal::can::kDroneFlagHolding);
  // A fresh setpoint ends the hold.
  ASSERT_EQ(v.write_drone_setpoint(setpoint(Vec3{6.0f, 2.0f, 2.0f}), t), Status::kOk);
  for (int i = 0; i < 300; ++i, t += kTick_us) {  // 6 s: 3 m from the hold point at |a| <= 3
    ASSERT_EQ(v.write_drone_setpoint(setpoint(Vec3{6.0f, 2.0f, 2.0f}), t), Status::kOk);
    ASSERT_EQ(v.read(t), Status::kOk);
  }
  EXPECT_FALSE(v.holding());
  EXPECT_LT(distance(v.position_m(), Vec3{6.0f, 2.0f, 2.0f}), 0.1f);
}

TEST(DroneVehicle, ContactWithTheStructureIsCounted) {
  for (const bool into_the_box : {false, true}) {
    SCOPED_TRACE(into_the_box);
    DroneWorld world(one_box_bridge(), DroneParams(), 1);
    place(&world, Vec3{5.0f, 5.0f, 4.5f});
    DroneVehicle v;
    ASSERT_EQ(v.configure(&world, DroneVehicleConfig(), 0), Status::kOk);
    // The box top is at z = 3 m, the drone's radius 0.15 m: 3.05 m touches, 4 m does not.
    const Vec3 target{5.0f, 5.0f, into_the_box ? 3.05f : 4.0f};
    bool flagged = false;
    uint64_t t = 0;
    for (int i = 0; i < 150; ++i, t += kTick_us) {
      ASSERT_EQ(v.write_drone_setpoint(setpoint(target), t), Status::kOk);
      ASSERT_EQ(v.read(t), Status::kOk);
      hal::DroneStateSample s;
      ASSERT_TRUE(v.latest_drone_state(&s));
      flagged = flagged || (s.state.flags & hal::can::kDroneFlagContact) != 0;
    }
    if (into_the_box) {
      EXPECT_GT(v.contact_steps(), 10u);
      EXPECT_TRUE(flagged);
    } else {
      EXPECT_EQ(v.contact_steps(), 0u);
      EXPECT_FALSE(flagged);
    }
    EXPECT_EQ(v.contact_steps(), world.contact_steps(0));
  }
}

TEST(DroneVehicle, RefusesPlanarCallsBadSetpointsAndBadWorlds) {
  DroneWorld world(empty_bridge(), DroneParams(), 1);
  place(&world, Vec3{1.0f, 1.0f, 1.0f});
  DroneVehicle unconfigured;
  EXPECT_EQ(unconfigured.read(0), Status::kNotConfigured);
  EXPECT_EQ(unconfigured.health(0), hal::LinkHealth::kNotConfigured);
  EXPECT_EQ(unconfigured.write_drone_setpoint(setpoint(Vec3{}), 0), Status::kNotConfigured);
  EXPECT_EQ(unconfigured.write_setpoint(hal::can::Setpoint(), 0), Status::kNotConfigured);
  hal::DroneStateSample s;
  EXPECT_FALSE(unconfigured.latest_drone_state(&s));

  DroneVehicle v;
  EXPECT_EQ(v.configure(nullptr, DroneVehicleConfig(), 0), Status::kInvalidArgument);
  DroneWorld two(empty_bridge(), DroneParams(), 2);
  EXPECT_EQ(v.configure(&two, DroneVehicleConfig(), 0), Status::kInvalidArgument);
  DroneVehicleConfig no_timeout;
  no_timeout.setpoint_timeout_us = 0;
  EXPECT_EQ(v.configure(&world, no_timeout, 0), Status::kInvalidArgument);
  ASSERT_EQ(v.configure(&world, DroneVehicleConfig(), 0), Status::kOk);
  hal::VehicleStateSample planar;
  EXPECT_FALSE(v.latest_state(&planar)) << "a drone has no planar state";
  EXPECT_EQ(v.write_setpoint(hal::can::Setpoint(), 0), Status::kUnsupported);
  hal::can::DroneSetpoint bad = setpoint(Vec3{2.0f, 2.0f, 2.0f});
  bad.vz_mps = NAN;
  EXPECT_EQ(v.write_drone_setpoint(bad, 0), Status::kOutOfRange);
  ASSERT_EQ(v.read(1000000), Status::kOk);
  EXPECT_TRUE(v.holding()) << "the refused setpoint was not taken";
  EXPECT_LT(distance(v.position_m(), Vec3{1.0f, 1.0f, 1.0f}), 1e-4f);
}

}  // namespace
}  // namespace xd::sim
