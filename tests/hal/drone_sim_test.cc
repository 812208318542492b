// DroneSimCore (xd_vehicle_sim --world drone) on the in-process SimBus: a planner stand-in sends
// DroneSetpoint frames and reads the DroneState frames back; the simulated drone goes where the
// setpoints say, holds when they stop, ignores another vehicle's frames and counts corrupt ones.
#include "drone_sim_core.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "xd/hal/sim_bus.h"
#include "xd/hal/vehicle_link.h"

namespace xd::targets {
namespace {

using hal::can::Message;
using hal::can::MessageKind;

constexpr uint64_t kTick_us = 20000;  // the planner's 50 Hz

struct Events final : EventSink {
  std::vector<std::string> names;
  void on_event(uint64_t, const char* name, const char*) override { names.emplace_back(name); }
  int count(const char* name) const {
    int n = 0;
    for (const std::string& s : names) n += s == name ? 1 : 0;
    return n;
  }
};

class DroneOnTheBus : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::Bridge bridge;
    bridge.params.world_size_m = 10.0f;
    world_ = std::make_unique<sim::DroneWorld>(bridge, sim::DroneParams(), 1);
    world_->set_state(0, sim::DroneState{sim::Vec3{2.0f, 2.0f, 3.0f}, sim::Vec3{}});
  }
  void configure(uint8_t vehicle) {
    DroneSimConfig config;
    config.vehicle = vehicle;
    ASSERT_EQ(core_.configure(&bus_.a(), world_.get(), config, &events_, now_us_), Status::kOk);
  }
  // One planner tick: optionally a setpoint frame, then the simulator's poll, then the planner
  // reads what came back.
  void tick(const hal::can::DroneSetpoint* sp, uint8_t vehicle = 0) {
    if (sp != nullptr) {
      Message m(*sp);
      m.vehicle = vehicle;
      hal::CanFrame f;
      ASSERT_EQ(planner_.encode(m, &f), Status::kOk);
      ASSERT_EQ(bus_.b().send(f, now_us_), 1);
    }
    ASSERT_EQ(core_.poll(now_us_), Status::kOk);
    hal::CanFrame f;
    while (bus_.b().receive(&f, now_us_, 0) == 1) {
      Message m;
      if (decoder_.decode(f, now_us_, &m) != hal::can::DecodeResult::kAccepted) continue;
      if (m.kind == MessageKind::kDroneState) {
        state_ = m.drone_state;
        state_vehicle_ = m.vehicle;
        ++states_;
      } else if (m.kind == MessageKind::kHeartbeat) {
        heartbeat_ = m.heartbeat;
      }
    }
    now_us_ += kTick_us;
  }
  sim::Vec3 reported() const { return sim::Vec3{state_.x_m, state_.y_m, state_.z_m}; }

  uint64_t now_us_ = 1000000;
  hal::SimBus bus_{3};
  std::unique_ptr<sim::DroneWorld> world_;
  DroneSimCore core_;
  Events events_;
  hal::can::Encoder planner_;
  hal::can::Decoder decoder_;
  hal::can::DroneState state_;
  uint8_t state_vehicle_ = 0xFF;
  uint32_t states_ = 0;
  hal::can::Heartbeat heartbeat_;
};

TEST_F(DroneOnTheBus, ASequenceOfSetpointFramesMovesTheDroneThere) {
  configure(0);
  const sim::Vec3 waypoints[] = {{4.0f, 2.0f, 3.0f}, {4.0f, 6.0f, 5.0f}, {7.0f, 6.0f, 8.0f}};
  for (const sim::Vec3& w : waypoints) {
    const hal::can::DroneSetpoint sp{w.x, w.y, w.z, 0.0f, 0.0f, 0.0f};
    for (int i = 0; i < 300; ++i) tick(&sp);  // 6 s per waypoint
    EXPECT_LT(sim::distance(core_.drone().position_m(), w), 0.1f)
        << "waypoint " << w.x << "," << w.y << "," << w.z;
    EXPECT_LT(sim::distance(reported(), core_.drone().position_m()), 0.002f) << "the bus reports the drone";
  }
  EXPECT_EQ(state_vehicle_, 0);
  EXPECT_EQ(heartbeat_.node_id, hal::can::kNodeVehicle);
  EXPECT_EQ(heartbeat_.node_state, hal::can::NodeState::kOperational);
  EXPECT_EQ(state_.flags & hal::can::kDroneFlagHolding, 0);
  EXPECT_EQ(core_.stats().setpoints, 900u);
  EXPECT_EQ(core_.stats().decode.rejected(), 0u);
  EXPECT_EQ(decoder_.stats().rejected(), 0u);
  EXPECT_EQ(decoder_.stats().lost, 0u);
  EXPECT_GE(states_, core_.stats().steps) << "one state after every world step at least";
  EXPECT_EQ(world_->contact_steps(0), 0u);
  EXPECT_EQ(world_->out_of_bounds_steps(0), 0u);

  // The planner goes quiet: the drone holds where it is and says so.
  const sim::Vec3 at = core_.drone().position_m();
  for (int i = 0; i < 150; ++i) tick(nullptr);
  EXPECT_TRUE(core_.drone().holding());
  EXPECT_NE(state_.flags & hal::can::kDroneFlagHolding, 0);
  EXPECT_EQ(heartbeat_.node_state, hal::can::NodeState::kSafeStop);
  EXPECT_LT(sim::distance(core_.drone().position_m(), at), 0.05f);
  EXPECT_EQ(core_.stats().holds, 1u);
  EXPECT_EQ(events_.count("holding"), 1);
}

TEST_F(DroneOnTheBus, AnotherVehiclesSetpointsAndCorruptFramesDoNotMoveIt) {
  configure(2);
  const hal::can::DroneSetpoint sp{8.0f, 8.0f, 8.0f, 0.0f, 0.0f, 0.0f};
  for (int i = 0; i < 100; ++i) tick(&sp, 0);  // vehicle 0's id: filtered out
  EXPECT_EQ(core_.stats().setpoints, 0u);
  EXPECT_LT(sim::distance(core_.drone().position_m(), sim::Vec3{2.0f, 2.0f, 3.0f}), 1e-3f);
  EXPECT_EQ(state_vehicle_, 2) << "it publishes on its own id offset";
  EXPECT_EQ(heartbeat_.node_id, hal::can::vehicle_node_id(2));

  hal::SimFaults corrupt;
  corrupt.corrupt_every_n = 1;
  hal::SimBus::set_faults(bus_.b(), corrupt);
  for (int i = 0; i < 50; ++i) tick(&sp, 2);
  EXPECT_EQ(core_.stats().setpoints, 0u);
  EXPECT_EQ(core_.stats().decode.bad_crc, hal::SimBus::stats(bus_.b()).corrupted);
  EXPECT_GE(core_.stats().decode.bad_crc, 50u);
  EXPECT_TRUE(core_.drone().holding());

  hal::SimBus::set_faults(bus_.b(), hal::SimFaults());
  for (int i = 0; i < 400; ++i) tick(&sp, 2);
  EXPECT_EQ(core_.stats().setpoints, 400u);
  EXPECT_LT(sim::distance(core_.drone().position_m(), sim::Vec3{8.0f, 8.0f, 8.0f}), 0.1f);
}

// The planner's side through hal::Vehicle: a drone VehicleLink reads DroneState and writes
// DroneSetpoint; its real-time calls allocate nothing.
TEST_F(DroneOnTheBus, ADroneVehicleLinkFliesTheDroneThroughTheHalInterface) {
  configure(0);
  hal::VehicleLinkConfig link_config;
  link_config.drone = true;
  hal::VehicleLink link;
  alignas(16) static uint8_t arena_memory[1024];
  Arena arena(arena_memory, sizeof(arena_memory));
  ASSERT_EQ(link.configure(&bus_.b(), link_config, &arena), Status::kOk);
  hal::Vehicle& vehicle = link;
  EXPECT_EQ(vehicle.state_dim(), 6);
  EXPECT_EQ(vehicle.write_setpoint(hal::can::Setpoint(), now_us_), Status::kUnsupported);
  const hal::can::DroneSetpoint sp{6.0f, 3.0f, 4.0f, 0.0f, 0.0f, 0.0f};
  uint64_t heap = 0;
  for (int i = 0; i < 400; ++i, now_us_ += kTick_us) {
    ASSERT_EQ(core_.poll(now_us_), Status::kOk);
    test::AllocCounter counter;
    ASSERT_EQ(vehicle.read(now_us_), Status::kOk);
    hal::DroneStateSample s;
    const bool have = vehicle.latest_drone_state(&s);
    ASSERT_EQ(vehicle.write_drone_setpoint(sp, now_us_), Status::kOk);
    (void)vehicle.health(now_us_);
    heap += counter.allocations();
    if (i > 10) {
      ASSERT_TRUE(have);
    }
  }
  EXPECT_EQ(heap, 0u) << "VehicleLink's drone calls are real-time";
  EXPECT_EQ(vehicle.health(now_us_), hal::LinkHealth::kOk);
  hal::DroneStateSample s;
  ASSERT_TRUE(vehicle.latest_drone_state(&s));
  EXPECT_LT(sim::distance(sim::Vec3{s.state.x_m, s.state.y_m, s.state.z_m}, sim::Vec3{6.0f, 3.0f, 4.0f}),
            0.1f);
  hal::VehicleStateSample planar;
  EXPECT_FALSE(vehicle.latest_state(&planar)) << "a drone link has no planar state";
  EXPECT_EQ(core_.stats().setpoints, 399u) << "all but the last one, still on the bus";
  EXPECT_EQ(link.stats().decode.rejected(), 0u);
  // A planar link refuses the drone pair and does not take drone states.
  hal::VehicleLink planar_link;
  Arena arena2(arena_memory, sizeof(arena_memory));
  ASSERT_EQ(planar_link.configure(&bus_.b(), hal::VehicleLinkConfig(), &arena2), Status::kOk);
  EXPECT_EQ(planar_link.state_dim(), 4);
  EXPECT_EQ(planar_link.write_drone_setpoint(sp, now_us_), Status::kUnsupported);
  ASSERT_EQ(core_.poll(now_us_ + 100000), Status::kOk);
  ASSERT_EQ(planar_link.read(now_us_ + 100000), Status::kOk);
  EXPECT_FALSE(planar_link.latest_drone_state(&s));
}

}  // namespace
}  // namespace xd::targets
