// VehicleSession: the supervisor of one vehicle, the same for xdiffuserd's single vehicle
// (DaemonCore), each vehicle of a fleet (FleetCore) and a drone (DroneCore: a session with a
// 3-D hold). It holds the vehicle's plan state and reason, its mission, its newest state and
// link health, its hold, its plan and follower, and its output timing; it applies the one
// safety rule. No I/O of its own beyond the link and vehicle it is handed, no heap, no thread,
// no planner: where plans come from (one worker, a joint plan, a tour) is the owner's business.
//
// The owner calls its pieces once per loop step, in this order, and adds its own part after
// each from what the call returns:
//   read()           newest state and link health ("link" event on a change);
//   next_command()   one queued MissionCommand through the mission rules (mission_rules.h):
//                    set_goal (stop if moving, wait for start), start (-> planning), abort
//                    (hold, safe_stop / aborted); repeats are counted, not acted on;
//   apply_safety()   the safety rule, below;
//   fly() / fail_plan()  a plan adopted (copied into the session's arena and followed by
//                    planners::PlanFollower, plan_follower.h) or the mission failed for want of one;
//   track()          the follower's decision on the newest state: reached (hold), give up
//                    (hold, failed / no_path) or a replan (-> planning; the owner plans);
//   write_outputs()  setpoint every setpoint_period_us (the plan's, or the hold), trajectory
//                    chunks of each new plan, PlanStatus every status_period_us and on change.
// A drone session (hold_dims 3) flies no plan of its own: its owner flies a reference and sends
// through setpoint_due() / send_drone_setpoint() and status_due() / write_status().
// A car session (car: CarState in, CarSetpoint out; plans of car states x, y, cos psi, sin psi,
// v) flies its plan with the car's control law run here, onboard: each setpoint is
// PlanFollower::car_command on the newest state (its speed target and steering angle; the car's
// ECU closes the speed loop). The goal it plans to is the goal position facing away from where
// the car was at set_goal, at rest, and distances are positional. Its stop is the same rule with
// a car's stop for a hold: speed 0 with the steering held (CarSetpoint stop flag).
//
// The safety rule: while planning or executing, a link health other than ok (state older than
// the link's state_timeout_us, or the vehicle silent for vehicle_timeout_us) stops the vehicle
// in the same step: a hold setpoint at its last known position with zero velocity, sent now,
// and PlanStatus safe_stop / state_stale or link_lost. The stop's latency (last valid state ->
// stop) is checked against safe_stop_bound_us; a later stop is counted
// (stop_bound_violations) and logged. Once the link has been ok for resume_after_us, a
// safe-stopped mission that still has its goal resumes (-> planning, from where the vehicle is).
//
// Counters go to a SessionCounters the owner hands in (a fleet's sessions share one). Events go
// to the owner's EventSink, each detail prefixed "vehicle=N " when vehicle_label >= 0.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "core_output.h"
#include "event_sink.h"
#include "mission_rules.h"
#include "xd/hal/mission_link.h"
#include "xd/hal/vehicle.h"
#include "xd/hal/vehicle_link.h"
#include "xd/planners/plan_follower.h"
#include "xd/rtcore/arena.h"

namespace xd::targets {

// What every session of a planar core shares (DaemonConfig and FleetConfig extend it).
struct SessionParams {
  uint64_t setpoint_period_us = 20000;   // 50 Hz
  uint64_t status_period_us = 100000;    // 10 Hz (and on every change)
  uint64_t resume_after_us = 200000;     // link ok this long after a safe stop -> resume
  uint64_t safe_stop_bound_us = 110000;  // state timeout + loop period (+ margin): checked per stop
  uint32_t chunks_per_step = 4;          // trajectory chunks sent per write_outputs() (tx queue friendly)
  planners::FollowerParams follower;     // planar sessions: tracking and replanning (env_step_us = pacing)
};

// One session's settings: the shared ones and its role.
struct SessionConfig : SessionParams {
  uint32_t hold_dims = 2;      // 2: planar (x, y); 3: a drone (x, y, z)
  bool car = false;            // a car (hold_dims 2, follower.distance_dims 2): see the header
  bool accepts_goals = true;   // false: set_goal is rejected (a drone flies a preloaded mission)
  int32_t vehicle_label = -1;  // >= 0: event details start "vehicle=N " (a fleet's vehicles)
};

// What sessions count; DaemonStats, FleetStats and DroneDaemonStats extend it.
struct SessionCounters {
  uint32_t commands = 0;
  uint32_t duplicate_commands = 0;  // repeats of an already acted-on command (operator retries)
  uint32_t rejected_commands = 0;   // start without a goal, unknown mission id (a drone: set_goal)
  uint32_t plan_failures = 0;       // missions failed for want of a plan
  uint32_t safe_stops = 0;
  uint32_t resumes = 0;
  uint64_t max_stop_latency_us = 0;    // last valid state -> stop commanded, worst case seen
  uint32_t stop_bound_violations = 0;  // stops later than safe_stop_bound_us
  uint32_t setpoints_sent = 0;
  uint32_t chunks_sent = 0;
  uint32_t status_sent = 0;
  uint32_t tx_failures = 0;  // writes the transport refused (queue full, error)
  uint32_t missions_reached = 0;
};

// A command next_command() applied: what it meant, and whether the vehicle was moving before.
struct CommandOutcome {
  CommandEffect effect = CommandEffect::kDuplicate;
  bool was_moving = false;
};

// What apply_safety() did this step.
enum class SafetyAction : uint8_t {
  kNone,
  kStopped,  // safe stop (the owner drops a plan in flight)
  kResumed,  // -> planning after a good link (the owner plans from where the vehicle is)
};

// Which setpoint is due this step (setpoint_due()).
enum class SetpointDue : uint8_t { kNone, kHold, kFly };

class VehicleSession {
 public:
  VehicleSession() = default;
  VehicleSession(const VehicleSession&) = delete;
  VehicleSession& operator=(const VehicleSession&) = delete;

  // The settings configure() accepts: periods and chunks > 0, hold_dims 2 or 3, and for a
  // planar session a follower with env_step_us > 0 and positive tolerances; a car also needs
  // hold_dims 2, follower.distance_dims 2 and valid car tracker parameters.
  static bool valid(const SessionConfig& config);
  // Arena bytes configure() takes for a plan of up to plan_floats floats.
  static size_t arena_bytes(size_t plan_floats) {
    return plan_floats == 0 ? 0 : sizeof(float) * plan_floats + alignof(float);
  }

  // link (commands in; chunks, PlanStatus out) and vehicle (state and setpoints; may be the link)
  // must be configured and outlive the session, as must counters; sink may be null. plan_floats:
  // the largest plan fly() takes (steps x state_dim; 0 for a drone). Errors: kInvalidArgument
  // (null, !valid(config)), kArenaFull, kArenaSealed.
  Status configure(hal::MissionLink* link, hal::Vehicle* vehicle, const SessionConfig& config,
                   size_t plan_floats, SessionCounters* counters, EventSink* sink, Arena* arena);

  // A mission known before any command (a drone's preloaded one): start with this id flies it.
  void preload_mission(uint8_t mission_id);
  // The tail of every "status" event's detail, after the position (default, planar: "dist_m=D").
  // note(context, out, size) writes it; null restores the default. Must not allocate.
  void set_status_note(void (*note)(const void* context, char* out, size_t size), const void* context);

  // ---- one loop step (all real-time: no heap, O(1) unless noted) ----

  // Reads the link (and the vehicle when it is another object): newest state, link health.
  // Returns the first transport error (kIoError); the session keeps its state.
  Status read(uint64_t now_us);
  // Applies the next queued command; false when none is left.
  bool next_command(uint64_t now_us, CommandOutcome* out);
  // The safety rule (the header comment) on the newest state and health.
  SafetyAction apply_safety(uint64_t now_us);

  // Enters (state, reason): a "status" event and a PlanStatus at the next output. No-op if unchanged.
  void enter(hal::can::PlanState state, hal::can::PlanReason reason, uint64_t now_us);
  // Holds the last known position with zero velocity, sent at the next output (not at the next
  // period). Without any state yet nothing is held: the vehicle stops on its own when setpoints
  // go stale, rather than head for a made-up position. The state is the caller's to set.
  void hold_here();
  // Holds `position` (hold_dims floats), sent at the next output.
  void hold_at(const float* position);
  // Ends a hold: the flown setpoint goes out at the next output.
  void release_hold();

  // Flies `plan` (states steps x state_dim, state_dim >= 2, steps >= 2, within plan_floats) from
  // now_us: a copy in the session's arena (the planner's buffers are not the session's), a new
  // plan id and its chunks, the follower's clock starting now, then (executing, reason). False,
  // nothing changed, when the plan does not have that shape. O(steps x state_dim).
  bool fly(const planners::Plan& plan, hal::can::PlanReason reason, uint64_t now_us);
  // The mission fails for want of a plan: counted, the plan forgotten, (failed, reason).
  void fail_plan(hal::can::PlanReason reason, uint64_t now_us);
  // The follower's decision on the newest state (call while executing with the link ok).
  // kReached: counted, held, reached. kGiveUp: counted, held, failed / no_path. The replans:
  // "replan_needed" event, counted against the follower's max_replans, -> planning (the owner
  // submits the plan). O(state_dim), O(steps) on a re-time.
  planners::FollowDecision track(uint64_t now_us);

  // Planar output: the setpoint when due (follow_setpoint of the plan, or the hold), up to
  // chunks_per_step trajectory chunks, and PlanStatus when due (progress from the follower,
  // distance to the 2-D goal). Transport refusals are counted (tx_failures) and retried.
  void write_outputs(uint64_t now_us);
  // kFly when executing with a state, not holding and `flying` (the owner has a reference);
  // kHold while holding; kNone otherwise or before setpoint_period_us since the last one.
  SetpointDue setpoint_due(uint64_t now_us, bool flying) const;
  // Writes through the vehicle and counts; a refused write is retried at the next setpoint_due().
  void send_drone_setpoint(const hal::can::DroneSetpoint& setpoint, uint64_t now_us);
  bool status_due(uint64_t now_us) const {
    return status_dirty_ || now_us - last_status_us_ >= config_.status_period_us;
  }
  void write_status(uint64_t now_us, uint8_t progress_pct, float distance_to_goal_m);
  // Marks PlanStatus due at the next output.
  void touch_status() { status_dirty_ = true; }

  // Sends an event through the sink, the detail prefixed as configured.
  void emit(uint64_t now_us, const char* name, const char* detail) const;

  // ---- state ----
  hal::can::PlanState state() const { return state_; }
  hal::can::PlanReason reason() const { return reason_; }
  bool moving() const { return targets::moving(state_); }
  const Mission& mission() const { return mission_; }
  hal::LinkHealth health() const { return health_; }
  bool have_state() const { return have_state_; }
  // Link ok with a state in hand: what moving needs.
  bool link_ok() const { return health_ == hal::LinkHealth::kOk && have_state_; }
  // The newest position (hold_dims floats; zeros before the first state).
  const float* position() const { return position_m_; }
  // What a plan starts from: the position, or for a car its whole plan state (x, y, cos psi,
  // sin psi, v).
  const float* plan_start() const { return config_.car ? car_state_ : position_m_; }
  // A drone session's newest state (position and velocity).
  const hal::DroneStateSample& drone_sample() const { return drone_; }
  bool holding() const { return holding_; }
  const float* hold_position() const { return hold_m_; }
  float distance_to_goal_m() const;
  const planners::Plan& plan() const { return plan_; }
  planners::PlanFollower& follower() { return follower_; }
  const planners::PlanFollower& follower() const { return follower_; }
  // The last setpoints written (valid once counters.setpoints_sent > 0).
  const hal::can::Setpoint& last_setpoint() const { return last_setpoint_; }
  const hal::can::DroneSetpoint& last_drone_setpoint() const { return last_drone_setpoint_; }
  const hal::can::CarSetpoint& last_car_setpoint() const { return last_car_setpoint_; }
  // A car session's newest state as received.
  const hal::CarStateSample& car_sample() const { return car_; }

 private:
  void safe_stop(hal::can::PlanReason reason, uint64_t now_us);
  void setpoint_sent(Status written, uint64_t now_us);
  void write_car_setpoint(SetpointDue due, uint64_t now_us);
  size_t prefix(char* out, size_t size) const;

  hal::MissionLink* link_ = nullptr;
  hal::Vehicle* vehicle_ = nullptr;
  SessionCounters* counters_ = nullptr;
  EventSink* sink_ = nullptr;
  SessionConfig config_;
  void (*note_)(const void*, char*, size_t) = nullptr;
  const void* note_context_ = nullptr;

  hal::can::PlanState state_ = hal::can::PlanState::kIdle;
  hal::can::PlanReason reason_ = hal::can::PlanReason::kNone;
  hal::LinkHealth health_ = hal::LinkHealth::kNotConfigured;
  uint64_t health_ok_since_us_ = 0;
  Mission mission_;

  bool have_state_ = false;
  float position_m_[3] = {};
  uint64_t state_stamp_us_ = 0;
  hal::DroneStateSample drone_;
  hal::CarStateSample car_;
  float car_state_[planners::kCarStateDim] = {};  // car_ in the plan layout

  // The plan flown: a copy in the session's arena.
  Span<float> plan_states_;
  planners::Plan plan_;
  planners::PlanFollower follower_;
  uint8_t plan_id_ = 0;
  uint32_t chunks_total_ = 0;
  uint32_t chunks_next_ = 0;

  bool holding_ = false;
  float hold_m_[3] = {};
  hal::can::Setpoint last_setpoint_;
  hal::can::DroneSetpoint last_drone_setpoint_;
  hal::can::CarSetpoint last_car_setpoint_;
  bool setpoint_sent_once_ = false;  // false: the next setpoint goes out now
  uint64_t last_setpoint_us_ = 0;
  bool status_dirty_ = true;
  uint64_t last_status_us_ = 0;
};

}  // namespace xd::targets
