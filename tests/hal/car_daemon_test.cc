// DaemonCore (xdiffuserd with a car pack) <-> CarSimCore (xd_vehicle_sim --world car) in closed
// loop on the in-process SimBus, with a ManualClock: the car pack drives a short problem in the
// large maze over CarState / CarSetpoint frames, every daemon step heap-counted (the inline
// worker runs the plans inside the step). Then the safety rule on a car: a stale state stops it
// with speed 0 and the steering held, and the car brakes by itself when the planner goes quiet.
#include <gtest/gtest.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "car_sim_core.h"
#include "daemon_core.h"
#include "xd/hal/sim_bus.h"
#include "xd/host/file_reader.h"
#include "xd/sim/maze_layout.h"

namespace xd::targets {
namespace {

using hal::can::MissionCommandCode;
using hal::can::PlanReason;
using hal::can::PlanState;

constexpr uint64_t kLoop_us = 5000;
constexpr uint8_t kMission = 3;
const char* const kPack = XD_PACK_DIR "/car/carmaze-large-stitch.xdp";
// One corridor of the large maze (y = 8 m, cells x = 0 .. 20 m free), the car at rest facing
// its goal three cells ahead: short and easy, so it holds for any reasonable car pack.
const sim::CarState kStart{4.0f, 8.0f, 0.0f, 0.0f};
constexpr float kGoalX = 16.0f, kGoalY = 8.0f;

struct Recorder final : EventSink {
  void on_event(uint64_t now_us, const char* name, const char* detail) override {
    if (getenv("XD_TEST_VERBOSE") != nullptr) printf("(%.6f) %s %s\n", now_us / 1e6, name, detail);
  }
};

// The daemon side: pack, planner, inline worker, car link, core (as xdiffuserd's run_single).
struct Daemon {
  Daemon(hal::CanTransport* transport, const Clock* clock) {
    std::vector<uint8_t> pack;
    EXPECT_EQ(host::read_whole_file(kPack, host::kMaxPackFileBytes, &pack), "");
    pack_words.resize((pack.size() + 3) / 4);
    memcpy(pack_words.data(), pack.data(), pack.size());
    const ByteSpan span(reinterpret_cast<const uint8_t*>(pack_words.data()), pack.size());
    const planners::PlannerConfig pc;
    size_t bytes = 0;
    EXPECT_EQ(planners::Planner::arena_bytes(span, pc, &bytes), Status::kOk);
    planner_memory.resize(bytes / 8 + 16);
    planner_arena = std::make_unique<Arena>(planner_memory.data(), planner_memory.size() * 8);
    EXPECT_EQ(planner.configure(span, *planner_arena, pc), Status::kOk);
    EXPECT_TRUE(is_car_pack(planner)) << planner.pack().meta().env;
    worker = std::make_unique<InlinePlanWorker>(&planner, clock);

    hal::VehicleLinkConfig lc;
    lc.car = true;
    link_memory.resize(hal::VehicleLink::arena_bytes(lc) / 8 + 1);
    link_arena = std::make_unique<Arena>(link_memory.data(), link_memory.size() * 8);
    EXPECT_EQ(link.configure(transport, lc, link_arena.get()), Status::kOk);

    config.request.link_k = planner.pack().meta().graph_k;
    config.request.seed = 1;
    core_memory.resize(DaemonCore::arena_bytes(planner) / 8 + 1);
    core_arena = std::make_unique<Arena>(core_memory.data(), core_memory.size() * 8);
    EXPECT_EQ(core.configure(&link, &link, worker.get(), clock, config, &events, core_arena.get()),
              Status::kOk);
    EXPECT_TRUE(core.car());
  }
  std::vector<uint32_t> pack_words;
  std::vector<uint64_t> planner_memory, link_memory, core_memory;
  std::unique_ptr<Arena> planner_arena, link_arena, core_arena;
  planners::Planner planner;
  std::unique_ptr<InlinePlanWorker> worker;
  hal::VehicleLink link;
  DaemonConfig config;
  DaemonCore core;
  Recorder events;
};

// The car, the bus and the daemon of one closed-loop run (CarMission's fixture; a test can build
// a second one).
struct Rig {
  void set_up() {
    world_ = std::make_unique<sim::CarWorld>(sim::MazeLayout::get(sim::MazeKind::kLarge));
    ASSERT_EQ(world_->set_state(0, kStart), Status::kOk);
    ASSERT_EQ(car_.configure(&bus_.b(), world_.get(), CarSimConfig(), nullptr, clock_.now_us()), Status::kOk);
    daemon_ = std::make_unique<Daemon>(&bus_.a(), &clock_);
  }
  // The operator's frames enter on the car's side of the bus.
  void command(MissionCommandCode code, float x = 0.0f, float y = 0.0f) {
    hal::can::MissionCommand m;
    m.command = code;
    m.mission_id = kMission;
    m.goal_x_m = x;
    m.goal_y_m = y;
    hal::CanFrame frame;
    ASSERT_EQ(operator_.encode(hal::can::Message(m), &frame), Status::kOk);
    ASSERT_EQ(bus_.b().send(frame, clock_.now_us()), 1);
  }
  void tick() {
    if (!daemon_silent_) {
      test::AllocCounter counter;
      (void)daemon_->core.step();
      daemon_heap_ += counter.allocations();
    }
    (void)car_.poll(clock_.now_us());
    clock_.advance_us(kLoop_us);
  }
  template <class Pred>
  bool run_until(Pred pred, uint64_t max_us) {
    const uint64_t end = clock_.now_us() + max_us;
    while (clock_.now_us() < end) {
      tick();
      if (pred()) return true;
    }
    return false;
  }
  float distance_to_goal() const {
    const sim::CarState s = car_.state();
    return hypotf(s.x_m - kGoalX, s.y_m - kGoalY);
  }
  // Set goal and start, then run until the car is driving on a plan.
  void start_mission() {
    run_until([] { return false; }, 300000);  // link up
    ASSERT_TRUE(daemon_->core.stats().setpoints_sent == 0) << "nothing to hold before a mission";
    command(MissionCommandCode::kSetGoal, kGoalX, kGoalY);
    command(MissionCommandCode::kStart);
    ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kExecuting; }, 1000000));
  }

  ManualClock clock_{1000000};
  hal::SimBus bus_{7};
  std::unique_ptr<sim::CarWorld> world_;
  CarSimCore car_;
  std::unique_ptr<Daemon> daemon_;
  hal::can::Encoder operator_;
  uint64_t daemon_heap_ = 0;
  bool daemon_silent_ = false;
};

class CarMission : public ::testing::Test, protected Rig {
 protected:
  void SetUp() override { set_up(); }
};

// GIVEN the car at rest facing its goal three cells down a corridor WHEN the operator sets the
// goal and starts THEN the daemon plans with the car pack, drives the car with the onboard
// control law over CarSetpoint frames, and reports reached within 1 m of the goal; the car never
// touches a wall and no daemon step allocates.
TEST_F(CarMission, DrivesAShortCorridorProblemToItsGoalWithNoContactAndNoHeap) {
  start_mission();
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kReached; }, 60000000))
      << plan_state_name(daemon_->core.state()) << " at " << car_.state().x_m << ", " << car_.state().y_m;
  const DaemonStats& st = daemon_->core.stats();
  printf(
      "car mission: reached after %u env steps, %.2f m from the goal, plans %u replans %u, contact steps %u, "
      "max speed %.2f m/s, setpoints %u\n",
      car_.stats().env_steps, static_cast<double>(distance_to_goal()), st.plans, st.replans,
      world_->contact_steps(0), static_cast<double>(car_.stats().max_speed_mps), st.setpoints_sent);
  EXPECT_LE(distance_to_goal(), 1.0f);
  EXPECT_EQ(world_->contact_steps(0), 0u);
  EXPECT_EQ(car_.stats().contact_steps, 0u);
  EXPECT_EQ(st.missions_reached, 1u);
  EXPECT_EQ(st.safe_stops, 0u);
  EXPECT_EQ(daemon_heap_, 0u);
  EXPECT_GT(car_.stats().max_speed_mps, 0.3f) << "it drove, not crept";
  EXPECT_EQ(car_.stats().decode.rejected(), 0u);
  EXPECT_EQ(daemon_->link.stats().decode.rejected(), 0u);
  // Reached: the daemon's stop (speed 0, stop flag) brings the car to rest where it is.
  run_until([] { return false; }, 2000000);
  const hal::can::CarSetpoint& stop = daemon_->core.last_car_setpoint();
  EXPECT_EQ(stop.speed_mps, 0.0f);
  EXPECT_EQ(stop.flags, hal::can::kCarSetpointFlagStop);
  EXPECT_LT(fabsf(car_.state().speed_mps), 1e-3f) << "at rest";
  EXPECT_LE(distance_to_goal(), 1.0f);
}

// GIVEN the car driving on a plan WHEN its state frames stop reaching the daemon THEN the daemon
// stops it within the safe-stop bound with a car's stop, speed 0 and the steering held where it
// was; once states flow again it resumes, replans from where the car is and reaches the goal.
TEST_F(CarMission, AStaleStateStopsTheCarWithSpeedZeroAndTheSteeringHeldThenItResumes) {
  start_mission();
  ASSERT_TRUE(run_until([&] { return car_.state().speed_mps > 0.5f; }, 5000000));
  const float steer_before = daemon_->core.last_car_setpoint().steer_rad;
  hal::SimFaults silent;
  silent.silent = true;
  hal::SimBus::set_faults(bus_.b(), silent);
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kSafeStop; }, 1000000));
  EXPECT_EQ(daemon_->core.reason(), PlanReason::kStateStale);
  const DaemonStats& st = daemon_->core.stats();
  EXPECT_EQ(st.stop_bound_violations, 0u);
  EXPECT_LE(st.max_stop_latency_us, daemon_->config.safe_stop_bound_us);
  run_until([] { return false; }, 100000);  // the stop setpoints reach the car
  const hal::can::CarSetpoint& stop = daemon_->core.last_car_setpoint();
  EXPECT_EQ(stop.speed_mps, 0.0f);
  EXPECT_EQ(stop.flags, hal::can::kCarSetpointFlagStop);
  EXPECT_NEAR(stop.steer_rad, steer_before, 0.05f) << "held, not centred";
  ASSERT_TRUE(run_until([&] { return fabsf(car_.state().speed_mps) < 1e-3f; }, 2000000))
      << "the car braked to rest";
  EXPECT_GT(car_.stats().stop_steps, 0u);

  hal::SimBus::set_faults(bus_.b(), hal::SimFaults());
  ASSERT_TRUE(run_until([&] { return daemon_->core.state() == PlanState::kReached; }, 60000000))
      << plan_state_name(daemon_->core.state());
  EXPECT_EQ(daemon_->core.stats().resumes, 1u);
  EXPECT_LE(distance_to_goal(), 1.0f);
  EXPECT_EQ(world_->contact_steps(0), 0u);
  EXPECT_EQ(daemon_heap_, 0u);
}

// GIVEN the car driving WHEN the planner goes quiet (no setpoints) THEN the car's ECU holds by
// itself after its setpoint timeout: speed target 0, steering held, CarState flags holding.
TEST_F(CarMission, TheCarBrakesByItselfWhenSetpointsStop) {
  start_mission();
  ASSERT_TRUE(run_until([&] { return car_.state().speed_mps > 0.5f; }, 5000000));
  const float steer = car_.steer_rad();
  daemon_silent_ = true;
  ASSERT_TRUE(run_until([&] { return !car_.following(); }, 400000)) << "setpoint timeout 250 ms";
  ASSERT_TRUE(run_until([&] { return fabsf(car_.state().speed_mps) < 1e-3f; }, 2000000));
  EXPECT_EQ(car_.steer_rad(), steer);
  EXPECT_EQ(car_.stats().holds, 1u);
  EXPECT_GT(car_.stats().holding_steps, 0u);
  EXPECT_EQ(world_->contact_steps(0), 0u);
  // The daemon's link sees the holding flag in the car's state.
  daemon_silent_ = false;
  tick();
  hal::CarStateSample sample;
  ASSERT_TRUE(daemon_->link.latest_car_state(&sample));
  EXPECT_NE(sample.state.flags & hal::can::kCarFlagHolding, 0);
}

// GIVEN two rigs with the same pack, seed and problem WHEN both drive the mission to its end THEN
// the car's final state (pose, speed and contact count: CarWorld::state_hash) is bit-identical.
TEST(CarMissionRuns, AreDeterministic) {
  uint64_t hashes[2] = {};
  uint32_t steps[2] = {};
  for (int run = 0; run < 2; ++run) {
    Rig rig;
    rig.set_up();
    rig.start_mission();
    ASSERT_TRUE(rig.run_until([&] { return rig.daemon_->core.state() == PlanState::kReached; }, 60000000));
    rig.run_until([] { return false; }, 1000000);
    hashes[run] = rig.world_->state_hash();
    steps[run] = rig.car_.stats().env_steps;
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(steps[0], steps[1]);
}

// A car link takes only the car pair; the planar and drone links refuse car setpoints.
TEST(CarLink, EachLinkKindTakesOnlyItsOwnSetpoints) {
  hal::SimBus bus(3);
  std::vector<uint64_t> memory(64);
  Arena arena(memory.data(), memory.size() * 8);
  hal::VehicleLinkConfig car_config;
  car_config.car = true;
  hal::VehicleLink car, planar;
  ASSERT_EQ(car.configure(&bus.a(), car_config, &arena), Status::kOk);
  EXPECT_EQ(car.state_dim(), 5);
  EXPECT_EQ(car.write_setpoint(hal::can::Setpoint(), 0), Status::kUnsupported);
  EXPECT_EQ(car.write_drone_setpoint(hal::can::DroneSetpoint(), 0), Status::kUnsupported);
  EXPECT_EQ(car.write_car_setpoint(hal::can::CarSetpoint{1.0f, 0.1f, 0}, 0), Status::kOk);
  EXPECT_EQ(car.write_car_setpoint(hal::can::CarSetpoint{9.0f, 0.1f, 0}, 0), Status::kOutOfRange);
  ASSERT_EQ(planar.configure(&bus.b(), hal::VehicleLinkConfig(), &arena), Status::kOk);
  EXPECT_EQ(planar.write_car_setpoint(hal::can::CarSetpoint(), 0), Status::kUnsupported);
  hal::VehicleLinkConfig both = car_config;
  both.drone = true;
  hal::VehicleLink bad;
  EXPECT_EQ(bad.configure(&bus.b(), both, &arena), Status::kInvalidArgument);
}

}  // namespace
}  // namespace xd::targets
