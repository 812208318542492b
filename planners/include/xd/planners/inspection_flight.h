// InspectionFlight: the onboard half of an inspection survey (paper, "Inspection planning"),
// between the covering tour (covering_tour.h) and the guided denoiser (Planner::plan_along).
// One implementation for `xdtool survey` (tools/inspect/survey.cc) and the drone mode of
// xdiffuserd (targets/linux/drone_core.h).
//
//   schedule()  the tour's walk (graph vertex ids) as timed waypoints: the drone's start first,
//               then walk vertex i due at lead_in + dwells so far + cumulative_cost[i] x pace
//               (env steps per TDR unit), where lead_in is the straight flight from the start to
//               the root at lead_in_speed_mps. Where the walk first covers a POI (a vertex in a
//               group no earlier vertex was in) the waypoint is repeated dwell_env_steps later,
//               so the drone settles where it looks. Zero-duration repeats are skipped.
//               Velocities are the walk's own finite differences of the timed positions (the
//               vertices' recorded velocities point wherever their data episode flew); the last
//               waypoint is at rest.
//               Speed profile (max_accel_mps2 > 0, the default): the timed positions keep
//               their path but are re-timed into a trajectory the drone can fly, as a CNC or
//               autopilot trajectory generator would: every segment is flown with a trapezoidal
//               speed (accelerate, cruise, brake at max_accel_mps2), no faster than its nominal
//               timing nor max_speed_mps; through a corner the speed is cut so that the velocity
//               turns by at most corner_speed_change_mps in one step; the drone comes to rest at
//               every dwell, at the start and at the end. Without it the reference's velocity
//               jumps at every vertex (up to ~2 m/s at a sharp corner), which a drone limited to
//               3 m/s^2 cannot follow: it overshoots the corner, and near the members that is
//               contact.
//   state_at()  the timed tour at a time (clamped to the tour): along the speed profile, or
//               linearly interpolated without one.
//   window()    one receding-horizon window from time t0 and the drone's state: the drone now
//               at plan time 0, the tour sampled every waypoint_interval_env_steps, and the tour's
//               state at the window's end as the goal (the tour's end for the last window, which
//               lets the planner choose its segment count). Fills the request's start, goal and
//               segments; the caller sets the seed and sampler settings. The caller flies
//               execute_env_steps of each plan (all of the last), then asks for the next window.
//   done()      the tour's end time has passed: no further window.
//
// States are the drone's (p, v) in R^6 (the graph's states must have 6 dimensions).
// Memory: configure() carves everything from the arena (arena_bytes()); the other calls never
// allocate and have no exceptions. Cost: schedule() O(walk x groups x log group size);
// state_at() O(waypoints); window() O(window waypoints x waypoints).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/planners/covering_tour.h"
#include "xd/planners/graph_view.h"
#include "xd/planners/waypoints.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

constexpr uint32_t kFlightStateDim = 6;  // (x, y, z, vx, vy, vz)

struct FlightParams {
  float pace_env_steps_per_tdr = 1.0f;       // > 0: the pack's direct pace
  float env_step_s = 0.05f;                  // > 0: the drone's dt
  float lead_in_speed_mps = 1.0f;            // > 0: start -> root, before the tour's own timing
  uint32_t dwell_env_steps = 20;             // held where the walk first covers a POI (0: none)
  uint32_t window_segments = 3;              // K of each window, >= 1
  uint32_t execute_env_steps = 104;          // flown of each plan before the next window, >= 1
  uint32_t waypoint_interval_env_steps = 8;  // the tour sampled this often for guidance, >= 1
  // Speed profile (see schedule()): 0 max_accel_mps2 keeps the nominal times, linearly
  // interpolated. Otherwise all three must be > 0 and finite.
  float max_accel_mps2 = 1.5f;           // along the path; half the drone's 3 m/s^2 per axis
  float corner_speed_change_mps = 0.4f;  // velocity change allowed at a corner
  float max_speed_mps = 2.0f;            // the data's fastest cruise
};

struct FlightLimits {
  uint32_t max_walk_vertices = 0;  // of the tours scheduled, >= 2
  uint32_t max_groups = 0;         // POIs, >= 1
  uint32_t max_window_segments = 3;
  uint32_t min_waypoint_interval_env_steps = 8;  // the smallest interval window() will be used with
};

struct FlightWindow {
  Span<const Waypoint> waypoints;  // valid until the next window(); plan times from 0
  bool last = false;               // reaches the tour's end (request.segments = 0)
  float end_env_steps = 0.0f;      // tour time of the window's goal
};

class InspectionFlight {
 public:
  static size_t arena_bytes(const FlightLimits& limits);
  // Errors: kInvalidArgument (a zero limit), kArenaFull, kArenaSealed.
  Status configure(const FlightLimits& limits, Arena& arena);

  // graph: the graph the tour was solved on (6-D states); groups: the mission's viewpoint groups
  // on it; tour: a solved tour (walk[0] = root); start_xyz: the drone's position. Errors:
  // kNotConfigured, kInvalidArgument (bad params, a state dimension other than 6, an empty walk
  // or a walk vertex out of range, cumulative costs that are negative, non-finite or decreasing,
  // non-finite start), kCapacityExceeded (walk or groups above the
  // limits). On an error the previous schedule is gone (done() is true).
  Status schedule(const GraphView& graph, const VertexGroups& groups, const TourResult& tour,
                  const float* start_xyz, const FlightParams& params);

  // Linear interpolation of the timed tour at t env steps (clamped). Needs a schedule.
  void state_at(float t_env_steps, float* out_state) const;
  // Errors: kNotConfigured (no schedule), kInvalidArgument (non-finite t0 or state),
  // kCapacityExceeded (an interval below the limits' minimum would not fit).
  Status window(float t0_env_steps, const float* here_state, PlanRequest* request, FlightWindow* out);

  // True when every dwell due within (t0, t0 + count] (where the walk first covers a POI, so the
  // drone must get to that viewpoint) has one of the knots within reach_m of its position; knot
  // i is the state at t0 + 1 + i, its position at knots + i x stride. A denoised window that cuts
  // a viewpoint short fails it, and the caller flies the tour's interpolation instead. No schedule
  // or no dwell in range: true. O(dwells in range x count), no heap.
  bool reaches_dwells(float t0_env_steps, const float* knots, uint32_t count, size_t stride,
                      float reach_m) const;

  bool scheduled() const { return count_ > 0; }
  bool done(float t_env_steps) const { return count_ == 0 || t_env_steps >= end_env_steps(); }
  float end_env_steps() const { return count_ == 0 ? 0.0f : points_[count_ - 1].time_env_steps; }
  // Tour path length (metres, through the timed positions) still ahead of time t.
  float remaining_m(float t_env_steps) const;
  Span<const Waypoint> timed() const { return Span<const Waypoint>(points_.data(), count_); }
  uint32_t dwells() const { return dwells_; }
  const FlightParams& params() const { return params_; }
  // Plan time of the last knot of a window of `segments` segments (the denoiser's geometry).
  static uint32_t horizon_env_steps(uint32_t segments);

 private:
  bool push(const Waypoint& w);
  // Re-times points_ into the speed profile (params_.max_accel_mps2 > 0); fills speed_mps_ and
  // peak_mps_ and the points' velocities.
  void shape_speeds();
  // Distance flown along segment i (points i-1 -> i) at time t within it, and the speed there.
  void along_segment(uint32_t i, float t_env_steps, float* s_m, float* speed_mps) const;

  FlightLimits limits_{};
  FlightParams params_{};
  Span<Waypoint> points_;  // 1 + 2 max_walk_vertices
  Span<float> along_m_;    // cumulative path length per point
  Span<float> speed_mps_;  // speed profile: the speed at each point
  Span<float> peak_mps_;   // ... and the cruise speed of the segment ending at each point
  Span<uint8_t> covered_;  // max_groups
  Span<Waypoint> window_;  // the current window's waypoints
  uint32_t count_ = 0;
  uint32_t dwells_ = 0;
  bool configured_ = false;
};

// ViewpointCoverage: the planner's own record of which POIs the flown path covered, by the
// mission's viewpoint groups: a POI counts once the drone was within radius_m of one of its
// viewpoint vertices (the mesh's line of sight was checked when the groups were built). Cost of
// observe(): O(members of the groups not yet covered). No heap after configure.
class ViewpointCoverage {
 public:
  static size_t arena_bytes(uint32_t max_groups) { return size_t{max_groups} + 16; }
  // Errors: kInvalidArgument (zero), kArenaFull, kArenaSealed.
  Status configure(uint32_t max_groups, Arena& arena);
  // Forgets what was covered; kCapacityExceeded above max_groups, kInvalidArgument for radius <= 0.
  Status reset(const GraphView& graph, const VertexGroups& groups, float radius_m);
  // One flown position (x, y, z). Returns the groups newly covered.
  uint32_t observe(const float* xyz);
  uint32_t covered() const { return covered_count_; }
  uint32_t total() const { return groups_.group_count; }
  bool is_covered(uint32_t group) const { return group < groups_.group_count && seen_[group] != 0; }

 private:
  GraphView graph_;
  VertexGroups groups_;
  float radius_sq_ = 0.0f;
  Span<uint8_t> seen_;
  uint32_t covered_count_ = 0;
};

}  // namespace xd::planners
