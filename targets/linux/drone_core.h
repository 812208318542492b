// DroneCore: xdiffuserd's drone mode (--mission FILE), the logic that flies an inspection mission,
// with no I/O of its own (DaemonCore, daemon_core.h, is the planar counterpart; they share the
// VehicleSession, vehicle_session.h, and the plan-in-flight bookkeeping). The caller hands it a
// configured MissionLink for the mission side (commands in; PlanStatus and heartbeat out: the CAN
// VehicleLink or the MAVLink MavlinkLink), a
// drone hal::Vehicle (state_dim() 6: latest_drone_state / write_drone_setpoint; the same link on
// the vehicle), a DroneWorker for the tour and the plans (a planner thread in xdiffuserd, inline
// in tests), the planner (for its pack graph), the preloaded mission and a Clock, then calls
// step() in a loop.
//
// The mission (planners/inspection_mission.h) is preloaded under config.mission_id: the
// operator's MissionCommand start with that id flies it from wherever the drone is (set_goal is
// not a drone command: rejected). What happens:
//   1. tour: the onboard covering tour from the graph vertex nearest the drone, on the worker
//      under tour_budget_us, on the pack graph with the mission's viewpoints inserted when it
//      carries some (drone_worker.h; the insertion counts against the same budget); the drone
//      holds (hold setpoints) and PlanStatus says planning;
//   2. schedule: InspectionFlight (planners/inspection_flight.h) turns the tour into timed
//      waypoints with dwells, the same schedule as `xdtool survey`;
//   3. windows: each receding-horizon window is a Planner::plan_along job from the drone's state
//      at mission time t0. The first one is flown from its arrival; each next one is submitted
//      once execute_env_steps of the current one are flown, while the drone keeps flying the
//      current plan, and taken over at the mission time it is due. Mission time runs only while
//      a reference is flown (not while holding for a plan, nor in a safe stop). A window whose
//      plan is not exact flies the tour's waypoints instead (as the survey does); --method graph
//      (follow_tour_only) always does;
//   4. setpoints: every setpoint_period_us, the reference one env step ahead (position) with its
//      step velocities averaged over velocity_window_env_steps (planners/setpoint_velocity.h, the
//      survey's rule), to the drone's own tracker (sim::DroneVehicle on the far side);
//   5. coverage: every new drone state goes to ViewpointCoverage (a POI counts once the drone was
//      within coverage_radius_m of one of its viewpoint vertices); PlanStatus progress_pct is the
//      covered share, distance_to_goal_m the tour length still ahead;
//   6. reached: once mission time passes the tour's end the drone holds at the reference's end
//      and PlanStatus says reached;
//   7. safety: the VehicleSession's rule (vehicle_session.h) with a 3-D hold; a safe stop also
//      drops the job in flight, and the resume replans the current window (or the tour) from
//      where the drone is. Abort stops and forgets.
// Real-time: step() allocates nothing, never waits for a job, and is O(members of the uncovered
// groups + timed waypoints) per state.
#pragma once
#include <stdint.h>

#include "core_output.h"
#include "drone_worker.h"
#include "event_sink.h"
#include "vehicle_session.h"
#include "xd/hal/mission_link.h"
#include "xd/hal/vehicle.h"
#include "xd/hal/vehicle_link.h"
#include "xd/planners/inspection_flight.h"
#include "xd/planners/inspection_mission.h"
#include "xd/planners/part_clearance.h"
#include "xd/planners/setpoint_velocity.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

struct DroneDaemonConfig {
  uint64_t env_step_us = 50000;             // the drone's step (DroneParams::dt_s)
  uint64_t setpoint_period_us = 20000;      // 50 Hz
  uint64_t status_period_us = 100000;       // 10 Hz (and on every change)
  uint64_t tour_budget_us = 1000000;        // the onboard tour's deadline
  uint64_t plan_deadline_us = 1000000;      // each window's plan
  uint64_t plan_overrun_grace_us = 200000;  // a job not back this long after its deadline: cancel, report
  uint64_t resume_after_us = 200000;
  uint64_t safe_stop_bound_us = 110000;
  uint8_t mission_id = 1;               // the preloaded mission's id for MissionCommand start
  bool follow_tour_only = false;        // --method graph: the tour's waypoints, no plans
  float coverage_radius_m = 0.5f;       // of a viewpoint vertex
  float max_setpoint_speed_mps = 5.0f;  // the setpoint's velocity is clamped to this per axis
  uint32_t velocity_window_env_steps = 4;  // <= kMaxVelocityWindowEnvSteps; as `xdtool survey`'s default
  // A window is flown only if its knots to be flown pass within dwell_reach_m of every viewpoint
  // the schedule dwells at in them (InspectionFlight::reaches_dwells, as `xdtool survey`); 0: no check.
  float dwell_reach_m = 0.2f;
  planners::FlightParams flight;        // pace (the pack's), dwell, windows
  planners::PlanRequest request;  // sampler settings of every window (start/goal/segments set per window)
};

// The session's counters (vehicle_session.h) and the mission's.
struct DroneDaemonStats : SessionCounters {
  uint32_t steps = 0;
  uint32_t tours = 0;
  float tour_cost = 0.0f;
  uint64_t tour_us = 0;
  uint32_t viewpoints = 0;         // the mission's viewpoints inserted for the tour flown
  uint32_t viewpoint_links = 0;    // their links into the pack graph
  uint64_t insert_us = 0;          // the insertion's part of tour_us
  uint32_t windows = 0;            // plans collected and flown
  uint32_t windows_not_exact = 0;  // of those, flown as the tour's waypoints
  uint32_t windows_too_close = 0;  // exact, but a knot within the mission's part clearance: the
                                   // tour's waypoints were flown too
  uint32_t windows_missing_dwell = 0;  // exact and clear, but cutting short a viewpoint the
                                       // schedule dwells at: the tour's waypoints were flown too
  uint32_t plans_discarded = 0;    // results that came back after a stop or abort
  uint32_t overruns = 0;
  uint32_t reference_waits = 0;  // steps the reference ran out before the next window (mission time held)
  uint64_t max_plan_us = 0;      // the longest window plan (the tour: tour_us)
  uint32_t pois_covered = 0, pois_total = 0;
  float mission_s = 0.0f;  // mission time flown
};

class DroneCore {
 public:
  DroneCore() = default;
  DroneCore(const DroneCore&) = delete;
  DroneCore& operator=(const DroneCore&) = delete;

  // Arena bytes configure() takes: the flown plan's copy, the schedule (for walks on the pack
  // graph with the mission's viewpoints) and the coverage record.
  static size_t arena_bytes(const planners::Planner& planner, const planners::InspectionMission& mission,
                            const DroneDaemonConfig& config);

  // link, vehicle, worker, planner, clock, mission (its views) outlive the core; sink may be
  // null. A mission with viewpoints needs a worker that inserts them (DronePlanners::mission_graph).
  // Errors: kInvalidArgument (null, zero periods, a vehicle that is not a drone, a planner
  // whose states are not 6-D, a mission for another graph (vertex count or fingerprint),
  // flight params the schedule would refuse, a request the planner refuses), kNotConfigured
  // (planner), kArenaFull, kArenaSealed.
  Status configure(hal::MissionLink* link, hal::Vehicle* vehicle, DroneWorker* worker,
                   const planners::Planner* planner, const planners::InspectionMission* mission,
                   const Clock* clock, const DroneDaemonConfig& config, EventSink* sink, Arena* arena);

  // One loop iteration. Errors: kNotConfigured; kIoError when the transport failed this step.
  Status step();

  hal::can::PlanState state() const { return session_.state(); }
  hal::can::PlanReason reason() const { return session_.reason(); }
  const DroneDaemonStats& stats() const { return stats_; }
  const planners::ViewpointCoverage& coverage() const { return coverage_; }
  const planners::InspectionFlight& flight() const { return flight_; }
  float mission_env_steps() const { return mission_t_; }
  const hal::can::DroneSetpoint& last_setpoint() const { return session_.last_drone_setpoint(); }

 private:
  enum class Phase : uint8_t { kNone, kTour, kWindows };
  enum class Source : uint8_t { kNone, kPlan, kTour };

  void react(const CommandOutcome& command);
  void drop_job_in_flight();
  void submit_tour(uint64_t now_us);
  void submit_window(uint64_t now_us);
  void poll_job(uint64_t now_us);
  void adopt_tour(const DroneJobResult& result, uint64_t now_us);
  void adopt_window(const DroneJobResult& result, uint64_t now_us);
  void fly(uint64_t now_us);
  bool reference(float t, float* xyz) const;  // false: past the end of the plan flown
  // The reference's velocity over the env step from t to t + 1, with t held to the steps the
  // reference has (its first and last step's velocity before and after them).
  void step_velocity(float t, float* v) const;
  void write_outputs(uint64_t now_us);
  void emit(uint64_t now_us, const char* name, const char* detail);
  void here(float* state6) const;
  static void status_note(const void* core, char* out, size_t size);

  hal::MissionLink* link_ = nullptr;
  DroneWorker* worker_ = nullptr;
  const planners::Planner* planner_ = nullptr;
  const planners::InspectionMission* mission_file_ = nullptr;
  const Clock* clock_ = nullptr;
  EventSink* sink_ = nullptr;
  DroneDaemonConfig config_;
  DroneDaemonStats stats_;
  VehicleSession session_;  // state, mission, safety rule, 3-D hold, outputs
  uint64_t observed_stamp_us_ = 0;

  // The mission in flight.
  Phase phase_ = Phase::kNone;
  PlanInFlight job_;
  DroneJob job_out_;         // the job being built (large: kept here, not on the stack)
  DroneJobResult job_in_;    // the result being read
  float start_xyz_[3] = {};  // where the drone was when the tour was asked for
  planners::InspectionFlight flight_;
  planners::ViewpointCoverage coverage_;
  float mission_t_ = 0.0f;  // env steps of reference flown
  uint64_t last_step_us_ = 0;
  float window_t0_ = 0.0f;    // mission time of the flown reference's start
  bool window_last_ = false;  // the flown reference reaches the tour's end
  float pending_t0_ = 0.0f;   // mission time of the window in flight
  bool pending_last_ = false;
  Source source_ = Source::kNone;
  Span<float> plan_xyz_;  // the flown plan's positions, 3 per state
  uint32_t plan_steps_ = 0;
};

}  // namespace xd::targets
