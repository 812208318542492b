// DaemonCore: the logic of xdiffuserd, the onboard planner process, for one vehicle, with no
// I/O of its own. It owns no socket and no thread: the caller hands it a configured VehicleLink
// (SocketCAN on the vehicle, SimBus in tests) for the mission side, a hal::Vehicle for state
// and setpoints (the same link on the vehicle), a PlanWorker that runs the plans (a planner
// thread in xdiffuserd, inline in tests) and a Clock, then calls step() in a loop.
//
// The vehicle's supervisor is a VehicleSession (vehicle_session.h): the mission commands and
// their repeats, the safety rule and its stop bound, the plan follower, the setpoints,
// trajectory chunks and PlanStatus. What DaemonCore adds is the planning, each step (real-time:
// no heap, no exceptions, bounded; it never waits for a plan):
//   - a request goes to the worker under a deadline of plan_deadline_us, from where the vehicle
//     is; until its result is back the vehicle holds and PlanStatus says planning. A stop,
//     abort or new goal cancels the plan in flight and drops its result;
//   - a result not back plan_overrun_grace_us after the deadline is cancelled and reported
//     (PlanStatus planning / budget) while the vehicle keeps holding;
//   - a plan the deadline cut short (Plan::cut_short: the planner's route interpolation) is
//     flown and reported (executing / budget); a plan with no states fails the mission
//     (failed / budget for a timeout, failed / no_path otherwise);
//   - the follower's replans (drift, stuck, exhausted plan) plan again from where it is;
//   - the heartbeat (10 Hz), safe_stop in a safe stop.
//
// A car pack (env "carmaze-...") drives a car: the session's car mode (vehicle_session.h), so the
// vehicle must be a car (CarState in, CarSetpoint out: VehicleLinkConfig::car). The rest is the
// same code: the same commands, safety rule, replanning and status.
//
// Safe-stop bound: a stop is commanded at most state_timeout_us + one loop period after the
// last valid vehicle state arrived, plans or not (they run elsewhere). With the defaults
// (100 ms, 5 ms loop): <= 105 ms. Every stop checks it against safe_stop_bound_us
// (stats().stop_bound_violations). docs/daemon.md.
#pragma once
#include <stdint.h>

#include "core_output.h"
#include "event_sink.h"
#include "plan_worker.h"
#include "vehicle_session.h"
#include "xd/hal/vehicle.h"
#include "xd/hal/vehicle_link.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

// The vehicle's session settings (vehicle_session.h) and the planning's.
struct DaemonConfig : SessionParams {
  uint64_t plan_deadline_us = 200000;      // Budget deadline of each plan (hard: planner.h)
  uint64_t plan_overrun_grace_us = 50000;  // past the deadline: cancel and report
  planners::PlanRequest request;           // method and sampler settings; start/goal set per plan
};

// The session's counters (vehicle_session.h) and the plans'.
struct DaemonStats : SessionCounters {
  uint32_t steps = 0;
  uint32_t plans = 0;
  uint32_t replans = 0;
  uint32_t plans_cut_short = 0;  // flown as the route interpolation (deadline hit)
  uint32_t plan_overruns = 0;    // results not back plan_overrun_grace_us after the deadline
  uint32_t plans_discarded = 0;  // results that came back after a stop or abort
  uint64_t max_plan_us = 0;
};

// True for a configured planner whose pack drives a car (env "carmaze-...").
bool is_car_pack(const planners::Planner& planner);

class DaemonCore {
 public:
  DaemonCore() = default;
  DaemonCore(const DaemonCore&) = delete;
  DaemonCore& operator=(const DaemonCore&) = delete;

  // Arena bytes configure() takes: the copy of the plan being flown.
  static size_t arena_bytes(const planners::Planner& planner);

  // link, vehicle (may be the link itself) and worker must be configured and outlive the core;
  // sink may be null; arena: arena_bytes() of persistent memory. Errors: kInvalidArgument
  // (null, zero periods, follower ranges, a request the worker's planner refuses:
  // Planner::check_request, e.g. candidates above its cap), kNotConfigured (planner),
  // kArenaFull, kArenaSealed.
  Status configure(hal::VehicleLink* link, hal::Vehicle* vehicle, PlanWorker* worker, const Clock* clock,
                   const DaemonConfig& config, EventSink* sink, Arena* arena);

  // One loop iteration (see the header comment). Errors: kNotConfigured; kIoError when the
  // transport failed this step (the core keeps its state and the next step retries).
  Status step();

  hal::can::PlanState state() const { return session_.state(); }
  hal::can::PlanReason reason() const { return session_.reason(); }
  uint8_t mission_id() const { return session_.mission().mission_id; }
  const DaemonStats& stats() const { return stats_; }
  // The last setpoint written (valid once stats().setpoints_sent > 0).
  const hal::can::Setpoint& last_setpoint() const { return session_.last_setpoint(); }
  const hal::can::CarSetpoint& last_car_setpoint() const { return session_.last_car_setpoint(); }
  bool car() const { return car_; }

 private:
  void drop_plan_in_flight();
  void submit_plan(uint64_t now_us);
  void poll_plan(uint64_t now_us);
  void adopt(const PlanResult& result, uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);

  hal::VehicleLink* link_ = nullptr;
  PlanWorker* worker_ = nullptr;
  const Clock* clock_ = nullptr;
  EventSink* sink_ = nullptr;
  DaemonConfig config_;
  DaemonStats stats_;
  VehicleSession session_;  // state, mission, safety rule, plan flown, outputs

  // Planning: the request in flight and whether its result still counts.
  PlanInFlight flight_;
  bool replanning_ = false;
  bool car_ = false;  // a car pack: the session's car mode
};

}  // namespace xd::targets
