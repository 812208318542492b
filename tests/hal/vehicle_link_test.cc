// VehicleLink over the in-process SimBus: data flow, link health, each injected fault, and no
// heap in the real-time calls. The far end (endpoint B) plays the vehicle and the operator with
// a plain Encoder, so these tests also pin the wire contract from the other side.
#include <gtest/gtest.h>

#include "alloc_counter.h"
#include "xd/hal/sim_bus.h"
#include "xd/hal/vehicle_link.h"

namespace xd::hal {
namespace {

using can::Message;
using can::MessageKind;

constexpr uint64_t kTickUs = 20000;  // 50 Hz

class LinkFixture : public testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(link_.configure(&bus_.a(), config_, &arena_), Status::kOk);
    arena_.seal();
  }

  void vehicle_sends_state(float x, float y) {
    Message m;
    m.kind = MessageKind::kVehicleState;
    m.state = can::VehicleState{x, y, 0.1f, 0.0f};
    send_from_vehicle(m);
  }
  void vehicle_sends_heartbeat() {
    Message m;
    m.kind = MessageKind::kHeartbeat;
    m.heartbeat = can::Heartbeat{can::kNodeVehicle, can::NodeState::kOperational, 0, 0};
    send_from_vehicle(m);
  }
  void operator_sends(can::MissionCommandCode code, uint8_t mission_id) {
    Message m;
    m.kind = MessageKind::kMissionCommand;
    m.mission = can::MissionCommand{code, mission_id, 10.0f, 20.0f};
    send_from_vehicle(m);
  }
  void send_from_vehicle(const Message& m) {
    CanFrame f;
    ASSERT_EQ(far_encoder_.encode(m, &f), Status::kOk);
    ASSERT_EQ(bus_.b().send(f, now_us_), 1);
  }
  // What the vehicle received (decoded), for the planner -> vehicle direction.
  int vehicle_receives(Message* out) {
    CanFrame f;
    int accepted = 0;
    while (bus_.b().receive(&f, now_us_, 0) == 1) {
      if (far_decoder_.decode(f, now_us_, out) == can::DecodeResult::kAccepted) ++accepted;
    }
    return accepted;
  }
  // One 50 Hz cycle of a healthy vehicle.
  void tick(float x = 1.0f) {
    vehicle_sends_state(x, 2.0f);
    if ((now_us_ / kTickUs) % 5 == 0) vehicle_sends_heartbeat();
    ASSERT_EQ(link_.read(now_us_), Status::kOk);
    now_us_ += kTickUs;
  }

  SimBus bus_{42};
  alignas(16) uint8_t arena_bytes_[1024];
  Arena arena_{arena_bytes_, sizeof(arena_bytes_)};
  VehicleLinkConfig config_;
  VehicleLink link_;
  can::Encoder far_encoder_;
  can::Decoder far_decoder_;
  uint64_t now_us_ = 1'000'000;
};

TEST(VehicleLinkConfigure, RefusesBadArgumentsAndAFullArena) {
  SimBus bus;
  VehicleLink link;
  alignas(16) uint8_t small[16];
  Arena tiny(small, sizeof(small));
  VehicleLinkConfig config;
  EXPECT_EQ(link.configure(nullptr, config, &tiny), Status::kInvalidArgument);
  config.command_queue_depth = 0;
  EXPECT_EQ(link.configure(&bus.a(), config, &tiny), Status::kInvalidArgument);
  config = VehicleLinkConfig();
  config.vehicle_node_id = config.node_id;
  EXPECT_EQ(link.configure(&bus.a(), config, &tiny), Status::kInvalidArgument);
  config = VehicleLinkConfig();
  EXPECT_EQ(link.configure(&bus.a(), config, &tiny), Status::kArenaFull);
  EXPECT_EQ(link.health(0), LinkHealth::kNotConfigured);
  EXPECT_EQ(link.read(0), Status::kNotConfigured);
  EXPECT_EQ(link.write_heartbeat(can::NodeState::kBoot, 0), Status::kNotConfigured);
}

TEST_F(LinkFixture, DeliversStateWithItsTimestampAndReportsHealth) {
  EXPECT_EQ(link_.health(now_us_), LinkHealth::kWaiting);
  VehicleStateSample sample;
  EXPECT_FALSE(link_.latest_state(&sample));
  const uint64_t sent_at = now_us_;
  tick(3.5f);
  ASSERT_TRUE(link_.latest_state(&sample));
  EXPECT_NEAR(sample.state.x_m, 3.5f, 1e-3f);
  EXPECT_EQ(sample.stamp_us, sent_at);
  EXPECT_EQ(link_.health(now_us_), LinkHealth::kOk);
  can::Heartbeat hb;
  EXPECT_TRUE(link_.vehicle_heartbeat(&hb));
  EXPECT_EQ(hb.node_state, can::NodeState::kOperational);
}

TEST_F(LinkFixture, SetpointsStatusChunksAndHeartbeatsReachTheVehicle) {
  tick();
  ASSERT_EQ(link_.write_setpoint(can::Setpoint{4.0f, 5.0f, 0.2f, 0.0f}, now_us_), Status::kOk);
  can::PlanStatus status{can::PlanState::kExecuting, 9, can::PlanReason::kNone, 50, 12.0f};
  ASSERT_EQ(link_.write_status(status, now_us_), Status::kOk);
  can::TrajectoryChunk chunk;
  chunk.point_count = 3;
  chunk.x_m[2] = 7.0f;
  ASSERT_EQ(link_.write_chunk(chunk, now_us_), Status::kOk);
  ASSERT_EQ(link_.write_heartbeat(can::NodeState::kOperational, now_us_), Status::kOk);
  // Not due again within the period: nothing sent.
  ASSERT_EQ(link_.write_heartbeat(can::NodeState::kOperational, now_us_ + 1000), Status::kOk);
  EXPECT_EQ(link_.stats().tx_frames, 4u);

  Message out;
  EXPECT_EQ(vehicle_receives(&out), 4);
  EXPECT_EQ(out.kind, MessageKind::kHeartbeat);
  EXPECT_EQ(out.heartbeat.node_id, can::kNodePlanner);
  EXPECT_EQ(out.heartbeat.health_flags & 1, 1) << "link ok at that moment";
  EXPECT_EQ(far_decoder_.stats().rejected(), 0u);
  // Out-of-protocol values are refused before they reach the bus.
  EXPECT_EQ(link_.write_setpoint(can::Setpoint{99.0f, 0, 0, 0}, now_us_), Status::kOutOfRange);
}

TEST_F(LinkFixture, RealTimeCallsDoNotAllocate) {
  tick();
  test::AllocCounter counter;
  for (int i = 0; i < 200; ++i) {
    tick(0.01f * i);
    ASSERT_EQ(link_.write_setpoint(can::Setpoint{1.0f, 1.0f, 0, 0}, now_us_), Status::kOk);
    ASSERT_EQ(link_.write_heartbeat(can::NodeState::kOperational, now_us_), Status::kOk);
    (void)link_.health(now_us_);
    Message out;
    (void)vehicle_receives(&out);
  }
  EXPECT_EQ(counter.allocations(), 0u);
}

TEST_F(LinkFixture, DroppedFramesAreCountedAsLost) {
  SimFaults faults;
  faults.drop_every_n = 4;
  SimBus::set_faults(bus_.b(), faults);
  for (int i = 0; i < 100; ++i) tick();
  EXPECT_EQ(link_.health(now_us_ - kTickUs), LinkHealth::kOk) << "losing 1 in 4 is not stale";
  // One clean frame per stream closes the last gaps; then every drop shows up as a loss.
  SimBus::set_faults(bus_.b(), SimFaults());
  vehicle_sends_heartbeat();
  tick();
  const SimDirectionStats& bus_stats = SimBus::stats(bus_.b());
  EXPECT_GT(bus_stats.dropped, 0u);
  EXPECT_EQ(link_.stats().decode.lost, bus_stats.dropped);
}

TEST_F(LinkFixture, CorruptedFramesAreRejectedByCrcAndNeverUsed) {
  SimFaults faults;
  faults.corrupt_every_n = 3;
  SimBus::set_faults(bus_.b(), faults);
  for (int i = 0; i < 90; ++i) tick(5.0f);
  const SimDirectionStats& bus_stats = SimBus::stats(bus_.b());
  EXPECT_EQ(link_.stats().decode.bad_crc, bus_stats.corrupted);
  EXPECT_GT(bus_stats.corrupted, 0u);
  VehicleStateSample sample;
  ASSERT_TRUE(link_.latest_state(&sample));
  EXPECT_NEAR(sample.state.x_m, 5.0f, 1e-3f) << "no corrupted value got through";
}

TEST_F(LinkFixture, DuplicatesAreRejected) {
  SimFaults faults;
  faults.duplicate_every_n = 2;
  SimBus::set_faults(bus_.b(), faults);
  for (int i = 0; i < 50; ++i) tick();
  EXPECT_EQ(link_.stats().decode.repeated, SimBus::stats(bus_.b()).duplicated);
  EXPECT_EQ(link_.stats().decode.lost, 0u);
}

TEST_F(LinkFixture, DelayedFramesAreStampedOnArrival) {
  SimFaults faults;
  faults.delay_us = 60000;
  SimBus::set_faults(bus_.b(), faults);
  const uint64_t first_sent_us = now_us_;
  tick();  // sent now, arrives in 60 ms
  tick();
  EXPECT_EQ(link_.health(now_us_), LinkHealth::kWaiting) << "nothing has arrived yet";
  for (int i = 0; i < 3; ++i) tick();
  VehicleStateSample sample;
  ASSERT_TRUE(link_.latest_state(&sample));
  EXPECT_GE(sample.stamp_us, first_sent_us + faults.delay_us);
  EXPECT_EQ(link_.health(now_us_ - kTickUs), LinkHealth::kOk);
}

TEST_F(LinkFixture, AReaderThatFallsBehindRejectsStaleFrames) {
  tick();
  // The planner stalls for 200 ms while the vehicle keeps publishing at 50 Hz.
  const uint64_t stall_start_us = now_us_;
  uint32_t expected_stale = 0;
  for (int i = 0; i < 10; ++i) {
    vehicle_sends_state(1.0f + i, 1.0f);
    now_us_ += kTickUs;
  }
  const uint64_t read_at_us = now_us_ - kTickUs;
  for (int i = 0; i < 10; ++i) {
    if (read_at_us - (stall_start_us + i * kTickUs) > config_.decoder.max_age_us) ++expected_stale;
  }
  ASSERT_EQ(link_.read(read_at_us), Status::kOk);
  EXPECT_GT(expected_stale, 0u);
  EXPECT_EQ(link_.stats().decode.stale, expected_stale);
  VehicleStateSample sample;
  ASSERT_TRUE(link_.latest_state(&sample));
  EXPECT_NEAR(sample.state.x_m, 10.0f, 1e-3f) << "the newest state is the one kept";
  EXPECT_EQ(link_.stats().decode.lost, 0u) << "stale frames are not losses";
}

TEST_F(LinkFixture, ASilentVehicleIsLostWithinTheTimeout) {
  for (int i = 0; i < 10; ++i) tick();
  SimFaults faults;
  faults.silent = true;
  SimBus::set_faults(bus_.b(), faults);
  const uint64_t silence_from_us = now_us_;
  LinkHealth health = LinkHealth::kOk;
  uint64_t lost_at_us = 0;
  for (int i = 0; i < 50 && lost_at_us == 0; ++i) {
    tick();
    health = link_.health(now_us_);
    if (health == LinkHealth::kLost) lost_at_us = now_us_;
  }
  ASSERT_NE(lost_at_us, 0u);
  // The last state frame was received at silence_from_us - kTickUs; Lost follows
  // vehicle_timeout_us after it, within one tick.
  EXPECT_LE(lost_at_us - (silence_from_us - kTickUs), config_.vehicle_timeout_us + 2 * kTickUs);
  // Recovery: the vehicle comes back, health returns to ok.
  SimBus::set_faults(bus_.b(), SimFaults());
  tick();
  EXPECT_EQ(link_.health(now_us_ - kTickUs), LinkHealth::kOk);
}

TEST_F(LinkFixture, MissionCommandsAreQueuedInOrderAndAbortIsNeverLost) {
  tick();
  operator_sends(can::MissionCommandCode::kSetGoal, 1);
  operator_sends(can::MissionCommandCode::kStart, 1);
  ASSERT_EQ(link_.read(now_us_), Status::kOk);
  can::MissionCommand cmd;
  ASSERT_EQ(link_.pop_command(&cmd), Status::kOk);
  EXPECT_EQ(cmd.command, can::MissionCommandCode::kSetGoal);
  EXPECT_NEAR(cmd.goal_x_m, 10.0f, 1e-3f);
  ASSERT_EQ(link_.pop_command(&cmd), Status::kOk);
  EXPECT_EQ(cmd.command, can::MissionCommandCode::kStart);
  EXPECT_EQ(link_.pop_command(&cmd), Status::kEmpty);

  // Flood the queue (depth 8), then abort: the abort is what the planner sees.
  for (uint8_t i = 0; i < 12; ++i) operator_sends(can::MissionCommandCode::kSetGoal, i);
  operator_sends(can::MissionCommandCode::kAbort, 99);
  ASSERT_EQ(link_.read(now_us_), Status::kOk);
  ASSERT_EQ(link_.pop_command(&cmd), Status::kOk);
  EXPECT_EQ(cmd.command, can::MissionCommandCode::kAbort);
  EXPECT_EQ(cmd.mission_id, 99);
  EXPECT_EQ(link_.pop_command(&cmd), Status::kEmpty);
  EXPECT_EQ(link_.stats().commands_received, 15u);
  EXPECT_EQ(link_.stats().commands_dropped, 12u) << "4 overflowed, 8 superseded by the abort";
}

TEST_F(LinkFixture, ReadIsBoundedPerCall) {
  for (int i = 0; i < 100; ++i) vehicle_sends_state(1.0f, 1.0f);
  ASSERT_EQ(link_.read(now_us_), Status::kOk);
  EXPECT_EQ(link_.stats().rx_frames, config_.max_frames_per_read);
  ASSERT_EQ(link_.read(now_us_), Status::kOk);
  EXPECT_EQ(link_.stats().rx_frames, 100u);
}

TEST(SimBus, FiltersAndQueueFullBehaveLikeABus) {
  SimBus bus;
  const CanFilter only_0x100{0x100, 0x7FF, false};
  ASSERT_EQ(bus.b().set_filters(Span<const CanFilter>(&only_0x100, 1)), Status::kOk);
  CanFrame f;
  f.len = 1;
  f.id = 0x100;
  ASSERT_EQ(bus.a().send(f, 0), 1);
  f.id = 0x101;
  ASSERT_EQ(bus.a().send(f, 0), 1);
  CanFrame got;
  ASSERT_EQ(bus.b().receive(&got, 0, 0), 1);
  EXPECT_EQ(got.id, 0x100u);
  EXPECT_EQ(bus.b().receive(&got, 0, 0), 0);
  EXPECT_EQ(SimBus::stats(bus.a()).filtered, 1u);
  for (size_t i = 0; i < SimBus::kQueueFrames; ++i) ASSERT_EQ(bus.a().send(f, 0), 1);
  EXPECT_EQ(bus.a().send(f, 0), 0) << "a full queue says would-block";
  f.len = 9;
  EXPECT_LT(bus.b().send(f, 0), 0) << "an invalid frame is an error";
}

}  // namespace
}  // namespace xd::hal
