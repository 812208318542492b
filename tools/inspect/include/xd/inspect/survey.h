// The drone inspection survey: one mission flown end to end.
//
//   mission   POIs by farthest-point sampling on the bridge mesh; viewpoint groups over the
//             planner pack's own graph vertices (CGAL line of sight, viewpoints.h); encoded to
//             the onboard mission file and read back as the vehicle would
//   tour      the onboard CoveringTourSolver on the pack graph (TDR edge costs) from the vertex
//             nearest the start, under a wall-clock budget; optional host references
//             (Held-Karp for small n, the CBC flow MILP with a timeout)
//   timing    walk vertex i is due at cumulative_cost[i] x the pack's pace (env steps per TDR
//             unit, measured at export): timed waypoints, as the route of goal reaching
//   flight    kXDiffuser: receding horizon along the tour. Each window is a Planner::plan_along
//             call over the next K segments of waypoints (start = the drone's state, goal = the
//             tour's state at the window's end); the first execute_env_steps of each plan are
//             flown before the next window. kGraph: the waypoints linearly interpolated in time.
//             Either way a per-axis PID (sim::PidTracker3, the data's own tracker) flies the
//             reference in the drone world: real tracking, libccd contacts.
//   coverage  a POI is seen when the flown position is within r_obs and the segment to it is
//             clear of the mesh (the same CGAL test as the viewpoints), checked every step.
//
// Host-side (allocates, CGAL); the tour solve and every plan call are counted for heap use.
#pragma once
#include <stdint.h>

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "xd/inspect/mission_file.h"
#include "xd/planners/inspection_flight.h"
#include "xd/sim/vec3.h"

namespace xd::inspect {

enum class SurveyMethod : uint8_t { kXDiffuser, kGraph };
const char* survey_method_name(SurveyMethod method);

struct SurveyParams {
  SurveyMethod method = SurveyMethod::kXDiffuser;
  uint32_t pois = 8;       // n, 1..128
  uint64_t poi_seed = 1;   // farthest-point sampling's first point
  uint64_t plan_seed = 1;  // the denoiser's noise
  sim::Vec3 start_m{1.0f, 1.0f, 1.0f};
  uint32_t tour_budget_ms = 1000;            // onboard tour job (viewpoint insertion + tour), wall clock
  uint32_t tour_rounds = 2000;               // ruin-and-recreate rounds cap
  uint32_t window_segments = 3;              // K of each receding-horizon plan
  uint32_t execute_env_steps = 104;          // flown of each plan before the next window (one stride)
  float guidance = 0.8f;                     // waypoint guidance eta
  bool float_networks = false;               // the pack's float weights (export --float-weights)
  uint32_t waypoint_interval_env_steps = 8;  // the tour sampled this often for guidance
  float guidance_radius_env_steps = 16.0f;   // each waypoint's window half-width
  uint32_t hover_env_steps = 40;             // flown after the tour's end time
  uint32_t dwell_env_steps = 20;             // held where the walk first covers a POI
  // Viewpoint groups for the tour: vertices within plan_observe_radius_m of the POI (coverage
  // counts r_obs = 1 m) whose sphere of viewpoint_clearance_m is free of the bridge (the host
  // knows the mesh; the margin absorbs tracking error where the drone settles to look).
  float viewpoint_clearance_m = 0.35f;
  float plan_observe_radius_m = 1.0f;
  // Route blocks and the plans' clearance check: graph edges whose segment passes closer than
  // route_clearance_m to a part (drone radius 0.15 m plus a margin) are blocked in the mission
  // file, and a denoised window whose flown knots come closer than it is not flown (the tour's
  // interpolation is). 0: neither (the mission file carries no blocks and no parts).
  float route_clearance_m = 0.2f;
  // Viewpoints sampled around every POI (viewpoints.h, clear of the parts by
  // viewpoint_clearance_m, in line of sight within plan_observe_radius_m), carried in the
  // mission and inserted onboard (planners/viewpoint_graph.h): up to viewpoints_per_poi per POI
  // that the onboard insertion links (the builder runs it to check), each with at most
  // viewpoint_link_k links of TDR cost <= viewpoint_link_max_cost (0: the pack's alpha).
  // 0 viewpoints per POI: the groups hold graph vertices only.
  uint32_t viewpoints_per_poi = 2;
  // A viewpoint (a graph vertex in a group, or a sampled one) must see its POI from the six
  // points this far from it along the axes too: the drone hovers there with tracking error.
  // 0: the position itself only (graph vertices then join groups as before).
  float viewpoint_robust_offset_m = 0.2f;
  uint32_t viewpoint_link_k = 8;
  float viewpoint_link_max_cost = 0.0f;
  // A denoised window is flown only if it passes within dwell_reach_m of every viewpoint where
  // the schedule dwells in it (InspectionFlight::reaches_dwells); otherwise the tour's
  // interpolation is. 0: no such check.
  float dwell_reach_m = 0.2f;
  float feed_forward = 1.0f;        // weight of the reference acceleration added to the PID
  // The velocity setpoint averages the reference's step velocities over this many env steps
  // around the step (the plan's knot stride: 4); 0: the next step's velocity alone.
  uint32_t velocity_window_env_steps = 4;
  // The tour's speed profile (planners::FlightParams: trapezoidal speeds, slowed through
  // corners, at rest at every dwell); 0 reference_accel_mps2: the nominal times, linear.
  float reference_accel_mps2 = planners::FlightParams{}.max_accel_mps2;
  float corner_speed_change_mps = planners::FlightParams{}.corner_speed_change_mps;
  float max_speed_mps = planners::FlightParams{}.max_speed_mps;
  double milp_timeout_s = 0.0;      // 0: no MILP
  double held_karp_max_work = 4e9;  // exact reference when 2^n C^2 is below this
};

constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();

struct SurveyResult {
  // Mission.
  uint32_t pois = 0;
  uint32_t pois_without_viewpoint = 0;
  uint32_t root_vertex = 0;
  // Tour (TDR units) and its references; NaN where not computed.
  double tour_cost = 0.0;
  double tour_ms = 0.0;
  double tour_covered_fraction = 0.0;  // groups with a member on the walk
  double held_karp_cost = kNotComputed;
  double milp_cost = kNotComputed, milp_bound = kNotComputed, milp_gap = kNotComputed;
  bool milp_optimal = false;
  // Flight.
  double coverage = 0.0;                            // final fraction of POIs seen from the flown path
  std::vector<float> coverage_over_time;            // per env step
  double mission_s = 0.0;                           // flown time, tour end + hover
  double full_coverage_s = kNotComputed;            // first time the final coverage was reached
  double contact_s = 0.0;                           // total time in contact with the bridge
  double longest_contact_s = 0.0;                   // longest contiguous contact
  uint32_t collisions = 0;                          // entries into contact
  uint32_t contact_steps_reference_in_contact = 0;  // contact steps whose reference touched too
  double max_penetration_m = 0.0;
  double tracking_error_mean_m = 0.0;  // |p - p_ref| over the flight
  double control_effort = 0.0;         // sum over steps of |a|^2 dt (a as clipped by the world), m^2/s^3
  uint32_t blocked_edges = 0;          // stored graph edges in the mission's route blocks
  uint32_t viewpoints = 0;             // inserted into the graph onboard
  uint32_t viewpoint_links = 0;        // their links (each stored both ways)
  uint32_t viewpoint_links_too_close = 0;  // kNN candidates left out by the parts' clearance
  double insert_ms = 0.0;                  // onboard insertion of the viewpoints (embed, kNN, checks, CSR)
  // Planning.
  std::vector<double> plan_ms;  // per receding-horizon window (kXDiffuser)
  uint32_t windows = 0;
  uint32_t windows_not_exact = 0;  // outcome other than exact: that window flew the waypoints
  double plan_reference_min_distance_m = kNotComputed;  // nearest part to a flown plan knot
  uint32_t windows_too_close = 0;  // exact, but a flown knot within route_clearance_m of a part:
                                   // that window flew the waypoints too
  uint32_t windows_missing_dwell = 0;  // exact and clear, but cut a dwell's viewpoint short: flew
                                       // the waypoints too
  uint64_t heap_allocations = 0;   // in the tour solve and every plan call
  // For pictures.
  std::vector<sim::Vec3> poi_positions, tour_positions, stop_positions, flown;
  std::vector<uint8_t> poi_seen;
};

// The onboard mission file of a survey on the pack's own graph (step 1 of run()): what
// `xdtool mission --pack` writes for xdiffuserd's drone mode.
struct PackMission {
  std::vector<uint8_t> blob;  // the 'XDIM' file (planners/inspection_mission.h)
  std::vector<sim::Vec3> poi_positions;
  MissionFileStats stats;
};

// One pack + one bridge, reused across runs: the planner is configured once, the CGAL tree is
// built once. The bridge is the one the pack was made for (its env "drone-bridge-s<seed>");
// bridge_seed, when given, must be that seed. open() returns null with *error on a bad pack, a
// pack whose states are not the drone's (p, v), a pack that names no bridge seed, a
// bridge_seed other than the pack's, or a bridge that cannot be generated.
class SurveyContext {
 public:
  static std::unique_ptr<SurveyContext> open(const std::string& pack_path,
                                             std::optional<uint64_t> bridge_seed, std::string* error);
  ~SurveyContext();
  SurveyContext(const SurveyContext&) = delete;
  SurveyContext& operator=(const SurveyContext&) = delete;

  // The mission of params (pois, poi_seed, plan_observe_radius_m, viewpoint_clearance_m).
  // false with *error on bad parameters.
  bool build_mission(const SurveyParams& params, PackMission* out, std::string* error) const;
  // false with *error on bad parameters (float_networks on a pack without float weights
  // included) or a failed stage (e.g. no tour).
  bool run(const SurveyParams& params, SurveyResult* out, std::string* error);

  const char* env() const;
  uint64_t bridge_seed() const;
  // Both networks carry float weights (export --float-weights): SurveyParams::float_networks works.
  bool has_float_networks() const;
  uint32_t graph_vertices() const;
  planners::CostGraph cost_graph() const;  // the pack's graph; views the context's memory
  sim::Vec3 vertex_position(uint32_t v) const;  // of a pack graph vertex, v < graph_vertices()
  float pace_env_steps_per_tdr() const;
  // The bridge (for pictures).
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  SurveyContext();
  bool add_viewpoints(const SurveyParams& params, const std::vector<sim::Vec3>& pois,
                      const MissionSafety& safety, std::vector<std::vector<uint32_t>>* groups,
                      MissionViewpoints* out, std::string* error) const;
  std::unique_ptr<Impl> impl_;
};

// Renders top and side views (bridge, POIs seen/unseen, tour, flown path) to BASE_top/_side
// .svg/.png and the coverage-over-time plot of several runs to BASE_coverage.svg/.png.
bool write_survey_pictures(const SurveyContext& context, const SurveyResult& run, const std::string& title,
                           const std::string& base, std::string* error);
bool write_coverage_plot(const std::vector<const SurveyResult*>& runs, const std::vector<std::string>& labels,
                         float dt_s, const std::string& title, const std::string& base, std::string* error);

}  // namespace xd::inspect
