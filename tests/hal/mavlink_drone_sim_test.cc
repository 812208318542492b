// MavlinkDroneSimCore (xd_vehicle_sim --world drone --link mavlink) over UDP on loopback: a planner
// stand-in (a UDP server with a plain Encoder/Parser) sends SET_POSITION_TARGET_LOCAL_NED and reads
// LOCAL_POSITION_NED and HEARTBEAT back. The drone goes where the NED setpoints say (up is -down),
// refuses setpoints it cannot follow, ignores ones for another vehicle, and holds when they stop.
#include "mavlink_drone_sim_core.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include "xd/hal/udp_transport.h"

namespace xd::targets {
namespace {

namespace mv = hal::mavlink;

constexpr uint64_t kTick_us = 20000;

class MavlinkDrone : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::Bridge bridge;  // no parts: free space
    bridge.params.world_size_m = 10.0f;
    world_ = std::make_unique<sim::DroneWorld>(bridge, sim::DroneParams(), 1);
    world_->set_state(0, sim::DroneState{sim::Vec3{2.0f, 3.0f, 4.0f}, sim::Vec3{}});
    ASSERT_EQ(planner_udp_.open_server("127.0.0.1:0"), Status::kOk);
    ASSERT_EQ(sim_udp_.open_client(("127.0.0.1:" + std::to_string(planner_udp_.local_port())).c_str()),
              Status::kOk);
    ASSERT_EQ(core_.configure(&sim_udp_, world_.get(), MavlinkDroneSimConfig(), nullptr, now_us_),
              Status::kOk);
    planner_.configure(1, mv::kCompIdOnboardComputer);
    parser_.configure(mv::ParserConfig());
    tick(nullptr);  // the simulator's first state and heartbeat: the planner's server learns its peer
  }
  mv::Message setpoint(float n, float e, float d, uint16_t mask = mv::kTypeMaskPositionVelocity,
                       uint8_t frame = mv::kMavFrameLocalNed, uint8_t target = 1) {
    mv::Message m;
    m.id = mv::kIdSetPositionTargetLocalNed;
    m.position_target.target_system = target;
    m.position_target.target_component = mv::kCompIdAutopilot;
    m.position_target.coordinate_frame = frame;
    m.position_target.type_mask = mask;
    m.position_target.x_m = n, m.position_target.y_m = e, m.position_target.z_m = d;
    return m;
  }
  // One planner tick: optionally a frame, the simulator's poll, then the planner reads.
  void tick(const mv::Message* m) {
    if (m != nullptr) {
      uint8_t buf[mv::kMaxFrameBytes];
      const size_t n = planner_.encode(*m, 0, buf, sizeof(buf));
      ASSERT_EQ(planner_udp_.send(buf, n, now_us_), 1);
      usleep(300);  // loopback delivery is immediate; this only guards a busy host
    }
    ASSERT_EQ(core_.poll(now_us_), Status::kOk);
    uint8_t buf[2048];
    size_t n = 0;
    while (planner_udp_.receive(buf, sizeof(buf), &n, now_us_, 0) == 1) {
      parser_.reset();
      size_t used = 0;
      mv::Frame f;
      mv::Reject why;
      if (parser_.parse(buf, n, &used, &f, &why) != mv::ParseResult::kFrame) continue;
      if (f.msg.id == mv::kIdLocalPositionNed) last_ = f.msg.local_position, ++states_;
      if (f.msg.id == mv::kIdHeartbeat) hb_ = f.msg.heartbeat, ++heartbeats_;
    }
    now_us_ += kTick_us;
  }

  uint64_t now_us_ = 1000000;
  std::unique_ptr<sim::DroneWorld> world_;
  hal::UdpTransport planner_udp_, sim_udp_;
  MavlinkDroneSimCore core_;
  mv::Encoder planner_;
  mv::Parser parser_;
  mv::LocalPositionNed last_;
  mv::Heartbeat hb_;
  uint32_t states_ = 0, heartbeats_ = 0;
};

TEST_F(MavlinkDrone, PublishesItsPositionInNedAndAHeartbeat) {
  ASSERT_GE(states_, 1u);
  EXPECT_EQ(last_.x_m, 3.0f);   // north = world y
  EXPECT_EQ(last_.y_m, 2.0f);   // east = world x
  EXPECT_EQ(last_.z_m, -4.0f);  // down = -up
  ASSERT_EQ(heartbeats_, 1u);
  EXPECT_EQ(hb_.type, mv::kMavTypeQuadrotor);
  EXPECT_EQ(hb_.custom_mode & 1u, 1u);  // holding: no setpoint yet
}

TEST_F(MavlinkDrone, FollowsNedSetpointsUpwardAndHoldsWhenTheyStop) {
  const mv::Message up = setpoint(3.0f, 2.0f, -6.0f);  // 2 m straight above the start
  for (int i = 0; i < 150; ++i) tick(&up);             // 3 s
  EXPECT_EQ(core_.stats().setpoints, 150u);
  EXPECT_EQ(core_.stats().setpoints_refused, 0u);
  EXPECT_TRUE(core_.following());
  const sim::Vec3 p = core_.drone().position_m();
  EXPECT_NEAR(p.z, 6.0f, 0.3f);  // it climbed: world z is -down
  EXPECT_NEAR(p.x, 2.0f, 0.05f);
  EXPECT_NEAR(p.y, 3.0f, 0.05f);
  EXPECT_NEAR(last_.z_m, -p.z, 0.05f);
  for (int i = 0; i < 20; ++i) tick(nullptr);  // 400 ms without setpoints: past the 250 ms timeout
  EXPECT_FALSE(core_.following());
  EXPECT_EQ(core_.stats().holds, 1u);
}

TEST_F(MavlinkDrone, RefusesSetpointsItCannotFollowAndIgnoresOtherVehicles) {
  const mv::Message no_velocity = setpoint(3.0f, 2.0f, -6.0f, mv::kTypeMaskPositionVelocity | 8 | 16 | 32);
  const mv::Message body_frame = setpoint(3.0f, 2.0f, -6.0f, mv::kTypeMaskPositionVelocity, 8);  // BODY_NED
  mv::Message nan = setpoint(3.0f, 2.0f, -6.0f);
  nan.position_target.x_m = __builtin_nanf("");
  const mv::Message other =
      setpoint(3.0f, 2.0f, -6.0f, mv::kTypeMaskPositionVelocity, mv::kMavFrameLocalNed, 7);
  tick(&no_velocity);
  tick(&body_frame);
  tick(&nan);
  EXPECT_EQ(core_.stats().setpoints_refused, 3u);
  tick(&other);
  EXPECT_EQ(core_.stats().foreign, 1u);
  EXPECT_EQ(core_.stats().setpoints, 0u);
  EXPECT_FALSE(core_.following());
  const sim::Vec3 p = core_.drone().position_m();
  EXPECT_NEAR(p.z, 4.0f, 0.01f);  // held where it started
  EXPECT_EQ(core_.stats().lost, 0u);
}

}  // namespace
}  // namespace xd::targets
