// PlanFollower: the one tracking and replanning policy. xdiffuserd (DaemonCore), `xdtool eval`
// (tools/eval/closed_loop.cc) and so the HIL scenarios all follow plans with it, with the
// defaults below, so that the evaluation measures what the vehicle runs.
//
// Pure and time-indexed: it reads no clock and does no I/O (the caller passes now_us), owns no
// memory beyond a copy of the Plan struct (whose views must stay valid while it is followed),
// and every call is O(state_dim). No heap, no exceptions.
//
// Plan state i is due env_step_us * i after follow(plan, t0). At now_us, with k = the whole env
// steps elapsed since t0:
//   setpoint   state min(k + 1, last): where the vehicle should head now, with the plan's
//              velocity there (per second of vehicle time, 0.1 s per state, clamped)
//   check      the vehicle's state against the goal (reached within goal_tolerance_m) and
//              against state min(k, last), where it should be by now. Drift beyond
//              replan_distance_m first tries a re-time: if the vehicle is within
//              resync_distance_m of an earlier plan state j, past the previous re-time's, the
//              plan's clock restarts so that j is due now (the vehicle fell behind a plan timed
//              faster than it flies, but is on its path: no new plan needed, O(steps)).
//              Otherwise it replans (kReplanStuck when the vehicle is still within
//              stuck_distance_m of the plan's first state: it could not get away along the
//              plan at all); so it does when the plan ran out exhausted_steps ago. A replan
//              past max_replans in the mission is kGiveUp: the caller decides what that means
//              (the daemon stops and reports failure; the evaluator keeps the last plan, as the
//              OGBench protocol does).
//   next_request  the next plan's request from a state: start there, and the horizon at the
//              pace of the mission's first exact, whole plan (env steps per TDR unit of route),
//              so the rest of the route gets a proportionally shorter horizon (the paper's
//              constant dilation). Until such a plan, the request's own horizon. Its route
//              feedback: kNewMission until the mission's first plan is followed, kBlockedAhead
//              after kReplanStuck (the planner blocks the route edge the vehicle is stuck on,
//              edge_blocks.h), else kNone.
//   car_command   for a car (car_model.h states): the car control law (car_tracker.h) on the
//              state due now, min(k, last). A point vehicle takes setpoint() and runs its own
//              PD; a car cannot follow a position setpoint, so its law runs here, onboard.
// Distances (goal, drift, re-time, stuck) use the first distance_dims dims of the states: all
// of them for the point maze, the position for a car (its goal is a place, any heading).
#pragma once
#include <stdint.h>

#include "xd/planners/car_tracker.h"
#include "xd/planners/xdiffuser_planner.h"

namespace xd::planners {

struct FollowerParams {
  uint64_t env_step_us = 100000;     // time per plan state: 100 ms = the vehicle's real time
  float goal_tolerance_m = 1.0f;     // OGBench point maze: success within 1 m
  float replan_distance_m = 1.0f;    // OGBench point (CompDiffuser's ada_dist)
  uint32_t exhausted_steps = 150;    // plan over this many steps ago, goal not reached: replan
  uint32_t max_replans = 40;         // per mission; the evaluator sets the paper's 10 / 0
  float max_speed_mps = 2.5f;        // setpoint velocity clamp (the CAN protocol's range)
  float resync_distance_m = 0.5f;    // re-time instead of replanning within this of the path; 0: never
  // A drift this close to the plan's first state is kReplanStuck; 0: never. Half the replan
  // distance: a vehicle that made it that far along the plan has not been stopped at its start.
  float stuck_distance_m = 0.5f;
  float block_radius_m = 1.0f;  // PlanRequest::block_radius of a kBlockedAhead request
  uint32_t distance_dims = 0;   // leading dims the distances use; 0: all (a car: 2, its x and y)
  CarTrackerParams car;         // car_command's control law
};

enum class FollowDecision : uint8_t {
  kNoPlan,           // nothing to follow (follow() not called since begin_mission)
  kFollow,           // on the plan: send setpoint()
  kReached,          // within goal_tolerance_m of the goal
  kReplanDrift,      // farther than replan_distance_m from the state due
  kReplanStuck,      // the same, but still within stuck_distance_m of the plan's first state
  kReplanExhausted,  // the plan ran out exhausted_steps ago
  kGiveUp,           // a replan is needed but max_replans were made
};
const char* follow_decision_name(FollowDecision decision);

struct FollowSetpoint {
  uint32_t index = 0;                      // the plan state it comes from
  float position[kMaxStateDim] = {};       // raw state (metres for the point maze)
  float velocity_per_s[kMaxStateDim] = {}; // toward the next state, per second of vehicle time
};

class PlanFollower {
 public:
  explicit PlanFollower(const FollowerParams& params = FollowerParams()) : params_(params) {}

  // A new mission toward goal (dim floats, dim <= kMaxStateDim): forgets the plan, the pace and
  // the replan count.
  void begin_mission(const float* goal, uint32_t dim);
  // Follows `plan` from t0_us (its views must stay valid until the next follow/begin_mission).
  // The mission's first exact, not cut-short plan sets the pace for next_request().
  void follow(const Plan& plan, uint64_t t0_us);
  // Counts one replan against max_replans (call when a replan is requested).
  void count_replan() { ++replans_; }

  FollowDecision check(const float* state, uint64_t now_us);
  // Valid when following a plan (steps >= 1); index 0 and zero velocity otherwise.
  FollowSetpoint setpoint(uint64_t now_us) const;
  // The car's acceleration and steering toward the plan (kCarStateDim floats of car state);
  // braking to a stop when no plan is followed. O(params.car.search_window).
  // Not const: it keeps which gear segment of the plan the car has entered (car_tracker.h).
  CarCommand car_command(const float* car_state, uint64_t now_us);
  // Fills the request's start, goal and horizon for a (re)plan from `state`.
  void next_request(const float* state, PlanRequest* request) const;

  uint32_t due_index(uint64_t now_us) const;
  uint8_t progress_pct(uint64_t now_us) const;
  bool following() const { return plan_.steps > 0; }
  const Plan& plan() const { return plan_; }
  uint32_t replans() const { return replans_; }
  float last_drift_m() const { return drift_m_; }
  // Re-times on the current mission (drift recovered without a plan call).
  uint32_t resyncs() const { return resyncs_; }
  float distance_to_goal(const float* state) const;
  const FollowerParams& params() const { return params_; }

 private:
  uint64_t steps_elapsed(uint64_t now_us) const;
  uint32_t distance_dim(uint32_t dim) const {
    return params_.distance_dims > 0 && params_.distance_dims < dim ? params_.distance_dims : dim;
  }
  bool try_resync(const float* state, uint32_t expected, uint32_t dim, uint64_t now_us);

  FollowerParams params_;
  Plan plan_;
  uint64_t t0_us_ = 0;
  float goal_[kMaxStateDim] = {};
  uint32_t dim_ = 0;
  uint32_t replans_ = 0;
  uint32_t resyncs_ = 0;
  uint32_t last_resync_index_ = 0;   // a re-time must move past this state (no loop on a stuck vehicle)
  float pace_steps_per_tdr_ = 0.0f;  // 0: keep the request's horizon (no route, e.g. cd)
  bool have_pace_ = false;
  float drift_m_ = 0.0f;
  bool new_mission_ = false;  // no plan followed yet in this mission
  bool stuck_ = false;        // the last check was kReplanStuck
  uint32_t car_segment_ = 0;  // first state of the gear segment the car has entered
};

}  // namespace xd::planners
