// DaemonCore <-> VehicleSimCore in closed loop on the in-process SimBus, with a ManualClock:
// the daemon's logic and every link fault case without a kernel. The planner runs on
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
    if (strcmp(name, "replan_needed") == 0 && strstr(detail, "why=stuck") != nullptr) ++stuck_replans;
    if (strcmp(name, "replan") == 0 && strstr(detail, "block_added=1") != nullptr) ++replans_with_new_block;
    if (strcmp(name, "status") == 0 && strstr(detail, "state=executing reason=budget") != nullptr) {
      ++executing_cut_short;
    }
  }
  int safe_stops = 0;
  int executing_cut_short = 0;
  int stuck_replans = 0;
  int replans_with_new_block = 0;
};

// A clock whose time is the number of times it was read: a plan's deadline lands on an exact
// budget check, independent of the machine.
struct ReadCountingClock final : Clock {
  mutable uint64_t reads = 0;
  uint64_t now_us() const override { return reads++; }
};

// A planner thread in simulated time: the plan is made at submit() (InlinePlanWorker), its
// result released only once the daemon's ManualClock has moved delay_us further, or never
// while `stuck`. Counts cancels.
struct DelayedPlanWorker final : PlanWorker {
  DelayedPlanWorker(planners::Planner* planner, const Clock* plan_clock, const Clock* daemon_clock)
      : inner(planner, plan_clock), clock(daemon_clock) {}
  bool submit(const planners::PlanRequest& request, uint64_t deadline_us) override {
    if (!inner.submit(request, deadline_us)) return false;
    release_us = clock->now_us() + delay_us;
    return true;
  }
  bool collect(PlanResult* out) override {
    if (stuck || clock->now_us() < release_us) return false;
    return inner.collect(out);
  }
  void cancel() override {
    ++cancels;
    inner.cancel();
  }
  bool busy() const override { return inner.busy(); }
  const planners::Planner& planner() const override { return inner.planner(); }

  InlinePlanWorker inner;
  const Clock* clock;
  uint64_t delay_us = 0, release_us = 0;
  bool stuck = false;
  int cancels = 0;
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

// The daemon side: pack, arena, planner, link, worker, core. Rebuilt to simulate a process restart.
struct Daemon {
  Daemon(hal::CanTransport* transport, const Clock* clock, const Clock* plan_clock = nullptr,
         planners::Method method = planners::Method::kGraphOnly) {
    const std::vector<uint8_t>& pack = pack_bytes();
    words.resize((pack.size() + 3) / 4);
    memcpy(words.data(), pack.data(), pack.size());
    const ByteSpan span(reinterpret_cast<const uint8_t*>(words.data()), pack.size());
    size_t bytes = 0;
    EXPECT_EQ(planners::Planner::arena_bytes(span, planners::PlannerConfig(), &bytes), Status::kOk);
    planner_memory.resize(bytes / 8 + 16);
    link_memory.resize(hal::VehicleLink::arena_bytes(hal::VehicleLinkConfig()) / 8 + 1);
    planner_arena = std::make_unique<Arena>(planner_memory.data(), planner_memory.size() * 8);
    link_arena = std::make_unique<Arena>(link_memory.data(), link_memory.size() * 8);
    EXPECT_EQ(planner.configure(span, *planner_arena, planners::PlannerConfig()), Status::kOk);
    EXPECT_EQ(link.configure(transport, hal::VehicleLinkConfig(), link_arena.get()), Status::kOk);
    core_memory.resize(DaemonCore::arena_bytes(planner) / 8 + 1);
    worker = std::make_unique<DelayedPlanWorker>(&planner, plan_clock != nullptr ? plan_clock : clock, clock);
    config.follower.env_step_us = kEnvStep_us;
    config.request.link_k = planner.pack().meta().graph_k;
    // The synthetic pack's denoiser is a constant (x0 = the square's centre), so diffusion
    // plans are not trackable paths; the graph-only method gives the route itself.
    config.request.method = method;
    EXPECT_EQ(configure_core(clock), Status::kOk);
  }
  // (Re)configures the core with `config`, on a fresh arena over the same memory.
  Status configure_core(const Clock* clock) {
    core_arena = std::make_unique<Arena>(core_memory.data(), core_memory.size() * 8);
    return core.configure(&link, &link, worker.get(), clock, config, &events, core_arena.get());
  }
  std::vector<uint32_t> words;
  std::vector<uint64_t> planner_memory, link_memory, core_memory;
  std::unique_ptr<Arena> planner_arena, link_arena, core_arena;
  planners::Planner planner;
  hal::VehicleLink link;
  std::unique_ptr<DelayedPlanWorker> worker;
  DaemonConfig config;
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
  // Frames the daemon sent so far, by kind.
  struct Sent {
    uint32_t setpoints, status, heartbeats;
  };
  Sent sent() const {
    const DaemonStats& st = daemon_->core.stats();
    const uint32_t tx = daemon_->link.stats().tx_frames;
    return {st.setpoints_sent, st.status_sent, tx - st.setpoints_sent - st.status_sent - st.chunks_sent};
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
  run_until([] { return false; }, 200000);  // link up, heartbeats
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

// GIVEN a goal inside the wall east of the open corner (the pack's graph knows no walls) WHEN
// the vehicle presses against the wall THEN its replans are "stuck", each carries the block of
// the route edge it is stuck on to the planner, and the mission ends failed after the
// follower's replans, with no heap in any step.
TEST_F(ClosedLoop, AVehicleStuckAtAWallReplansWithRouteBlocksThenFails) {
  daemon_->config.follower.max_replans = 6;
  ASSERT_EQ(daemon_->configure_core(&clock_), Status::kOk);
  start_mission(5, sim::Vec2{9.5f, 1.0f});  // medium cell (1, 3): wall from x = 6 m
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kFailed; }, 60000000))
      << plan_state_name(daemon_->core.state());
  EXPECT_LT(vehicle_.position().x, 6.0f);
  EXPECT_GE(daemon_->events.stuck_replans, 1);
  EXPECT_GE(daemon_->planner.route_blocks().count(), 1u);
  EXPECT_EQ(static_cast<uint32_t>(daemon_->events.replans_with_new_block),
            daemon_->planner.route_blocks().count());
  EXPECT_LE(daemon_->planner.route_blocks().count(), static_cast<uint32_t>(daemon_->events.stuck_replans));
  EXPECT_EQ(daemon_->core.stats().replans, 6u);
  EXPECT_EQ(daemon_heap_, 0u);
  // The next mission starts without them.
  start_mission(6, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  EXPECT_EQ(daemon_->planner.route_blocks().count(), 0u);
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
  EXPECT_GE(vehicle_.stats().resumes, 2u);
  EXPECT_LE(distance_to_goal(), 1.0f);
}

// GIVEN a plan that takes 2 s WHEN the mission starts THEN, while it runs, the daemon keeps
// its nominal output rates (hold setpoints 50 Hz, PlanStatus and heartbeat 10 Hz) and the
// vehicle holds still; then the plan is flown. (Before the fix: nothing went out during a plan.)
TEST_F(ClosedLoop, OutputsKeepTheirRatesDuringALongPlan) {
  run_until([] { return false; }, 200000);
  daemon_->worker->delay_us = 2000000;
  start_mission(12, kGoal);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kPlanning; }, 100000));
  const Sent before = sent();
  const sim::Vec2 at = vehicle_.position();
  run_until([] { return false; }, 1900000);  // 1.9 s, all of it inside the plan
  EXPECT_EQ(daemon_->core.state(), PlanState::kPlanning);
  const Sent after = sent();
  // 1.9 s at 20 ms / 100 ms periods, one period of phase either way.
  EXPECT_GE(after.setpoints - before.setpoints, 1900u / 20 - 1);
  EXPECT_GE(after.status - before.status, 1900u / 100 - 1);
  EXPECT_GE(after.heartbeats - before.heartbeats, 1900u / 100 - 1);
  EXPECT_EQ(daemon_->core.last_setpoint().vx_mps, 0.0f);  // hold
  EXPECT_TRUE(vehicle_.following());                         // fresh setpoints: no stop on its own
  EXPECT_LT(hypotf(vehicle_.position().x - at.x, vehicle_.position().y - at.y), 0.05f);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  EXPECT_EQ(daemon_heap_, 0u);
}

// GIVEN a plan that takes 3 s WHEN the vehicle goes silent during it THEN the stop comes within
// the bound (state timeout + a loop), not after the plan; the plan's result is dropped; the
// daemon resumes once the vehicle is back. (Before the fix: the 300 ms bound was printed, not enforced.)
TEST_F(ClosedLoop, ASilentVehicleDuringALongPlanIsStoppedWithinTheBound) {
  run_until([] { return false; }, 200000);
  daemon_->worker->delay_us = 3000000;
  start_mission(13, kGoal);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kPlanning; }, 100000));
  run_until([] { return false; }, 500000);
  hal::SimFaults silent;
  silent.silent = true;
  hal::SimBus::set_faults(bus_.b(), silent);
  const uint64_t silent_at = clock_.now_us();
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kSafeStop; }, 1000000));
  EXPECT_LE(clock_.now_us() - silent_at, 100000u + 2 * kLoop_us);
  EXPECT_EQ(daemon_->core.reason(), PlanReason::kStateStale);
  EXPECT_LE(daemon_->core.stats().max_stop_latency_us, daemon_->config.safe_stop_bound_us);
  EXPECT_EQ(daemon_->core.stats().stop_bound_violations, 0u);
  EXPECT_GE(daemon_->worker->cancels, 1);
  daemon_->worker->delay_us = 0;
  hal::SimBus::set_faults(bus_.b(), hal::SimFaults());
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  EXPECT_EQ(daemon_->core.stats().plans_discarded, 1u);
  EXPECT_EQ(daemon_->core.stats().resumes, 1u);
}

// GIVEN a planner that does not come back WHEN the deadline + grace pass THEN the plan is
// cancelled and reported (planning / budget) while the vehicle keeps holding.
TEST_F(ClosedLoop, APlanThatOverrunsIsCancelledAndReported) {
  run_until([] { return false; }, 200000);
  daemon_->worker->stuck = true;
  start_mission(14, kGoal);
  const DaemonConfig& c = daemon_->config;
  run_until([] { return false; }, c.plan_deadline_us + c.plan_overrun_grace_us + 4 * kLoop_us);
  EXPECT_EQ(daemon_->core.stats().plan_overruns, 1u);
  EXPECT_EQ(daemon_->worker->cancels, 1);
  EXPECT_EQ(daemon_->core.state(), PlanState::kPlanning);
  EXPECT_EQ(daemon_->core.reason(), PlanReason::kBudget);
  const Sent held = sent();
  run_until([] { return false; }, 1000000);
  EXPECT_GE(sent().setpoints - held.setpoints, 1000u / 20 - 1);  // still holding at the setpoint rate
  EXPECT_EQ(daemon_->core.last_setpoint().vx_mps, 0.0f);
  daemon_->worker->stuck = false;  // it comes back after all: judged as usual
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000));
}

// GIVEN a deadline that cuts diffusion short WHEN the mission runs THEN the daemon flies the
// planner's route interpolation, never the partial denoise, and reports executing / budget.
TEST_F(ClosedLoop, ACutShortPlanIsFlownAsTheRouteAndReported) {
  ReadCountingClock plan_clock;
  daemon_.reset();
  daemon_ = std::make_unique<Daemon>(&bus_.a(), &clock_, &plan_clock, planners::Method::kXDiffuser);
  // Budget checks of a whole plan from the start (graph search + DDIM), counted on the clock.
  planners::PlanRequest probe = daemon_->config.request;
  probe.start[0] = kStart.x;
  probe.start[1] = kStart.y;
  probe.goal[0] = kGoal.x;
  probe.goal[1] = kGoal.y;
  planners::Plan plan;
  Budget counting;
  counting.clock = &plan_clock;
  ASSERT_EQ(daemon_->planner.plan(probe, counting, &plan), Status::kOk);
  ASSERT_FALSE(plan.cut_short);
  daemon_->config.plan_deadline_us = plan_clock.reads - 3;  // three DDIM steps short
  ASSERT_EQ(daemon_->configure_core(&clock_), Status::kOk);
  run_until([] { return false; }, 200000);
  plan_clock.reads = 0;
  start_mission(15, kGoal);
  ASSERT_TRUE(run_until([&] { return reached(); }, 20000000)) << plan_state_name(daemon_->core.state());
  EXPECT_GE(daemon_->core.stats().plans_cut_short, 1u);
  EXPECT_GE(daemon_->events.executing_cut_short, 1);
  EXPECT_LE(distance_to_goal(), 1.0f);
}

// (Before the fix: xdiffuserd accepted --candidates 64 with a planner cap of 40; the failure then
// showed as reason budget.) The core refuses such a request at configure.
TEST_F(ClosedLoop, ARequestAboveThePlannersCapIsRefusedAtConfigure) {
  DaemonConfig config = daemon_->config;
  config.request.candidates = planners::PlannerConfig().max_candidates + 1;
  DaemonCore core;
  std::vector<uint64_t> memory(DaemonCore::arena_bytes(daemon_->planner) / 8 + 1);
  Arena arena(memory.data(), memory.size() * 8);
  EXPECT_EQ(core.configure(&daemon_->link, &daemon_->link, daemon_->worker.get(), &clock_, config, nullptr, &arena),
            Status::kInvalidArgument);
  config.request.candidates = planners::PlannerConfig().max_candidates;
  EXPECT_EQ(core.configure(&daemon_->link, &daemon_->link, daemon_->worker.get(), &clock_, config, nullptr, &arena),
            Status::kOk);
}

}  // namespace
}  // namespace xd::targets
