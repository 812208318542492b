// DaemonCore: the logic of xdiffuserd, the onboard planner process, with no I/O of its own.
// It owns no socket and no thread: the caller hands it a configured VehicleLink (SocketCAN on
// the vehicle, SimBus in tests), a configured Planner and a Clock, then calls step() in a loop.
//
// What one step() does, in order (all real-time: no heap, no exceptions, bounded):
//   1. link.read(): newest vehicle state, queued mission commands, vehicle heartbeat;
//   2. mission commands: set_goal (remember goal + mission id), start (plan and execute),
//      abort (stop, forget the mission). A command repeated by an operator who did not see
//      it acknowledged (same mission id, same goal) is recognised and not acted on twice;
//   3. safety: while planning or executing, a link health other than ok (state older than the
//      link's state_timeout_us, or the vehicle silent for vehicle_timeout_us) commands a stop
//      in the same step: a setpoint at the last known position with zero velocity, and
//      PlanStatus safe_stop with reason state_stale / link_lost. Once the link has been ok for
//      resume_after_us the daemon replans from where the vehicle is and carries on;
//   4. planning: Planner::plan() under a Budget deadline of plan_deadline_us (a hold setpoint
//      goes out first, so the vehicle does not coast while the planner runs);
//   5. tracking: plan state i is due env_step_us * i after the plan was made; the setpoint is
//      the state due now (position) and the plan's velocity there (per 0.1 s of vehicle time).
//      The vehicle applies a = clip(5 (w - s), -1, 1) per env step. Replans when the vehicle
//      is more than replan_distance_m off the state due, or the plan ran out without reaching
//      the goal; the goal counts as reached within goal_tolerance_m (OGBench point: 1 m);
//   6. output: setpoints every setpoint_period_us, trajectory chunks (CAN FD) of each new plan,
//      PlanStatus every status_period_us and on every change, the heartbeat (10 Hz).
//
// Safe-stop bound: a stop is commanded at most state_timeout_us + (one loop period, or the
// plan deadline if a plan() call was running) after the last valid vehicle state arrived.
// With the defaults (100 ms, 10 ms loop, 200 ms plan deadline): <= 310 ms. docs/daemon.md.
#pragma once
#include <stdint.h>

#include "event_sink.h"
#include "xd/hal/vehicle_link.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

struct DaemonConfig {
  uint64_t env_step_us = 100000;        // wall time of one 0.1 s plan step (vehicle pacing)
  uint64_t setpoint_period_us = 20000;  // 50 Hz
  uint64_t status_period_us = 100000;   // 10 Hz (and on every change)
  uint64_t plan_deadline_us = 200000;   // Budget deadline of each plan() call
  uint64_t resume_after_us = 200000;    // link ok this long after a safe stop -> replan, resume
  uint32_t chunks_per_step = 4;         // trajectory chunks sent per step() (tx queue friendly)
  float goal_tolerance_m = 1.0f;
  float replan_distance_m = 1.5f;
  uint32_t exhausted_steps = 30;        // plan ran out this many steps ago, goal not reached
  uint32_t max_replans = 40;            // per mission; then the mission fails (reason no_path)
  planners::PlanRequest request;        // method and sampler settings; start/goal set per plan
};

struct DaemonStats {
  uint32_t steps = 0;
  uint32_t commands = 0;
  uint32_t duplicate_commands = 0;  // repeats of an already acted-on command (operator retries)
  uint32_t rejected_commands = 0;   // start without a goal, unknown mission id
  uint32_t plans = 0;
  uint32_t replans = 0;
  uint32_t plan_failures = 0;
  uint64_t max_plan_us = 0;
  uint32_t safe_stops = 0;
  uint32_t resumes = 0;
  uint64_t max_stop_latency_us = 0;  // last valid state -> stop commanded, worst case seen
  uint32_t setpoints_sent = 0;
  uint32_t chunks_sent = 0;
  uint32_t status_sent = 0;
  uint32_t tx_failures = 0;          // writes the transport refused (queue full, error)
  uint32_t missions_reached = 0;
};

class DaemonCore {
 public:
  DaemonCore() = default;
  DaemonCore(const DaemonCore&) = delete;
  DaemonCore& operator=(const DaemonCore&) = delete;

  // link and planner must be configured and outlive the core; sink may be null.
  // Errors: kInvalidArgument (null, zero periods, env_step_us == 0), kNotConfigured (planner).
  Status configure(hal::VehicleLink* link, planners::Planner* planner, const Clock* clock,
                   const DaemonConfig& config, EventSink* sink);

  // One loop iteration (see the header comment). Errors: kNotConfigured; kIoError when the
  // transport failed this step (the core keeps its state and the next step retries).
  Status step();

  hal::can::PlanState state() const { return state_; }
  hal::can::PlanReason reason() const { return reason_; }
  uint8_t mission_id() const { return mission_id_; }
  const DaemonStats& stats() const { return stats_; }
  // The last setpoint written (valid once stats().setpoints_sent > 0).
  const hal::can::Setpoint& last_setpoint() const { return last_setpoint_; }

 private:
  void handle_command(const hal::can::MissionCommand& command, uint64_t now_us);
  void enter(hal::can::PlanState state, hal::can::PlanReason reason, uint64_t now_us);
  void command_stop(hal::can::PlanReason reason, uint64_t now_us);
  void plan_from_here(uint64_t now_us);
  void track(uint64_t now_us);
  void write_outputs(uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);
  float distance_to_goal() const;
  uint8_t progress_pct(uint64_t now_us) const;
  uint32_t due_index(uint64_t now_us) const;

  hal::VehicleLink* link_ = nullptr;
  planners::Planner* planner_ = nullptr;
  const Clock* clock_ = nullptr;
  EventSink* sink_ = nullptr;
  DaemonConfig config_;
  DaemonStats stats_;

  hal::can::PlanState state_ = hal::can::PlanState::kIdle;
  hal::can::PlanReason reason_ = hal::can::PlanReason::kNone;
  hal::LinkHealth health_ = hal::LinkHealth::kNotConfigured;
  uint64_t health_ok_since_us_ = 0;

  // Mission.
  bool have_goal_ = false;
  uint8_t mission_id_ = 0;
  float goal_[2] = {0.0f, 0.0f};
  uint32_t mission_replans_ = 0;

  // Vehicle.
  bool have_state_ = false;
  hal::VehicleStateSample vehicle_;

  // Plan being executed (views into the planner's arena, valid until the next plan()).
  planners::Plan plan_;
  uint64_t plan_t0_us_ = 0;
  uint32_t first_plan_steps_ = 0;
  uint32_t first_plan_segments_ = 0;
  uint8_t plan_id_ = 0;
  uint32_t chunks_total_ = 0;
  uint32_t chunks_next_ = 0;

  // Outputs.
  bool holding_ = false;  // stream hold setpoints at hold_ (stop)
  float hold_[2] = {0.0f, 0.0f};
  hal::can::Setpoint last_setpoint_;
  bool setpoint_sent_once_ = false;
  uint64_t last_setpoint_us_ = 0;
  bool status_dirty_ = true;
  uint64_t last_status_us_ = 0;
};

const char* plan_state_name(hal::can::PlanState state);
const char* plan_reason_name(hal::can::PlanReason reason);

}  // namespace xd::targets
