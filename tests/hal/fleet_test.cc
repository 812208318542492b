// FleetCore (xdiffuserd --vehicles N) <-> VehicleSimCore with two vehicles in one Box2D world,
// in closed loop on in-process SimBus links with a ManualClock: joint pp-xdiffuser plans on the
// shipped PointMaze medium pack, the per-vehicle safe stop, the joint replan on drift, and no
// heap in any fleet step (plans included: the worker is inline). The two missions are OGBench
// medium tasks 1 and 2, cell (1,1) -> (6,6) and (6,1) -> (1,6): their paths cross.
#include <gtest/gtest.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <memory>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "fleet_core.h"
#include "vehicle_sim_core.h"
#include "xd/host/file_reader.h"
#include "xd/hal/sim_bus.h"
#include "xd/rtcore/hash.h"

namespace xd::targets {
namespace {

using hal::can::MissionCommandCode;
using hal::can::PlanReason;
using hal::can::PlanState;

constexpr uint64_t kLoop_us = 5000;
constexpr uint64_t kEnvStep_us = 20000;  // 5x real time, as in the HIL runs
constexpr uint32_t kVehicles = 2;
// Cell (i, j) centre: x = 4 j - 4, y = 4 i - 4 (docs/maze-world.md).
const sim::Vec2 kStarts[kVehicles] = {{0.0f, 0.0f}, {0.0f, 20.0f}};
const sim::Vec2 kGoals[kVehicles] = {{20.0f, 20.0f}, {20.0f, 0.0f}};

struct Recorder final : EventSink {
  void on_event(uint64_t now_us, const char* name, const char* detail) override {
    if (getenv("XD_TEST_VERBOSE") != nullptr) printf("(%.6f) %s %s\n", now_us / 1e6, name, detail);
    if (strcmp(name, "joint_plan") == 0 || strcmp(name, "joint_replan") == 0) {
      ++joint_plans;
      if (strstr(detail, "parked=0") == nullptr) ++plans_with_parked;
    }
  }
  int joint_plans = 0;
  int plans_with_parked = 0;
};

// The vehicle side of N point-to-point SimBus links as one transport (the simulator sees one
// bus, as on a real one): a frame goes out on the link of its vehicle (heartbeats: of the
// vehicle whose node sent it), and receive() drains the links in turn.
struct FleetSideTransport final : hal::CanTransport {
  Status set_filters(Span<const hal::CanFilter> filters) override {
    for (hal::SimBus* bus : buses) XD_RETURN_IF_ERROR(bus->b().set_filters(filters));
    return Status::kOk;
  }
  int send(const hal::CanFrame& frame, uint64_t now_us) override {
    uint32_t v = frame.id & 0x7u;
    if (frame.id > hal::can::kIdHeartbeatBase) {
      const uint32_t node = frame.id - hal::can::kIdHeartbeatBase;
      v = node == hal::can::kNodeVehicle ? 0 : node - 3;
    }
    return v < buses.size() ? buses[v]->b().send(frame, now_us) : 0;
  }
  int receive(hal::CanFrame* frame, uint64_t now_us, uint64_t timeout_us) override {
    for (size_t n = 0; n < buses.size(); ++n) {
      next = (next + 1) % buses.size();
      const int rc = buses[next]->b().receive(frame, now_us, timeout_us);
      if (rc != 0) return rc;
    }
    return 0;
  }
  std::vector<hal::SimBus*> buses;
  size_t next = 0;
};

const std::vector<uint8_t>& medium_pack() {
  static std::vector<uint8_t>* bytes = [] {
    auto* b = new std::vector<uint8_t>();
    EXPECT_EQ(host::read_whole_file(std::string(XD_PACK_DIR) + "/pointmaze-medium-stitch.xdp",
                                    host::kMaxPackFileBytes, b),
              "");
    return b;
  }();
  return *bytes;
}

// Everything of one closed loop: planner, links, fleet core, the two-vehicle world.
struct FleetRig {
  void build() {
    const std::vector<uint8_t>& pack = medium_pack();
    ASSERT_FALSE(pack.empty());
    words_.resize((pack.size() + 3) / 4);
    memcpy(words_.data(), pack.data(), pack.size());
    const ByteSpan span(reinterpret_cast<const uint8_t*>(words_.data()), pack.size());
    planners::MultiAgentConfig mc;
    mc.prioritized.max_agents = kVehicles;
    size_t bytes = 0;
    ASSERT_EQ(planners::MultiAgentPlanner::arena_bytes(span, mc, &bytes), Status::kOk);
    planner_memory_.resize(bytes / 8 + 16);
    planner_arena_ = std::make_unique<Arena>(planner_memory_.data(), planner_memory_.size() * 8);
    ASSERT_EQ(planner_.configure(span, *planner_arena_, mc, &clock_), Status::kOk);
    worker_ = std::make_unique<InlineFleetWorker>(&planner_, &clock_);

    link_memory_.resize(kVehicles * (hal::VehicleLink::arena_bytes(hal::VehicleLinkConfig()) / 8 + 2));
    link_arena_ = std::make_unique<Arena>(link_memory_.data(), link_memory_.size() * 8);
    for (uint32_t v = 0; v < kVehicles; ++v) {
      buses_.push_back(std::make_unique<hal::SimBus>(11 + v));
      side_.buses.push_back(buses_.back().get());
      hal::VehicleLinkConfig lc;
      lc.vehicle = static_cast<uint8_t>(v);
      lc.vehicle_node_id = hal::can::vehicle_node_id(static_cast<uint8_t>(v));
      ASSERT_EQ(links_[v].configure(&buses_[v]->a(), lc, link_arena_.get()), Status::kOk);
      link_ptrs_[v] = &links_[v];
    }
    const planners::PackMeta& meta = planner_.pack().meta();
    config_.vehicles = kVehicles;
    config_.follower.env_step_us = kEnvStep_us;
    config_.request.single.link_k = meta.graph_k;
    config_.request.search.link_k = meta.graph_k;
    config_.request.search.link_max_cost = meta.graph_alpha;
    config_.request.search.delta_m = 2.0f;
    core_memory_.resize(FleetCore::arena_bytes(planner_, kVehicles) / 8 + 1);
    core_arena_ = std::make_unique<Arena>(core_memory_.data(), core_memory_.size() * 8);
    ASSERT_EQ(
        core_.configure(link_ptrs_, kVehicles, worker_.get(), &clock_, config_, &events_, core_arena_.get()),
        Status::kOk);

    sim::MazeWorldDef def;
    def.agent_count = kVehicles;
    world_ = std::make_unique<sim::MazeWorld>(sim::MazeLayout::get(sim::MazeKind::kMedium), def);
    for (uint32_t v = 0; v < kVehicles; ++v)
      ASSERT_EQ(world_->set_position(static_cast<int>(v), kStarts[v]), Status::kOk);
    VehicleSimConfig vc;
    vc.env_step_us = kEnvStep_us;
    vc.vehicles = kVehicles;
    ASSERT_EQ(vehicles_.configure(&side_, world_.get(), vc, nullptr, clock_.now_us()), Status::kOk);
    run_for(300000);  // links come up
  }

  void command(uint32_t v, MissionCommandCode code, uint8_t mission, sim::Vec2 goal = {0.0f, 0.0f}) {
    hal::can::MissionCommand m;
    m.command = code;
    m.mission_id = mission;
    m.goal_x_m = goal.x;
    m.goal_y_m = goal.y;
    hal::can::Message msg(m);
    msg.vehicle = static_cast<uint8_t>(v);
    hal::CanFrame frame;
    ASSERT_EQ(operator_.encode(msg, &frame), Status::kOk);
    ASSERT_EQ(buses_[v]->b().send(frame, clock_.now_us()), 1);
  }
  void start_missions() {
    for (uint32_t v = 0; v < kVehicles; ++v) {
      command(v, MissionCommandCode::kSetGoal, static_cast<uint8_t>(10 + v), kGoals[v]);
      command(v, MissionCommandCode::kStart, static_cast<uint8_t>(10 + v));
    }
  }
  void tick() {
    {
      test::AllocCounter counter;
      (void)core_.step();
      heap_ += counter.allocations();
    }
    (void)vehicles_.poll(clock_.now_us());
    clock_.advance_us(kLoop_us);
    if (vehicles_.stats().env_steps != traced_steps_) {
      traced_steps_ = vehicles_.stats().env_steps;
      for (uint32_t v = 0; v < kVehicles; ++v) traces_[v].push_back(vehicles_.position(v));
    }
  }
  // The closest the two executed paths come in space, whenever each was there: below delta,
  // the paths cross and only their timing keeps the vehicles apart.
  float swept_closest_m() const {
    float best = 1e9f;
    for (const sim::Vec2& a : traces_[0]) {
      for (const sim::Vec2& b : traces_[1]) best = fminf(best, hypotf(a.x - b.x, a.y - b.y));
    }
    return best;
  }
  void run_for(uint64_t us) {
    const uint64_t end = clock_.now_us() + us;
    while (clock_.now_us() < end) tick();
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
  bool all_reached() const {
    for (uint32_t v = 0; v < kVehicles; ++v) {
      if (core_.state(v) != PlanState::kReached) return false;
    }
    return true;
  }
  float distance_to_goal(uint32_t v) const {
    const sim::Vec2 p = vehicles_.position(v);
    return hypotf(p.x - kGoals[v].x, p.y - kGoals[v].y);
  }

  ManualClock clock_{1000000};
  std::vector<uint32_t> words_;
  std::vector<uint64_t> planner_memory_, link_memory_, core_memory_;
  std::unique_ptr<Arena> planner_arena_, link_arena_, core_arena_;
  planners::MultiAgentPlanner planner_;
  std::unique_ptr<InlineFleetWorker> worker_;
  std::vector<std::unique_ptr<hal::SimBus>> buses_;
  FleetSideTransport side_;
  hal::VehicleLink links_[kVehicles];
  hal::VehicleLink* link_ptrs_[kVehicles] = {};
  FleetConfig config_;
  FleetCore core_;
  Recorder events_;
  std::unique_ptr<sim::MazeWorld> world_;
  VehicleSimCore vehicles_;
  hal::can::Encoder operator_;
  uint64_t heap_ = 0;
  uint32_t traced_steps_ = 0;
  std::vector<sim::Vec2> traces_[kVehicles];
  // FNV-1a over the bits of every traced position: the run's fingerprint.
  uint64_t trace_hash() const {
    uint64_t h = kFnv1a64Offset;
    for (const std::vector<sim::Vec2>& t : traces_) h = fnv1a64(t.data(), t.size() * sizeof(sim::Vec2), h);
    return h;
  }
};

class Fleet : public ::testing::Test, protected FleetRig {
 protected:
  void SetUp() override { build(); }
};

TEST_F(Fleet, TwoCrossingVehiclesReachTheirGoalsAndNeverComeWithinDelta) {
  start_missions();
  ASSERT_TRUE(run_until([&] { return all_reached(); }, 60000000))
      << "states " << int(core_.state(0)) << " " << int(core_.state(1));
  for (uint32_t v = 0; v < kVehicles; ++v) EXPECT_LE(distance_to_goal(v), 1.0f) << "vehicle " << v;
  EXPECT_GE(vehicles_.stats().min_separation_m, 1.4f);
  EXPECT_EQ(vehicles_.stats().contact_steps, 0u);
  EXPECT_LT(swept_closest_m(), 1.4f) << "the executed paths cross in space (they are apart only in time)";
  EXPECT_GE(events_.joint_plans, 1);
  EXPECT_EQ(core_.stats().missions_reached, 2u);
  EXPECT_EQ(core_.stats().safe_stops, 0u);
  EXPECT_EQ(core_.stats().plan_failures, 0u);
  EXPECT_EQ(heap_, 0u) << "heap allocations in fleet steps (joint plans included)";
  // Each vehicle heard only its own setpoints and chunks: nothing went to a wrong id.
  EXPECT_GT(links_[1].stats().tx_frames, 100u);
  EXPECT_EQ(vehicles_.stats().decode.rejected(), 0u);
  printf(
      "fleet: reached in %.1f s of vehicle time (%u env steps), %d joint plan(s), min separation %.2f m, "
      "paths' swept closest %.2f m\n",
      (clock_.now_us() - 1300000) / 1e6, vehicles_.stats().env_steps, events_.joint_plans,
      static_cast<double>(vehicles_.stats().min_separation_m), static_cast<double>(swept_closest_m()));
}

TEST_F(Fleet, ASilentVehicleIsStoppedWithinTheBoundAndTheOtherGoesOnAroundIt) {
  start_missions();
  ASSERT_TRUE(run_until(
      [&] { return core_.state(0) == PlanState::kExecuting && core_.state(1) == PlanState::kExecuting; },
      5000000));
  run_for(2000000);  // both under way
  // Vehicle 1's transmitter dies: no more state or heartbeat from it.
  hal::SimFaults silent;
  silent.silent = true;
  hal::SimBus::set_faults(buses_[1]->b(), silent);
  const uint64_t silent_at = clock_.now_us();
  ASSERT_TRUE(run_until([&] { return core_.state(1) == PlanState::kSafeStop; }, 1000000));
  const uint64_t stop_after = clock_.now_us() - silent_at;
  // Its last state came at most one env step before the silence; the bound is state timeout +
  // one loop after that state. Measured from the silence: <= timeout + one env step + one loop.
  EXPECT_LE(stop_after, 100000 + kEnvStep_us + kLoop_us);
  EXPECT_EQ(core_.reason(1), PlanReason::kStateStale);
  EXPECT_EQ(core_.stats().stop_bound_violations, 0u);
  EXPECT_EQ(core_.last_setpoint(1).vx_mps, 0.0f);
  EXPECT_EQ(core_.last_setpoint(1).vy_mps, 0.0f);
  // The other is replanned around it (parked where it was last seen) and reaches its goal.
  ASSERT_TRUE(run_until([&] { return core_.state(0) == PlanState::kReached; }, 60000000));
  EXPECT_LE(distance_to_goal(0), 1.0f);
  EXPECT_GE(events_.plans_with_parked, 1);
  EXPECT_GE(core_.stats().parked_agents, 1u);
  EXPECT_EQ(core_.state(1), PlanState::kSafeStop) << "still silent: still stopped";
  EXPECT_GE(vehicles_.stats().min_separation_m, 1.4f);
  EXPECT_EQ(vehicles_.stats().contact_steps, 0u);
  // It comes back: it resumes with a joint plan and reaches its goal too.
  hal::SimBus::set_faults(buses_[1]->b(), hal::SimFaults());
  ASSERT_TRUE(run_until([&] { return core_.state(1) == PlanState::kReached; }, 60000000));
  EXPECT_LE(distance_to_goal(1), 1.0f);
  EXPECT_GE(core_.stats().resumes, 1u);
  EXPECT_GE(vehicles_.stats().min_separation_m, 1.4f);
  EXPECT_EQ(heap_, 0u);
}

TEST_F(Fleet, OneVehicleDriftingReplansBothJointly) {
  start_missions();
  ASSERT_TRUE(run_until(
      [&] { return core_.state(0) == PlanState::kExecuting && core_.state(1) == PlanState::kExecuting; },
      5000000));
  run_for(1000000);
  const int plans_before = events_.joint_plans;
  // Push vehicle 0 1.5 m off its plan (a bump); vehicle 1 is on track.
  const sim::Vec2 p = vehicles_.position(0);
  const sim::Vec2 pushed{p.x + (p.x < 10.0f ? 1.5f : -1.5f), p.y};
  ASSERT_EQ(world_->set_position(0, pushed), Status::kOk);
  bool both_planning = false;
  ASSERT_TRUE(run_until(
      [&] {
        both_planning = both_planning ||
                        (core_.state(0) == PlanState::kPlanning && core_.state(1) == PlanState::kPlanning);
        return events_.joint_plans > plans_before && !core_.plan_in_flight();
      },
      2000000));
  EXPECT_TRUE(both_planning) << "a drift of one replans all vehicles under way";
  EXPECT_GE(core_.replans_of(0), 1u);
  ASSERT_TRUE(run_until([&] { return all_reached(); }, 60000000));
  EXPECT_GE(vehicles_.stats().min_separation_m, 1.4f);
  EXPECT_EQ(vehicles_.stats().contact_steps, 0u);
  EXPECT_EQ(heap_, 0u);
}

TEST(FleetDeterminism, TheSameMissionsGiveTheSameTrajectoriesBitForBit) {
  uint64_t hashes[2] = {};
  uint32_t steps[2] = {};
  for (int run = 0; run < 2; ++run) {
    FleetRig rig;
    rig.build();
    rig.start_missions();
    ASSERT_TRUE(rig.run_until([&] { return rig.all_reached(); }, 60000000));
    rig.run_for(200000);
    hashes[run] = rig.trace_hash();
    steps[run] = rig.vehicles_.stats().env_steps;
  }
  EXPECT_EQ(steps[0], steps[1]);
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_GT(steps[0], 100u);
}

TEST_F(Fleet, ConfigureRefusesAFleetTheSetupCannotServe) {
  FleetCore core;
  std::vector<uint64_t> memory(FleetCore::arena_bytes(planner_, 3) / 8 + 1);
  Arena arena(memory.data(), memory.size() * 8);
  FleetConfig three = config_;
  three.vehicles = 3;
  hal::VehicleLink* links3[3] = {&links_[0], &links_[1], &links_[1]};
  EXPECT_EQ(core.configure(links3, 3, worker_.get(), &clock_, three, nullptr, &arena),
            Status::kInvalidArgument)
      << "above the planner's max_agents (2)";
  hal::VehicleLink* swapped[2] = {&links_[1], &links_[0]};
  EXPECT_EQ(core.configure(swapped, 2, worker_.get(), &clock_, config_, nullptr, &arena),
            Status::kInvalidArgument)
      << "a link serving another vehicle index";
  EXPECT_EQ(core.configure(link_ptrs_, 2, nullptr, &clock_, config_, nullptr, &arena),
            Status::kInvalidArgument);
  EXPECT_EQ(core.step(), Status::kNotConfigured);
}

// The simulator side alone: each vehicle follows only its own setpoints (id offset), publishes
// its own state and heartbeat, and two touching vehicles count as a contact.
TEST(FleetSim, EachVehicleFollowsItsOwnIdsAndContactsAreCounted) {
  hal::SimBus bus(3);
  sim::MazeWorldDef def;
  def.agent_count = 2;
  sim::MazeWorld world(sim::MazeLayout::get(sim::MazeKind::kMedium), def);
  // Two free cells side by side: (1,1) and (1,2), centres (0,0) and (4,0).
  ASSERT_EQ(world.set_position(0, sim::Vec2{0.0f, 0.0f}), Status::kOk);
  ASSERT_EQ(world.set_position(1, sim::Vec2{4.0f, 0.0f}), Status::kOk);
  VehicleSimConfig vc;
  vc.env_step_us = kEnvStep_us;
  vc.vehicles = 3;
  VehicleSimCore sim_core;
  ManualClock clock(1000000);
  EXPECT_EQ(sim_core.configure(&bus.b(), &world, vc, nullptr, clock.now_us()), Status::kInvalidArgument)
      << "more vehicles than the world has agents";
  vc.vehicles = 2;
  ASSERT_EQ(sim_core.configure(&bus.b(), &world, vc, nullptr, clock.now_us()), Status::kOk);
  hal::can::Encoder planner;
  hal::can::Decoder listener;
  uint32_t states[2] = {}, heartbeats_of_node[hal::can::kMaxNodeId + 1] = {};
  // Vehicle 1 is told to drive west toward vehicle 0; vehicle 0 is told to stay.
  for (int tick = 0; tick < 400; ++tick) {
    for (uint8_t v = 0; v < 2; ++v) {
      hal::can::Setpoint sp;
      sp.x_m = v == 0 ? 0.0f : -2.0f;
      hal::can::Message msg(sp);
      msg.vehicle = v;
      hal::CanFrame frame;
      ASSERT_EQ(planner.encode(msg, &frame), Status::kOk);
      ASSERT_EQ(bus.a().send(frame, clock.now_us()), 1);
    }
    (void)sim_core.poll(clock.now_us());
    hal::CanFrame frame;
    while (bus.a().receive(&frame, clock.now_us(), 0) == 1) {
      hal::can::Message m;
      if (listener.decode(frame, clock.now_us(), &m) != hal::can::DecodeResult::kAccepted) continue;
      if (m.kind == hal::can::MessageKind::kVehicleState) ++states[m.vehicle];
      if (m.kind == hal::can::MessageKind::kHeartbeat) ++heartbeats_of_node[m.heartbeat.node_id];
    }
    clock.advance_us(kLoop_us);
  }
  // Vehicle 0 holds at x = 0 against the push (it gives 0.2 m); vehicle 1 drives west into it.
  EXPECT_GT(sim_core.position(0).x, -0.5f) << "vehicle 0 followed its own setpoint, not vehicle 1's";
  EXPECT_LT(sim_core.position(1).x, 2.0f) << "vehicle 1 drove west";
  EXPECT_GT(sim_core.stats().contact_steps, 10u) << "pressed against vehicle 0";
  EXPECT_LE(sim_core.stats().min_separation_m, 1.423f);
  EXPECT_GT(sim_core.stats().min_separation_m, 1.3f) << "Box2D keeps the disks apart";
  EXPECT_GT(states[0], 50u);
  EXPECT_GT(states[1], 50u);
  EXPECT_GT(heartbeats_of_node[hal::can::vehicle_node_id(0)], 10u);
  EXPECT_GT(heartbeats_of_node[hal::can::vehicle_node_id(1)], 10u);
  EXPECT_EQ(listener.stats().rejected(), 0u);
}

}  // namespace
}  // namespace xd::targets
