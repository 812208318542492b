// VehicleSession, the per-vehicle supervisor that DaemonCore, FleetCore and DroneCore share,
// on the SimBus with no planner: the owner's part of a loop step is played by the test
// (read, commands, safety rule, outputs), endpoint B plays the vehicle and the operator with a
// plain Encoder and decodes what the session sent. Times are simulated (5 ms loop steps, a state
// every 20 ms, a heartbeat every 100 ms), so every latency below is exact.
#include <gtest/gtest.h>
#include <stdio.h>
#include <string.h>

#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "vehicle_session.h"
#include "xd/hal/sim_bus.h"

namespace xd::targets {
namespace {

using hal::can::Message;
using hal::can::MessageKind;
using hal::can::MissionCommandCode;
using hal::can::PlanReason;
using hal::can::PlanState;

constexpr uint64_t kLoop_us = 5000;

// Keeps the last kEvents events in fixed buffers (no heap: the steps are heap-counted).
struct Recorder final : EventSink {
  static constexpr int kEvents = 64;
  void on_event(uint64_t, const char* name, const char* detail) override {
    const int i = total++ % kEvents;
    snprintf(names[i], sizeof(names[i]), "%s", name);
    snprintf(details[i], sizeof(details[i]), "%s", detail);
  }
  int kept() const { return total < kEvents ? total : kEvents; }
  int count(const char* name) const {
    int n = 0;
    for (int i = 0; i < kept(); ++i) n += strcmp(names[i], name) == 0 ? 1 : 0;
    return n;
  }
  bool any_detail_has(const char* text) const {
    for (int i = 0; i < kept(); ++i) {
      if (strstr(details[i], text) != nullptr) return true;
    }
    return false;
  }
  char names[kEvents][32] = {};
  char details[kEvents][256] = {};
  int total = 0;
};

// What the vehicle side decoded from the session's frames.
struct Received {
  int setpoints = 0, drone_setpoints = 0, chunks = 0, statuses = 0;
  hal::can::Setpoint setpoint;
  hal::can::DroneSetpoint drone_setpoint;
  hal::can::PlanStatus status;
};

class Rig {
 public:
  explicit Rig(const SessionConfig& config, bool drone = false, size_t plan_floats = 64) {
    hal::VehicleLinkConfig link_config;
    link_config.drone = drone;
    link_memory_.resize(hal::VehicleLink::arena_bytes(link_config) / 8 + 1);
    session_memory_.resize(VehicleSession::arena_bytes(plan_floats) / 8 + 1);
    link_arena_ = std::make_unique<Arena>(link_memory_.data(), link_memory_.size() * 8);
    session_arena_ = std::make_unique<Arena>(session_memory_.data(), session_memory_.size() * 8);
    EXPECT_EQ(link.configure(&bus_.a(), link_config, link_arena_.get()), Status::kOk);
    EXPECT_EQ(session.configure(&link, &link, config, plan_floats, &counters, &events, session_arena_.get()),
              Status::kOk);
    drone_ = drone;
  }

  void command(MissionCommandCode code, uint8_t mission_id, float gx = 4.5f, float gy = 2.5f) {
    send(Message(hal::can::MissionCommand{code, mission_id, gx, gy}));
  }
  // One loop step of an owner that plans nothing: read, commands, safety, outputs. The vehicle
  // sends its state every 20 ms while `states` and a heartbeat every 100 ms while `alive`.
  SafetyAction step() {
    if (alive && now_us % 100000 == 0) {
      send(Message(hal::can::Heartbeat{hal::can::kNodeVehicle, hal::can::NodeState::kOperational, 0, 0}));
    }
    if (states && now_us % 20000 == 0) {
      if (drone_) {
        hal::can::DroneState d;
        d.x_m = x, d.y_m = y, d.z_m = z;
        send(Message(d));
      } else {
        send(Message(hal::can::VehicleState{x, y, 0.0f, 0.0f}));
      }
    }
    (void)session.read(now_us);
    CommandOutcome outcome;
    while (session.next_command(now_us, &outcome)) last_effect = outcome.effect;
    const SafetyAction action = session.apply_safety(now_us);
    if (!drone_) session.write_outputs(now_us);
    receive();
    now_us += kLoop_us;
    return action;
  }
  // Steps until `action` (true) or max_steps (false).
  bool step_until(SafetyAction action, int max_steps) {
    for (int i = 0; i < max_steps; ++i) {
      if (step() == action) return true;
    }
    return false;
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i) (void)step();
  }
  // A mission under way: states flowing, goal set, started (-> planning).
  void start_mission(uint8_t mission_id) {
    steps(20);
    command(MissionCommandCode::kSetGoal, mission_id);
    command(MissionCommandCode::kStart, mission_id);
    steps(1);
    ASSERT_EQ(session.state(), PlanState::kPlanning);
  }
  void receive() {
    hal::CanFrame frame;
    while (bus_.b().receive(&frame, now_us, 0) == 1) {
      Message m;
      if (decoder_.decode(frame, now_us, &m) != hal::can::DecodeResult::kAccepted) continue;
      if (m.kind == MessageKind::kSetpoint) ++got.setpoints, got.setpoint = m.setpoint;
      if (m.kind == MessageKind::kDroneSetpoint) ++got.drone_setpoints, got.drone_setpoint = m.drone_setpoint;
      if (m.kind == MessageKind::kTrajectoryChunk) ++got.chunks;
      if (m.kind == MessageKind::kPlanStatus) ++got.statuses, got.status = m.status;
    }
  }

  hal::VehicleLink link;
  VehicleSession session;
  SessionCounters counters;
  Recorder events;
  Received got;
  CommandEffect last_effect = CommandEffect::kDuplicate;
  uint64_t now_us = 1'000'000;
  bool alive = true, states = true;
  float x = 1.5f, y = 2.5f, z = 3.0f;

 private:
  void send(const Message& m) {
    hal::CanFrame frame;
    ASSERT_EQ(encoder_.encode(m, &frame), Status::kOk);
    ASSERT_EQ(bus_.b().send(frame, now_us), 1);
  }

  hal::SimBus bus_{11};
  std::vector<uint64_t> link_memory_, session_memory_;
  std::unique_ptr<Arena> link_arena_, session_arena_;
  hal::can::Encoder encoder_;
  hal::can::Decoder decoder_;
  bool drone_ = false;
};

TEST(VehicleSessionConfig, RefusesWhatNoOwnerCouldRun) {
  SessionConfig c;
  EXPECT_TRUE(VehicleSession::valid(c));
  c.status_period_us = 0;
  EXPECT_FALSE(VehicleSession::valid(c));
  c = SessionConfig();
  c.follower.env_step_us = 0;
  EXPECT_FALSE(VehicleSession::valid(c));  // a planar session follows plans
  c.hold_dims = 3;
  EXPECT_TRUE(VehicleSession::valid(c));  // a drone's owner flies its own reference
  c.hold_dims = 4;
  EXPECT_FALSE(VehicleSession::valid(c));

  hal::SimBus bus;
  hal::VehicleLink link;
  std::vector<uint64_t> memory(64);
  Arena arena(memory.data(), memory.size() * 8);
  ASSERT_EQ(link.configure(&bus.a(), hal::VehicleLinkConfig(), &arena), Status::kOk);
  SessionCounters counters;
  VehicleSession session;
  EXPECT_EQ(session.configure(nullptr, &link, SessionConfig(), 0, &counters, nullptr, &arena),
            Status::kInvalidArgument);
  EXPECT_EQ(session.configure(&link, &link, SessionConfig(), 0, nullptr, nullptr, &arena),
            Status::kInvalidArgument);
  EXPECT_EQ(session.configure(&link, &link, c, 0, &counters, nullptr, &arena), Status::kInvalidArgument);
  EXPECT_EQ(session.configure(&link, &link, SessionConfig(), 1u << 20, &counters, nullptr, &arena),
            Status::kArenaFull);
}

// GIVEN an idle vehicle WHEN the operator sends start before a goal, then set_goal, start and
// their retries, set_goal while moving, abort and its retry THEN each lands in the state the
// mission rules give it, and the retries are counted but not acted on.
TEST(VehicleSessionCommands, EachCommandLandsInItsStateAndRetriesAreNotActedOn) {
  Rig rig{SessionConfig()};
  rig.steps(20);
  rig.command(MissionCommandCode::kStart, 7);
  rig.steps(1);
  EXPECT_EQ(rig.last_effect, CommandEffect::kRejected);
  EXPECT_EQ(rig.session.state(), PlanState::kIdle);
  EXPECT_EQ(rig.counters.rejected_commands, 1u);

  rig.command(MissionCommandCode::kSetGoal, 7);
  rig.command(MissionCommandCode::kSetGoal, 7);  // the operator did not see it acknowledged
  rig.steps(1);
  EXPECT_EQ(rig.counters.duplicate_commands, 1u);
  EXPECT_EQ(rig.session.mission().mission_id, 7);
  EXPECT_TRUE(rig.session.mission().have_goal);

  rig.command(MissionCommandCode::kStart, 7);
  rig.command(MissionCommandCode::kStart, 7);
  rig.steps(1);
  EXPECT_EQ(rig.session.state(), PlanState::kPlanning);
  EXPECT_EQ(rig.counters.duplicate_commands, 2u);
  EXPECT_EQ(rig.got.status.state, PlanState::kPlanning);  // PlanStatus went out on the change

  // A new goal while moving: held where it is, idle until its start.
  rig.command(MissionCommandCode::kSetGoal, 8, 3.0f, 3.0f);
  rig.steps(1);
  EXPECT_EQ(rig.session.state(), PlanState::kIdle);
  EXPECT_TRUE(rig.session.holding());
  EXPECT_NEAR(rig.got.setpoint.x_m, 1.5f, 1e-3f);
  EXPECT_EQ(rig.got.setpoint.vx_mps, 0.0f);

  rig.command(MissionCommandCode::kAbort, 8);
  rig.steps(1);
  rig.command(MissionCommandCode::kAbort, 8);  // (queued together, the second would clear the first)
  rig.steps(1);
  EXPECT_EQ(rig.session.state(), PlanState::kSafeStop);
  EXPECT_EQ(rig.session.reason(), PlanReason::kAborted);
  EXPECT_FALSE(rig.session.mission().have_goal);
  EXPECT_EQ(rig.counters.commands, 8u);
  EXPECT_EQ(rig.counters.duplicate_commands, 3u);
  EXPECT_EQ(rig.counters.safe_stops, 0u);  // an abort is not a safe stop of the safety rule
}

// GIVEN a mission under way WHEN the vehicle's states stop (its heartbeat goes on) THEN the
// stop is commanded in the step its state goes stale: safe_stop / state_stale, a hold setpoint
// at the last state with zero velocity sent in that step, the latency within the state timeout
// + one loop period and no bound violation; no heap in any step.
TEST(VehicleSessionSafety, AStaleStateStopsWithinTheBoundAndHoldsTheLastPosition) {
  Rig rig{SessionConfig()};
  rig.start_mission(3);
  const uint64_t last_state_us = (rig.now_us - 1) / 20000 * 20000;  // the newest state's send time
  rig.states = false;
  const int setpoints_before = rig.got.setpoints;
  test::AllocCounter heap;
  ASSERT_TRUE(rig.step_until(SafetyAction::kStopped, 100));
  EXPECT_EQ(heap.allocations(), 0u);
  const uint64_t stop_us = rig.now_us - kLoop_us;
  EXPECT_EQ(rig.session.state(), PlanState::kSafeStop);
  EXPECT_EQ(rig.session.reason(), PlanReason::kStateStale);
  EXPECT_EQ(rig.counters.safe_stops, 1u);
  EXPECT_EQ(rig.counters.max_stop_latency_us, stop_us - last_state_us);
  EXPECT_GT(rig.counters.max_stop_latency_us, 100000u);             // the link's state timeout
  EXPECT_LE(rig.counters.max_stop_latency_us, 100000u + kLoop_us);  // ... + one loop period
  EXPECT_EQ(rig.counters.stop_bound_violations, 0u);
  EXPECT_EQ(rig.events.count("safe_stop"), 1);
  EXPECT_EQ(rig.events.count("stop_bound_exceeded"), 0);
  ASSERT_GT(rig.got.setpoints, setpoints_before);
  EXPECT_NEAR(rig.got.setpoint.x_m, 1.5f, 1e-3f);
  EXPECT_NEAR(rig.got.setpoint.y_m, 2.5f, 1e-3f);
  EXPECT_EQ(rig.got.setpoint.vx_mps, 0.0f);
  EXPECT_EQ(rig.got.setpoint.vy_mps, 0.0f);
  EXPECT_EQ(rig.got.status.state, PlanState::kSafeStop);
  EXPECT_EQ(rig.got.status.reason, PlanReason::kStateStale);
  // The hold keeps its setpoint rate while stopped.
  const int at_stop = rig.got.setpoints;
  rig.steps(40);  // 200 ms
  EXPECT_EQ(rig.got.setpoints - at_stop, 10);
}

// GIVEN a bound tighter than the state timeout WHEN the same stop happens THEN it is counted and
// logged as a violation (the bound is checked per stop, not assumed).
TEST(VehicleSessionSafety, AStopLaterThanTheBoundIsCountedAndLogged) {
  SessionConfig config;
  config.safe_stop_bound_us = 50000;
  Rig rig{config};
  rig.start_mission(3);
  rig.states = false;
  ASSERT_TRUE(rig.step_until(SafetyAction::kStopped, 100));
  EXPECT_EQ(rig.counters.stop_bound_violations, 1u);
  EXPECT_EQ(rig.events.count("stop_bound_exceeded"), 1);
}

// GIVEN a safe stop for a stale state WHEN the states come back THEN the mission resumes
// (-> planning) once the link has been ok for resume_after_us, not a step earlier.
TEST(VehicleSessionSafety, ResumesAfterTheLinkWasOkForResumeAfter) {
  Rig rig{SessionConfig()};
  rig.start_mission(3);
  rig.states = false;
  ASSERT_TRUE(rig.step_until(SafetyAction::kStopped, 100));
  rig.states = true;
  uint64_t ok_since_us = 0;
  for (int i = 0; i < 200 && ok_since_us == 0; ++i) {
    const uint64_t t = rig.now_us;
    ASSERT_EQ(rig.step(), SafetyAction::kNone);
    if (rig.session.health() == hal::LinkHealth::kOk) ok_since_us = t;
  }
  ASSERT_NE(ok_since_us, 0u);
  uint64_t resumed_us = 0;
  for (int i = 0; i < 200 && resumed_us == 0; ++i) {
    const uint64_t t = rig.now_us;
    if (rig.step() == SafetyAction::kResumed) resumed_us = t;
  }
  EXPECT_EQ(resumed_us - ok_since_us, SessionConfig().resume_after_us);
  EXPECT_EQ(rig.session.state(), PlanState::kPlanning);
  EXPECT_EQ(rig.counters.resumes, 1u);
  EXPECT_EQ(rig.events.count("resume"), 1);
}

// GIVEN an aborted mission (no goal left) or an idle vehicle WHEN the link is ok or fails THEN
// nothing resumes and nothing stops: the rule acts on moving vehicles and on missions with a goal.
TEST(VehicleSessionSafety, AnAbortNeverResumesAndAnIdleVehicleIsNotStopped) {
  Rig rig{SessionConfig()};
  rig.start_mission(3);
  rig.command(MissionCommandCode::kAbort, 3);
  rig.steps(1);
  ASSERT_EQ(rig.session.reason(), PlanReason::kAborted);
  EXPECT_FALSE(rig.step_until(SafetyAction::kResumed, 200));  // 1 s of a good link
  EXPECT_EQ(rig.session.state(), PlanState::kSafeStop);

  Rig idle{SessionConfig()};
  idle.steps(20);
  idle.states = idle.alive = false;
  EXPECT_FALSE(idle.step_until(SafetyAction::kStopped, 200));
  EXPECT_EQ(idle.session.health(), hal::LinkHealth::kLost);
  EXPECT_EQ(idle.counters.safe_stops, 0u);
}

// GIVEN no state ever heard WHEN a mission starts THEN it stops at once for the lost link, and
// holds nothing: there is no position to hold (the vehicle stops on its own on stale setpoints).
TEST(VehicleSessionSafety, WithoutAnyStateTheStopSendsNoMadeUpPosition) {
  Rig rig{SessionConfig()};
  rig.states = rig.alive = false;
  rig.command(MissionCommandCode::kSetGoal, 5);
  rig.command(MissionCommandCode::kStart, 5);
  EXPECT_EQ(rig.step(), SafetyAction::kStopped);
  EXPECT_EQ(rig.session.reason(), PlanReason::kLinkLost);
  EXPECT_FALSE(rig.session.holding());
  EXPECT_EQ(rig.counters.max_stop_latency_us, 0u);  // no state: no latency to measure
  rig.steps(20);
  EXPECT_EQ(rig.got.setpoints, 0);
}

planners::Plan straight_plan(std::vector<float>* states, uint32_t steps) {
  states->clear();
  for (uint32_t i = 0; i < steps; ++i) {
    states->push_back(1.5f + 3.0f * static_cast<float>(i) / static_cast<float>(steps - 1));
    states->push_back(2.5f);
  }
  planners::Plan plan;
  plan.outcome = planners::PlanOutcome::kExact;
  plan.steps = steps;
  plan.state_dim = 2;
  plan.states = Span<const float>(states->data(), states->size());
  return plan;
}

// GIVEN a planning vehicle WHEN the owner adopts a plan THEN the session flies a copy (setpoints
// from the follower, the plan's chunks), refuses plans of the wrong shape without a change, and
// holds at the goal once the follower says reached.
TEST(VehicleSessionPlans, FliesACopyRefusesBadShapesAndHoldsWhenReached) {
  Rig rig{SessionConfig(), false, 64};
  rig.start_mission(4);
  std::vector<float> states;
  planners::Plan plan = straight_plan(&states, 40);  // 80 floats: above the session's 64
  EXPECT_FALSE(rig.session.fly(plan, PlanReason::kNone, rig.now_us));
  plan = straight_plan(&states, 1);
  EXPECT_FALSE(rig.session.fly(plan, PlanReason::kNone, rig.now_us));
  plan = straight_plan(&states, 20);
  plan.states = Span<const float>(states.data(), 39);  // not steps x state_dim
  EXPECT_FALSE(rig.session.fly(plan, PlanReason::kNone, rig.now_us));
  EXPECT_EQ(rig.session.state(), PlanState::kPlanning);

  plan = straight_plan(&states, 20);
  ASSERT_TRUE(rig.session.fly(plan, PlanReason::kBudget, rig.now_us));
  states.assign(states.size(), -9.0f);  // the planner's buffer is reused: the session flies its copy
  EXPECT_EQ(rig.session.state(), PlanState::kExecuting);
  EXPECT_EQ(rig.session.reason(), PlanReason::kBudget);
  EXPECT_FALSE(rig.session.holding());
  rig.steps(1);
  EXPECT_EQ(rig.got.chunks, 2);  // 20 states, 14 a chunk
  EXPECT_GT(rig.got.setpoint.x_m, 1.5f);
  EXPECT_GT(rig.got.setpoint.vx_mps, 0.0f);
  EXPECT_EQ(rig.session.track(rig.now_us), planners::FollowDecision::kFollow);

  rig.x = 4.4f;  // at the goal (4.5, 2.5)
  rig.steps(5);
  EXPECT_EQ(rig.session.track(rig.now_us), planners::FollowDecision::kReached);
  EXPECT_EQ(rig.session.state(), PlanState::kReached);
  EXPECT_EQ(rig.counters.missions_reached, 1u);
  rig.steps(1);
  EXPECT_TRUE(rig.session.holding());
  EXPECT_NEAR(rig.got.setpoint.x_m, 4.4f, 1e-3f);
  EXPECT_EQ(rig.got.setpoint.vx_mps, 0.0f);
  EXPECT_EQ(rig.got.status.progress_pct, 100);

  rig.session.fail_plan(PlanReason::kNoPath, rig.now_us);
  EXPECT_EQ(rig.session.state(), PlanState::kFailed);
  EXPECT_EQ(rig.counters.plan_failures, 1u);
}

// GIVEN a fleet's session (vehicle_label 2) THEN every event it logs names its vehicle.
TEST(VehicleSessionEvents, AFleetSessionNamesItsVehicleInEveryEvent) {
  SessionConfig config;
  config.vehicle_label = 2;
  Rig rig{config};
  rig.start_mission(1);
  rig.states = false;
  ASSERT_TRUE(rig.step_until(SafetyAction::kStopped, 100));
  ASSERT_GE(rig.events.kept(), 5);
  for (int i = 0; i < rig.events.kept(); ++i) {
    EXPECT_EQ(strncmp(rig.events.details[i], "vehicle=2 ", 10), 0) << rig.events.details[i];
  }
}

// GIVEN a drone session (3-D hold, a preloaded mission) WHEN the operator sends set_goal, then
// start, and the drone's states stop THEN set_goal is rejected, start flies the preloaded
// mission, and the safe stop holds x, y and z, sent by the owner as a DroneSetpoint.
TEST(VehicleSessionDrone, RejectsGoalsFliesItsMissionAndHoldsInThreeD) {
  SessionConfig config;
  config.hold_dims = 3;
  config.accepts_goals = false;
  Rig rig{config, true, 0};
  rig.session.preload_mission(6);
  rig.steps(20);
  rig.command(MissionCommandCode::kSetGoal, 6, 1.0f, 1.0f);
  rig.steps(1);
  EXPECT_EQ(rig.last_effect, CommandEffect::kRejected);
  EXPECT_EQ(rig.session.mission().goal[0], 0.0f);  // the preloaded mission is untouched
  rig.command(MissionCommandCode::kStart, 6);
  rig.steps(1);
  ASSERT_EQ(rig.session.state(), PlanState::kPlanning);
  EXPECT_EQ(rig.session.setpoint_due(rig.now_us, false), SetpointDue::kNone);  // nothing to hold yet

  rig.states = false;
  ASSERT_TRUE(rig.step_until(SafetyAction::kStopped, 100));
  EXPECT_EQ(rig.session.reason(), PlanReason::kStateStale);
  ASSERT_EQ(rig.session.setpoint_due(rig.now_us, true), SetpointDue::kHold);
  const float* hold = rig.session.hold_position();
  hal::can::DroneSetpoint sp;
  sp.x_m = hold[0], sp.y_m = hold[1], sp.z_m = hold[2];
  rig.session.send_drone_setpoint(sp, rig.now_us);
  rig.receive();
  ASSERT_EQ(rig.got.drone_setpoints, 1);
  EXPECT_NEAR(rig.got.drone_setpoint.z_m, 3.0f, 1e-3f);
  EXPECT_EQ(rig.session.setpoint_due(rig.now_us, true), SetpointDue::kNone);  // sent: next period
  EXPECT_EQ(rig.session.setpoint_due(rig.now_us + 20000, true), SetpointDue::kHold);
  EXPECT_TRUE(rig.events.any_detail_has("hold_z=3.000"));
}

}  // namespace
}  // namespace xd::targets
