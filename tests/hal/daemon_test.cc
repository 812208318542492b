// DaemonCore <-> VehicleSimCore in closed loop on the in-process SimBus, with a ManualClock:
// the daemon's logic and every fault case of issue 6 without a kernel. The planner runs on
// the synthetic open-square pack (tests/planners/synthetic_pack.h: TDR distance = metres,
// 0..10 m); the vehicle is the Box2D point in the medium maze's open 2 x 2-cell corner
// (x, y in [-1.3, 5.3]), where that pack's straight plans are collision-free.
#include <gtest/gtest.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "daemon_core.h"
#include "synthetic_pack.h"
#include "vehicle_sim_core.h"
#include "xd/hal/sim_bus.h"

namespace xd::targets {
namespace {

using hal::can::MissionCommandCode;
using hal::can::PlanReason;
using hal::can::PlanState;

constexpr uint64_t kLoop_us = 5000;        // the daemon's loop period
constexpr uint64_t kEnvStep_us = 20000;    // vehicle pacing: 5x real time, as in the HIL runs
const sim::Vec2 kStart{1.0f, 1.0f};
const sim::Vec2 kGoal{4.5f, 4.5f};

struct Recorder final : EventSink {
  void on_event(uint64_t now_us, const char* name, const char* detail) override {
    if (getenv("XD_TEST_VERBOSE") != nullptr) printf("(%.6f) %s %s\n", now_us / 1e6, name, detail);
    if (strcmp(name, "safe_stop") == 0) ++safe_stops;
  }
  int safe_stops = 0;
};

const std::vector<uint8_t>& pack_bytes() {
  static std::vector<uint8_t>* bytes = [] {
    auto* b = new std::vector<uint8_t>();
    const std::string err = test::build_open_square_pack(b);
    EXPECT_EQ(err, "");
    return b;
  }();
  return *bytes;
}

// The daemon side: pack, arena, planner, link, core. Rebuilt to simulate a process restart.
struct Daemon {
  Daemon(hal::CanTransport* transport, const Clock* clock) {
    const std::vector<uint8_t>& pack = pack_bytes();
    words.resize((pack.size() + 3) / 4);
    memcpy(words.data(), pack.data(), pack.size());
    const ByteSpan span(reinterpret_cast<const uint8_t*>(words.data()), pack.size());
    size_t bytes = 0;
    EXPECT_EQ(planners::Planner::arena_bytes(span, planners::PlannerConfig(), &bytes), Status::kOk);
    planner_memory.resize(bytes / 8 + 16);
    link_memory.resize(512);
    planner_arena = std::make_unique<Arena>(planner_memory.data(), planner_memory.size() * 8);
    link_arena = std::make_unique<Arena>(link_memory.data(), link_memory.size() * 8);
    EXPECT_EQ(planner.configure(span, *planner_arena, planners::PlannerConfig()), Status::kOk);
    EXPECT_EQ(link.configure(transport, hal::VehicleLinkConfig(), link_arena.get()), Status::kOk);
    DaemonConfig config;
    config.env_step_us = kEnvStep_us;
    config.request.link_k = planner.pack().meta().graph_k;
    // The synthetic pack's denoiser is a constant (x0 = the square's centre), so diffusion
    // plans are not trackable paths; the graph-only method gives the route itself.
    config.request.method = planners::Method::kGraphOnly;
    EXPECT_EQ(core.configure(&link, &planner, clock, config, &events), Status::kOk);
  }
  std::vector<uint32_t> words;
  std::vector<uint64_t> planner_memory, link_memory;
  std::unique_ptr<Arena> planner_arena, link_arena;
  planners::Planner planner;
  hal::VehicleLink link;
  DaemonCore core;
  Recorder events;
};

class ClosedLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = std::make_unique<sim::MazeWorld>(sim::MazeLayout::get(sim::MazeKind::kMedium));
    ASSERT_EQ(world_->set_position(0, kStart), Status::kOk);
    VehicleSimConfig vc;
    vc.env_step_us = kEnvStep_us;
    ASSERT_EQ(vehicle_.configure(&bus_.b(), world_.get(), vc, nullptr, clock_.now_us()), Status::kOk);
    daemon_ = std::make_unique<Daemon>(&bus_.a(), &clock_);
  }

  // The operator's frames enter on the vehicle's side of the bus (they share that segment).
  void command(MissionCommandCode code, uint8_t mission, sim::Vec2 goal = {0.0f, 0.0f}) {
    hal::can::MissionCommand m;
    m.command = code;
    m.mission_id = mission;
    m.goal_x_m = goal.x;
    m.goal_y_m = goal.y;
    hal::CanFrame frame;
    ASSERT_EQ(operator_.encode(hal::can::Message(m), &frame), Status::kOk);
    ASSERT_EQ(bus_.b().send(frame, clock_.now_us()), 1);
  }
  void start_mission(uint8_t mission, sim::Vec2 goal) {
    command(MissionCommandCode::kSetGoal, mission, goal);
    command(MissionCommandCode::kStart, mission);
  }

  // One loop period: the daemon steps (heap counted), the vehicle polls.
  void tick() {
    {
      test::AllocCounter counter;
      (void)daemon_->core.step();
      daemon_heap_ += counter.allocations();
    }
    (void)vehicle_.poll(clock_.now_us());
    clock_.advance_us(kLoop_us);
  }
  // Ticks until pred() or max_us of simulated time; true if pred() held.
  template <class Pred>
  bool run_until(Pred pred, uint64_t max_us) {
    const uint64_t end = clock_.now_us() + max_us;
    while (clock_.now_us() < end) {
      tick();
      if (pred()) return true;
    }
    return false;
  }
  bool reached() const { return daemon_->core.state() == PlanState::kReached; }
  float distance_to_goal() const {
    const sim::Vec2 p = vehicle_.position();
    return hypotf(p.x - kGoal.x, p.y - kGoal.y);
  }

  ManualClock clock_{1000000};
  hal::SimBus bus_{7};
  std::unique_ptr<sim::MazeWorld> world_;
  VehicleSimCore vehicle_;
  std::unique_ptr<Daemon> daemon_;
  hal::can::Encoder operator_;
  uint64_t daemon_heap_ = 0;
};

// GIVEN a vehicle at rest WHEN a goal and a start arrive THEN it plans, streams and the
// vehicle ends within the goal tolerance, with no heap in any daemon step (plans included).
TEST_F(ClosedLoop, ReachesTheGoalWithNoHeapInTheLoop) {
  ASSERT_TRUE(run_until([] { return false; }, 200000) || true);  // link up, heartbeats
  EXPECT_EQ(daemon_->core.state(), PlanState::kIdle);
  start_mission(7, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  EXPECT_LE(distance_to_goal(), 1.0f);
  EXPECT_EQ(daemon_->core.mission_id(), 7);
  EXPECT_GE(daemon_->core.stats().plans, 1u);
  EXPECT_GT(vehicle_.stats().setpoints, 10u);
  EXPECT_GE(vehicle_.stats().chunks, 1u);
  EXPECT_EQ(daemon_->core.stats().safe_stops, 0u);
  EXPECT_EQ(daemon_heap_, 0u);
  // After reaching: the daemon holds (zero-velocity setpoints) and the vehicle stays put.
  const sim::Vec2 at = vehicle_.position();
  run_until([] { return false; }, 1000000);
  EXPECT_EQ(daemon_->core.last_setpoint().vx_mps, 0.0f);
  EXPECT_LT(hypotf(vehicle_.position().x - at.x, vehicle_.position().y - at.y), 0.25f);
}

TEST_F(ClosedLoop, RepeatedCommandsAreNotActedOnTwice) {
  start_mission(3, kGoal);
  run_until([] { return false; }, 300000);
  start_mission(3, kGoal);  // an operator retry of the same mission
  start_mission(3, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000));
  EXPECT_EQ(daemon_->core.stats().duplicate_commands, 4u);
  EXPECT_EQ(daemon_->core.stats().missions_reached, 1u);
}

// A mission that arrives before the vehicle was heard: the daemon waits (safe stop, link
// lost) and starts from the vehicle's real position once the link is up.
TEST_F(ClosedLoop, AMissionBeforeTheFirstStateStartsFromTheRealPosition) {
  start_mission(2, kGoal);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kExecuting; }, 2000000));
  EXPECT_GE(daemon_->core.stats().plans, 1u);
  const hal::can::Setpoint sp = daemon_->core.last_setpoint();
  EXPECT_LT(hypotf(sp.x_m - kStart.x, sp.y_m - kStart.y), 0.5f);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000));
}

TEST_F(ClosedLoop, StartWithoutAGoalIsRejected) {
  command(MissionCommandCode::kStart, 9);
  run_until([] { return false; }, 100000);
  EXPECT_EQ(daemon_->core.state(), PlanState::kIdle);
  EXPECT_EQ(daemon_->core.stats().rejected_commands, 1u);
  EXPECT_EQ(vehicle_.stats().setpoints, 0u);
}

TEST_F(ClosedLoop, AbortStopsTheVehicle) {
  start_mission(4, kGoal);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kExecuting; }, 2000000));
  run_until([] { return false; }, 300000);
  command(MissionCommandCode::kAbort, 4);
  run_until([] { return false; }, 50000);
  EXPECT_EQ(daemon_->core.state(), PlanState::kSafeStop);
  EXPECT_EQ(daemon_->core.reason(), PlanReason::kAborted);
  EXPECT_EQ(daemon_->core.last_setpoint().vx_mps, 0.0f);
  const sim::Vec2 at = vehicle_.position();
  run_until([] { return false; }, 1000000);
  EXPECT_LT(hypotf(vehicle_.position().x - at.x, vehicle_.position().y - at.y), 0.25f);  // one step of settling
  EXPECT_GT(distance_to_goal(), 1.0f);
}

// Frames dropped both ways (1 in 5): every loss is counted, nothing triggers a stop.
TEST_F(ClosedLoop, DroppedFramesAreCountedAndTheMissionCompletes) {
  hal::SimFaults faults;
  faults.drop_every_n = 5;
  hal::SimBus::set_faults(bus_.a(), faults);
  hal::SimBus::set_faults(bus_.b(), faults);
  run_until([] { return false; }, 200000);
  start_mission(5, kGoal);
  run_until([] { return false; }, 100000);
  start_mission(5, kGoal);  // the operator repeats: one of the two commands may be dropped
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  const uint32_t dropped_to_daemon = hal::SimBus::stats(bus_.b()).dropped;
  const uint32_t lost_at_daemon = daemon_->link.stats().decode.lost;
  EXPECT_GT(dropped_to_daemon, 20u);
  // Each drop is a counter gap, except a stream's very first frame (nothing to compare with).
  EXPECT_LE(lost_at_daemon, dropped_to_daemon);
  EXPECT_GE(lost_at_daemon + 3, dropped_to_daemon);
  EXPECT_LE(vehicle_.stats().decode.lost, hal::SimBus::stats(bus_.a()).dropped);
  EXPECT_GE(vehicle_.stats().decode.lost + 4, hal::SimBus::stats(bus_.a()).dropped);
  EXPECT_EQ(daemon_->core.stats().safe_stops, 0u);
  EXPECT_EQ(daemon_heap_, 0u);
}

// One bit flipped in 1 of 7 frames: rejected by the CRC, counted, never used.
TEST_F(ClosedLoop, CorruptedFramesAreRejectedAndCounted) {
  hal::SimFaults faults;
  faults.corrupt_every_n = 7;
  hal::SimBus::set_faults(bus_.a(), faults);
  hal::SimBus::set_faults(bus_.b(), faults);
  start_mission(6, kGoal);
  run_until([] { return false; }, 100000);
  start_mission(6, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000));
  EXPECT_EQ(daemon_->link.stats().decode.bad_crc, hal::SimBus::stats(bus_.b()).corrupted);
  EXPECT_EQ(vehicle_.stats().decode.bad_crc, hal::SimBus::stats(bus_.a()).corrupted);
  EXPECT_GT(hal::SimBus::stats(bus_.a()).corrupted, 10u);
  EXPECT_LE(distance_to_goal(), 1.0f);
}

// 40 ms of extra latency both ways: nothing is stale (stamped on arrival), no stop.
TEST_F(ClosedLoop, DelayedFramesStillReachTheGoal) {
  hal::SimFaults faults;
  faults.delay_us = 40000;
  hal::SimBus::set_faults(bus_.a(), faults);
  hal::SimBus::set_faults(bus_.b(), faults);
  start_mission(8, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000));
  EXPECT_EQ(daemon_->link.stats().decode.stale, 0u);
  EXPECT_EQ(daemon_->core.stats().safe_stops, 0u);
}

// The vehicle goes silent mid-mission: the daemon commands a stop within the documented
// bound (state timeout 100 ms + one loop), then resumes and completes when it is back.
TEST_F(ClosedLoop, ASilentVehicleIsStoppedWithinTheBoundAndResumes) {
  run_until([] { return false; }, 200000);
  start_mission(9, kGoal);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kExecuting; }, 2000000));
  run_until([] { return false; }, 200000);
  hal::SimFaults silent;
  silent.silent = true;
  hal::SimBus::set_faults(bus_.b(), silent);
  const uint64_t silent_at = clock_.now_us();
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kSafeStop; }, 1000000));
  const uint64_t stop_after_us = clock_.now_us() - silent_at;
  EXPECT_LE(stop_after_us, 100000u + 2 * kLoop_us);
  EXPECT_LE(daemon_->core.stats().max_stop_latency_us, 100000u + 2 * kLoop_us + kEnvStep_us);
  EXPECT_EQ(daemon_->core.reason(), PlanReason::kStateStale);
  EXPECT_EQ(daemon_->core.last_setpoint().vx_mps, 0.0f);
  EXPECT_EQ(daemon_->core.last_setpoint().vy_mps, 0.0f);
  run_until([] { return false; }, 500000);
  EXPECT_EQ(daemon_->core.state(), PlanState::kSafeStop);  // still silent: still stopped
  hal::SimBus::set_faults(bus_.b(), hal::SimFaults());
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  EXPECT_EQ(daemon_->core.stats().resumes, 1u);
  EXPECT_EQ(daemon_heap_, 0u);
}

// The planner process dies mid-mission: the vehicle stops by itself on stale setpoints; a
// new daemon starts idle, the operator re-sends the mission, the vehicle follows again.
TEST_F(ClosedLoop, APlannerRestartStopsTheVehicleUntilTheNewDaemonStreams) {
  start_mission(11, kGoal);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kExecuting; }, 2000000));
  run_until([] { return false; }, 200000);
  ASSERT_TRUE(vehicle_.following());
  daemon_.reset();  // killed: nothing is sent any more
  const uint64_t killed_at = clock_.now_us();
  while (vehicle_.following() && clock_.now_us() < killed_at + 1000000) {
    (void)vehicle_.poll(clock_.now_us());
    clock_.advance_us(kLoop_us);
  }
  EXPECT_FALSE(vehicle_.following());
  EXPECT_LE(clock_.now_us() - killed_at, 250000u + kEnvStep_us + kLoop_us);
  const sim::Vec2 stopped_at = vehicle_.position();
  for (int i = 0; i < 100; ++i) {
    (void)vehicle_.poll(clock_.now_us());
    clock_.advance_us(kLoop_us);
  }
  EXPECT_EQ(vehicle_.position().x, stopped_at.x);
  EXPECT_EQ(vehicle_.position().y, stopped_at.y);

  daemon_ = std::make_unique<Daemon>(&bus_.a(), &clock_);
  run_until([] { return false; }, 300000);
  EXPECT_EQ(daemon_->core.state(), PlanState::kIdle);
  EXPECT_EQ(vehicle_.stats().planner_restarts, 1u);
  start_mission(11, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000));
  EXPECT_TRUE(vehicle_.stats().resumes >= 2u);
  EXPECT_LE(distance_to_goal(), 1.0f);
}

}  // namespace
}  // namespace xd::targets
