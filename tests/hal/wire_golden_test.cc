// One vehicle on the wire, byte for byte: a whole mission of xdiffuserd's DaemonCore with the
// vehicle simulator (SimBus, ManualClock, graph plans on the synthetic open-square pack), every
// frame either side sends hashed with its send time. The golden hash was measured on the code
// before fleets existed (commit 060cb4b, this same file built there); a change to the single-
// vehicle wire (ids, bytes, counters, timing) changes it. Fleets (--vehicles N > 1) must leave it.
#include <gtest/gtest.h>
#include <string.h>

#include <memory>
#include <vector>

#include "daemon_core.h"
#include "synthetic_pack.h"
#include "vehicle_sim_core.h"
#include "xd/hal/sim_bus.h"
#include "xd/rtcore/hash.h"

namespace xd::targets {
namespace {

// Hashes every frame sent through it: send time, id, length, flags, payload.
struct RecordingTransport final : hal::CanTransport {
  explicit RecordingTransport(hal::CanTransport* t) : inner(t) {}
  Status set_filters(Span<const hal::CanFilter> filters) override { return inner->set_filters(filters); }
  int send(const hal::CanFrame& frame, uint64_t now_us) override {
    const int rc = inner->send(frame, now_us);
    if (rc == 1) {
      hash = fnv1a64(&now_us, sizeof(now_us), hash);
      hash = fnv1a64(&frame.id, sizeof(frame.id), hash);
      hash = fnv1a64(&frame.len, sizeof(frame.len), hash);
      hash = fnv1a64(&frame.flags, sizeof(frame.flags), hash);
      hash = fnv1a64(frame.data, frame.len, hash);
      ++frames;
    }
    return rc;
  }
  int receive(hal::CanFrame* frame, uint64_t now_us, uint64_t timeout_us) override {
    return inner->receive(frame, now_us, timeout_us);
  }
  hal::CanTransport* inner;
  uint64_t hash = kFnv1a64Offset;
  uint32_t frames = 0;
};

TEST(SingleVehicleWire, AWholeMissionIsByteIdenticalToTheSingleVehicleProtocol) {
  std::vector<uint8_t> pack;
  ASSERT_EQ(test::build_open_square_pack(&pack), "");
  std::vector<uint32_t> words((pack.size() + 3) / 4);
  memcpy(words.data(), pack.data(), pack.size());
  const ByteSpan span(reinterpret_cast<const uint8_t*>(words.data()), pack.size());
  size_t bytes = 0;
  ASSERT_EQ(planners::Planner::arena_bytes(span, planners::PlannerConfig(), &bytes), Status::kOk);
  std::vector<uint64_t> planner_memory(bytes / 8 + 16), link_memory(64);
  Arena planner_arena(planner_memory.data(), planner_memory.size() * 8);
  Arena link_arena(link_memory.data(), link_memory.size() * 8);
  ManualClock clock(1000000);
  planners::Planner planner;
  ASSERT_EQ(planner.configure(span, planner_arena, planners::PlannerConfig()), Status::kOk);

  hal::SimBus bus(7);
  RecordingTransport daemon_side(&bus.a()), vehicle_side(&bus.b());
  hal::VehicleLink link;
  ASSERT_EQ(link.configure(&daemon_side, hal::VehicleLinkConfig(), &link_arena), Status::kOk);
  InlinePlanWorker worker(&planner, &clock);
  DaemonConfig config;
  config.follower.env_step_us = 20000;
  config.request.link_k = planner.pack().meta().graph_k;
  config.request.method = planners::Method::kGraphOnly;
  std::vector<uint64_t> core_memory(DaemonCore::arena_bytes(planner) / 8 + 1);
  Arena core_arena(core_memory.data(), core_memory.size() * 8);
  DaemonCore core;
  ASSERT_EQ(core.configure(&link, &link, &worker, &clock, config, nullptr, &core_arena), Status::kOk);

  sim::MazeWorld world(sim::MazeLayout::get(sim::MazeKind::kMedium));
  ASSERT_EQ(world.set_position(0, sim::Vec2{1.0f, 1.0f}), Status::kOk);
  VehicleSimConfig vc;
  vc.env_step_us = 20000;
  VehicleSimCore vehicle;
  ASSERT_EQ(vehicle.configure(&vehicle_side, &world, vc, nullptr, clock.now_us()), Status::kOk);

  hal::can::Encoder operator_encoder;
  auto command = [&](hal::can::MissionCommandCode code) {
    hal::can::MissionCommand m;
    m.command = code;
    m.mission_id = 7;
    m.goal_x_m = 4.5f;
    m.goal_y_m = 4.5f;
    hal::CanFrame frame;
    ASSERT_EQ(operator_encoder.encode(hal::can::Message(m), &frame), Status::kOk);
    ASSERT_EQ(bus.b().send(frame, clock.now_us()), 1);
  };
  bool reached = false;
  for (int tick = 0; tick < 2400; ++tick) {  // 12 s of 5 ms loops
    if (tick == 100) {
      command(hal::can::MissionCommandCode::kSetGoal);
      command(hal::can::MissionCommandCode::kStart);
    }
    (void)core.step();
    (void)vehicle.poll(clock.now_us());
    clock.advance_us(5000);
    reached = reached || core.state() == hal::can::PlanState::kReached;
  }
  ASSERT_TRUE(reached);
  printf("wire: daemon %u frames hash %016llx, vehicle %u frames hash %016llx\n", daemon_side.frames,
         static_cast<unsigned long long>(daemon_side.hash), vehicle_side.frames,
         static_cast<unsigned long long>(vehicle_side.hash));
  EXPECT_EQ(daemon_side.frames, 845u);
  EXPECT_EQ(daemon_side.hash, 0xfe101ade32ddee8cull);
  EXPECT_EQ(vehicle_side.frames, 720u);
  EXPECT_EQ(vehicle_side.hash, 0x26a681a9a15f464cull);
}

}  // namespace
}  // namespace xd::targets
