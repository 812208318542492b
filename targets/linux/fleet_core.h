// FleetCore: xdiffuserd --vehicles N (N >= 2), one planner for a fleet on one bus, with no I/O
// of its own (N = 1 runs DaemonCore, daemon_core.h). Each vehicle v has its own VehicleLink
// (vehicle index v: its own MissionCommand / VehicleState / Setpoint / TrajectoryChunk /
// PlanStatus ids, docs/can-protocol.md "Fleets") and its own VehicleSession (vehicle_session.h:
// mission, safety rule and stop bound, follower, outputs). Plans are joint: one
// MultiAgentPlanner::plan (pp-xdiffuser) for every vehicle under way, with the other known
// vehicles as parked obstacles.
//
// What FleetCore adds, each step (real-time: no heap, no exceptions, bounded; it never waits):
//   - joint planning: when a vehicle starts, drifts, runs out of plan, stops (safe stop,
//     abort, new goal), fails or resumes, every vehicle under way (planning or executing, link
//     ok) becomes an agent from where it is, every other vehicle with a known position a parked
//     agent (a safe-stopped one where it was last seen); all agents hold until the plan is
//     back. A trigger while a plan runs cancels it; its result is dropped and the next step
//     plans again. A result not back plan_overrun_grace_us after the deadline is cancelled and
//     reported, the vehicles keep holding;
//   - adoption: every agent's plan starts at the same instant (the plans share one clock, which
//     is what keeps them apart); an agent without a usable plan fails its mission (failed /
//     no_path, or budget for a timeout) and stays held;
//   - one planner heartbeat whose health_flags bit v = vehicle v's link ok.
// Safe-stop bound per vehicle: as DaemonCore's, after that vehicle's last valid state.
#pragma once
#include <stdint.h>

#include "core_output.h"
#include "event_sink.h"
#include "fleet_worker.h"
#include "vehicle_session.h"
#include "xd/hal/vehicle_link.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

// Every vehicle's session settings (vehicle_session.h) and the joint planning's.
struct FleetConfig : SessionParams {
  uint32_t vehicles = 2;               // 1 .. kMaxFleet, <= the worker planner's max_agents
  uint64_t plan_deadline_us = 200000;  // Budget deadline of each joint plan
  uint64_t plan_overrun_grace_us = 50000;
  planners::MultiAgentRequest request;  // method and settings; agents/starts/goals/parked per plan
};

// The sessions' counters (vehicle_session.h, summed over the vehicles) and the joint plans'.
struct FleetStats : SessionCounters {
  uint32_t steps = 0;
  uint32_t plans = 0;    // joint plans collected
  uint32_t replans = 0;  // joint plans after the first of a mission (drift, stop, resume...)
  uint32_t plan_overruns = 0;
  uint32_t plans_discarded = 0;  // results dropped: a trigger came while they ran
  uint64_t max_plan_us = 0;
  uint32_t parked_agents = 0;  // parked obstacles over all joint plans
};

class FleetCore {
 public:
  FleetCore() = default;
  FleetCore(const FleetCore&) = delete;
  FleetCore& operator=(const FleetCore&) = delete;

  // Arena bytes configure() takes: a copy of each vehicle's flown plan.
  static size_t arena_bytes(const planners::MultiAgentPlanner& planner, uint32_t vehicles);

  // links[v]: vehicle v's link (configured with vehicle index v), outliving the core; links[0]
  // also sends the planner heartbeat. sink may be null. Errors: kInvalidArgument (null, zero
  // periods, vehicles out of range or above the planner's agent cap, a link with another
  // vehicle index), kNotConfigured, kArenaFull, kArenaSealed.
  Status configure(hal::VehicleLink* const* links, uint32_t vehicles, FleetPlanWorker* worker,
                   const Clock* clock, const FleetConfig& config, EventSink* sink, Arena* arena);

  // One loop iteration. Errors: kNotConfigured; kIoError when a transport failed this step.
  Status step();

  hal::can::PlanState state(uint32_t v) const { return vehicles_[v].session.state(); }
  hal::can::PlanReason reason(uint32_t v) const { return vehicles_[v].session.reason(); }
  const hal::can::Setpoint& last_setpoint(uint32_t v) const { return vehicles_[v].session.last_setpoint(); }
  uint32_t replans_of(uint32_t v) const { return vehicles_[v].session.follower().replans(); }
  bool plan_in_flight() const { return flight_.active; }
  const FleetStats& stats() const { return stats_; }

 private:
  struct Vehicle {
    VehicleSession session;  // state, mission, safety rule, plan flown, outputs
    bool agent = false;      // planned (not parked) in the joint plan in flight
    uint32_t agent_index = 0;
  };

  void react(const CommandOutcome& command);
  void want_replan();
  void submit_plan(uint64_t now_us);
  void poll_plan(uint64_t now_us);
  void adopt(uint32_t v, const planners::AgentPlan& plan, uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);

  Vehicle vehicles_[kMaxFleet];
  hal::VehicleLink* heartbeat_link_ = nullptr;  // vehicle 0's: the planner's one heartbeat
  uint32_t count_ = 0;
  uint32_t state_dim_ = 2;
  FleetPlanWorker* worker_ = nullptr;
  const Clock* clock_ = nullptr;
  EventSink* sink_ = nullptr;
  FleetConfig config_;
  FleetStats stats_;
  bool replan_wanted_ = false;
  PlanInFlight flight_;
  bool planned_once_ = false;
};

}  // namespace xd::targets
