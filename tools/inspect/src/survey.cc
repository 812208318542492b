#include "xd/inspect/survey.h"

#include <math.h>

#include <algorithm>
#include <cstring>

#include "alloc_counter.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/inspect/exact_tour.h"
#include "xd/inspect/inputs.h"
#include "xd/inspect/mission_file.h"
#include "xd/inspect/viewpoints.h"
#include "xd/planners/covering_tour.h"
#include "xd/planners/inspection_flight.h"
#include "xd/planners/inspection_mission.h"
#include "xd/planners/part_clearance.h"
#include "xd/planners/setpoint_velocity.h"
#include "xd/planners/viewpoint_graph.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/sim/bridge.h"
#include "xd/sim/drone_data.h"
#include "xd/sim/drone_world.h"

namespace xd::inspect {
namespace {

constexpr uint32_t kDroneStateDim = 6;   // (p, v)
constexpr float kLeadInSpeedMps = 1.0f;  // start -> root vertex, before the tour's own timing

sim::Vec3 position_of(const float* state) { return {state[0], state[1], state[2]}; }

// Coverage bookkeeping: which POIs the flown path has seen.
class CoverageTracker {
 public:
  CoverageTracker(const LineOfSight& sight, const std::vector<sim::Vec3>& pois, float radius_m, float gap_m)
      : sight_(sight), pois_(pois), radius_m_(radius_m), gap_m_(gap_m), seen_(pois.size(), 0) {}

  void observe(sim::Vec3 p) {
    for (size_t i = 0; i < pois_.size(); ++i) {
      if (seen_[i] != 0) continue;
      const float d = sim::distance(p, pois_[i]);
      if (d > radius_m_) continue;
      const sim::Vec3 stop = d > gap_m_ ? pois_[i] + (gap_m_ / d) * (p - pois_[i]) : p;
      if (sight_.clear(p, stop)) {
        seen_[i] = 1;
        ++count_;
      }
    }
  }
  float fraction() const { return pois_.empty() ? 1.0f : static_cast<float>(count_) / pois_.size(); }
  const std::vector<uint8_t>& seen() const { return seen_; }

 private:
  const LineOfSight& sight_;
  const std::vector<sim::Vec3>& pois_;
  float radius_m_, gap_m_;
  std::vector<uint8_t> seen_;
  uint32_t count_ = 0;
};

}  // namespace

const char* survey_method_name(SurveyMethod method) {
  return method == SurveyMethod::kXDiffuser ? "xdiffuser" : "graph";
}

struct SurveyContext::Impl {
  std::vector<uint8_t> pack_bytes;
  std::vector<uint8_t> arena_buffer;
  std::unique_ptr<Arena> arena;
  planners::Planner planner;
  hal::PosixClock clock;  // CLOCK_MONOTONIC
  sim::Bridge bridge;
  std::unique_ptr<LineOfSight> sight;
  std::vector<sim::Vec3> vertex_positions;
  std::vector<uint8_t> visible_vertices;  // of the mesh
  float pace = 1.0f;                      // env steps per TDR unit
  uint64_t bridge_seed = 0;
  bool has_float_networks = false;
  // Route blocks of the pack graph, computed once per clearance (the graph is fixed).
  mutable float blocks_clearance_m = -1.0f;
  mutable std::vector<uint8_t> blocks;
};

namespace {
// Spacing of the sphere samples along an edge: the sampled spheres of r = 0.2 m miss the swept
// sphere by at most 1.6 mm.
constexpr float kRouteSampleSpacingM = 0.05f;
// The least clearance a sampled viewpoint keeps from every part: the drone's 0.15 m radius plus
// the data's 0.05 m planning margin.
constexpr float kViewpointMinClearanceM = 0.2f;
constexpr uint32_t kPoiRedraws = 4;
}  // namespace

SurveyContext::SurveyContext() : impl_(new Impl) {}
SurveyContext::~SurveyContext() = default;

std::unique_ptr<SurveyContext> SurveyContext::open(const std::string& pack_path,
                                                   std::optional<uint64_t> requested_bridge_seed,
                                                   std::string* error) {
  std::unique_ptr<SurveyContext> ctx(new SurveyContext);
  Impl& s = *ctx->impl_;
  *error = host::read_whole_file(pack_path, host::kMaxPackFileBytes, &s.pack_bytes);
  if (!error->empty()) return nullptr;
  const ByteSpan bytes(s.pack_bytes.data(), s.pack_bytes.size());
  planners::PlannerConfig config;
  config.max_candidates = 1;
  config.max_segments = 8;
  size_t arena_bytes = 0;
  if (planners::Planner::arena_bytes(bytes, config, &arena_bytes) != Status::kOk) {
    *error = pack_path + ": not a valid planner pack (xdtool inspect tells why)";
    return nullptr;
  }
  s.arena_buffer.assign(arena_bytes, 0);
  s.arena = std::make_unique<Arena>(s.arena_buffer.data(), s.arena_buffer.size());
  config.required_env_prefix = "drone-bridge";
  const Status st = s.planner.configure(bytes, *s.arena, config, &s.clock);
  if (st != Status::kOk) {
    *error = pack_path + ": configure failed (" + status_name(st) + "); a drone-bridge pack is needed";
    return nullptr;
  }
  const planners::PackMeta& m = s.planner.pack().meta();
  if (m.state_dim != kDroneStateDim) {
    *error = pack_path + ": the survey flies (p, v) states of 6 dimensions";
    return nullptr;
  }
  // The pack's graph and networks were learnt among one bridge: flying another one would
  // plan through its parts.
  uint64_t bridge_seed = 0;
  if (!bridge_seed_of_env(m.env, &bridge_seed)) {
    *error = pack_path + ": env '" + m.env + "' names no bridge (drone-bridge-s<seed>)";
    return nullptr;
  }
  if (requested_bridge_seed.has_value() && *requested_bridge_seed != bridge_seed) {
    *error = "--bridge-seed " + std::to_string(*requested_bridge_seed) + " is not the bridge of " +
             pack_path + " (made for bridge " + std::to_string(bridge_seed) + ", env " + m.env + ")";
    return nullptr;
  }
  s.bridge_seed = bridge_seed;
  s.has_float_networks =
      s.planner.pack().denoiser_info().has_float_weights && s.planner.pack().tdr_info().has_float_weights;
  s.pace = m.env_steps_per_tdr_unit > 0.0f ? m.env_steps_per_tdr_unit : 1.0f;
  sim::BridgeParams bp;
  bp.seed = bridge_seed;
  if (sim::generate_bridge(bp, &s.bridge) != Status::kOk) {
    *error = "cannot generate the bridge of seed " + std::to_string(bridge_seed);
    return nullptr;
  }
  s.sight = std::make_unique<LineOfSight>(s.bridge.mesh);
  s.visible_vertices = visible_mesh_vertices(s.bridge);
  const planners::GraphView& g = s.planner.pack().graph();
  s.vertex_positions.resize(g.vertex_count);
  for (uint32_t v = 0; v < g.vertex_count; ++v) s.vertex_positions[v] = position_of(g.state(v));
  return ctx;
}

const sim::Bridge& survey_bridge(const SurveyContext& context) { return context.impl().bridge; }

const char* SurveyContext::env() const { return impl_->planner.pack().meta().env; }
uint32_t SurveyContext::graph_vertices() const { return impl_->planner.pack().graph().vertex_count; }
float SurveyContext::pace_env_steps_per_tdr() const { return impl_->pace; }
planners::CostGraph SurveyContext::cost_graph() const {
  return planners::CostGraph::of(impl_->planner.pack().graph());
}
sim::Vec3 SurveyContext::vertex_position(uint32_t v) const { return impl_->vertex_positions[v]; }
uint64_t SurveyContext::bridge_seed() const { return impl_->bridge_seed; }
bool SurveyContext::has_float_networks() const { return impl_->has_float_networks; }

bool SurveyContext::build_mission(const SurveyParams& p, PackMission* out, std::string* error) const {
  const Impl& s = *impl_;
  *out = PackMission{};
  if (p.pois == 0 || p.pois > 128) {
    *error = "mission: pois 1..128";
    return false;
  }
  if (!(p.viewpoint_robust_offset_m >= 0.0f && p.viewpoint_robust_offset_m < 1.0f)) {
    *error = "mission: viewpoint robust offset in [0, 1) m";
    return false;
  }
  if (!(p.route_clearance_m >= 0.0f && p.route_clearance_m < 2.0f)) {
    *error = "mission: route clearance in [0, 2) m";
    return false;
  }
  const planners::CostGraph cost_graph = planners::CostGraph::of(s.planner.pack().graph());
  MissionSafety safety;
  if (p.route_clearance_m > 0.0f) {
    if (s.blocks_clearance_m != p.route_clearance_m) {
      s.blocks = route_blocks(cost_graph, s.vertex_positions, s.bridge.parts, p.route_clearance_m,
                              kRouteSampleSpacingM, nullptr);
      s.blocks_clearance_m = p.route_clearance_m;
    }
    safety.blocked_edges = s.blocks;
    safety.parts = s.bridge.parts;
    safety.clearance_m = p.route_clearance_m;
  }
  // Groups with the planning radius (tracking error eats into r_obs); coverage counts r_obs.
  ViewpointParams vp;
  vp.observe_radius_m = p.plan_observe_radius_m;
  const sim::BridgeCollider collider(s.bridge.parts);
  // With sampled viewpoints, a mesh vertex that no free position within the radius sees (a face
  // pressed against another part) is no point of interest: it is dropped from the candidates
  // and the POIs are drawn again (at most kPoiRedraws times).
  std::vector<uint8_t> eligible = s.visible_vertices;
  std::vector<std::vector<uint32_t>> groups;
  MissionViewpoints viewpoints;
  for (uint32_t draw = 0;; ++draw) {
    const std::vector<uint32_t> poi_vertices =
        farthest_point_sampling(s.bridge.mesh.vertices, eligible, p.pois, p.poi_seed);
    out->poi_positions.clear();
    for (uint32_t v : poi_vertices) out->poi_positions.push_back(s.bridge.mesh.vertices[v]);
    groups = viewpoint_groups(*s.sight, out->poi_positions, s.vertex_positions, vp);
    // The host knows the mesh: a viewpoint must leave clearance for tracking error, and see its
    // POI from around where the drone hovers.
    for (size_t poi = 0; poi < groups.size(); ++poi) {
      std::vector<uint32_t>& group = groups[poi];
      group.erase(std::remove_if(
                      group.begin(), group.end(),
                      [&](uint32_t v) {
                        return (p.viewpoint_clearance_m > 0.0f &&
                                collider.sphere_collides(s.vertex_positions[v], p.viewpoint_clearance_m)) ||
                               (p.viewpoint_robust_offset_m > 0.0f &&
                                !sees_from_around(*s.sight, s.vertex_positions[v], out->poi_positions[poi],
                                                  p.viewpoint_robust_offset_m, vp));
                      }),
                  group.end());
    }
    viewpoints = MissionViewpoints{};
    if (p.viewpoints_per_poi == 0) break;
    if (!add_viewpoints(p, out->poi_positions, safety, &groups, &viewpoints, error)) return false;
    bool redraw = false;
    for (size_t poi = 0; poi < groups.size(); ++poi) {
      if (!groups[poi].empty()) continue;
      eligible[poi_vertices[poi]] = 0;
      redraw = true;
    }
    if (!redraw || draw + 1 >= kPoiRedraws) break;
  }
  return encode_mission_file(out->poi_positions, groups, cost_graph, ViewpointParams{}.observe_radius_m,
                             &out->blob, &out->stats, error, &safety, &viewpoints);
}

// Samples candidates around every POI, runs the onboard insertion on all of them (the same
// code and planner the vehicle runs, so the same links), and keeps, per POI, up to
// viewpoints_per_poi candidates that got at least one link. Each kept viewpoint joins the group
// of every POI it sees, as id V + j.
bool SurveyContext::add_viewpoints(const SurveyParams& p, const std::vector<sim::Vec3>& pois,
                                   const MissionSafety& safety, std::vector<std::vector<uint32_t>>* groups,
                                   MissionViewpoints* out, std::string* error) const {
  Impl& s = *impl_;
  if (p.viewpoint_link_k == 0 || p.viewpoint_link_k > planners::kMaxViewpointLinkK ||
      !(p.viewpoint_link_max_cost >= 0.0f && p.viewpoint_link_max_cost < 1e6f)) {
    *error = "mission: viewpoint link k 1..64, link cost cap >= 0 (0: the pack's alpha)";
    return false;
  }
  ViewpointParams vp;
  vp.observe_radius_m = p.plan_observe_radius_m;
  ViewpointSampling sampling;
  if (p.viewpoint_clearance_m > 0.0f) sampling.clearance_m = p.viewpoint_clearance_m;
  sampling.robust_offset_m = p.viewpoint_robust_offset_m;
  sampling.max_radius_m = std::min(sampling.max_radius_m, 0.9f * p.plan_observe_radius_m);
  sampling.min_radius_m = std::min(sampling.min_radius_m, sampling.max_radius_m);
  out->link_k = p.viewpoint_link_k;
  out->link_max_cost =
      p.viewpoint_link_max_cost > 0.0f ? p.viewpoint_link_max_cost : s.planner.pack().meta().graph_alpha;
  const sim::BridgeCollider collider(s.bridge.parts);
  const std::vector<float> boxes = part_boxes(safety.parts);
  const planners::GraphView& base = s.planner.pack().graph();
  std::vector<std::vector<uint32_t>> sampled_for(pois.size());  // kept viewpoints sampled for each POI
  // Pass 1 samples every POI; the later passes, wider and denser with a smaller robustness
  // offset, only the POIs still without a group (in a recess, or next to the ground).
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<uint32_t> open;
    for (uint32_t i = 0; i < pois.size(); ++i) {
      if (pass == 0 || ((*groups)[i].empty() && sampled_for[i].empty())) open.push_back(i);
    }
    if (open.empty()) break;
    if (pass > 0) {
      sampling.min_radius_m = std::min(0.25f, sampling.max_radius_m);
      sampling.max_radius_m = 0.95f * p.plan_observe_radius_m;
      sampling.radii = 6;
      sampling.directions = 256;
      sampling.robust_offset_m = pass == 1 ? 0.5f * p.viewpoint_robust_offset_m : 0.0f;
      // The last pass keeps only the drone's radius plus the data's margin (0.2 m) clear.
      if (pass == 2) sampling.clearance_m = std::min(sampling.clearance_m, kViewpointMinClearanceM);
    }
    std::vector<sim::Vec3> open_pois;
    for (uint32_t i : open) open_pois.push_back(pois[i]);
    const std::vector<std::vector<sim::Vec3>> candidates =
        sample_viewpoints(*s.sight, collider, open_pois, s.vertex_positions, sampling, vp);
    std::vector<float> candidate_xyz;
    for (const std::vector<sim::Vec3>& c : candidates) {
      for (const sim::Vec3& v : c) candidate_xyz.insert(candidate_xyz.end(), {v.x, v.y, v.z});
    }
    const uint32_t count = static_cast<uint32_t>(candidate_xyz.size() / 3);
    if (count == 0) continue;
    // The vehicle's insertion, on the candidates: which of them get a link.
    planners::InspectionMission probe;
    probe.vertex_count = base.vertex_count;
    probe.viewpoint_count = count;
    probe.viewpoint_positions_m = Span<const float>(candidate_xyz.data(), candidate_xyz.size());
    probe.viewpoint_link_k = out->link_k;
    probe.viewpoint_link_max_cost = out->link_max_cost;
    probe.part_count = static_cast<uint32_t>(safety.parts.size());
    probe.part_boxes = Span<const float>(boxes.data(), boxes.size());
    probe.clearance_m = safety.clearance_m;
    const planners::ViewpointGraphLimits limits{count, out->link_k};
    std::vector<uint8_t> buffer(planners::ViewpointGraph::arena_bytes(base, limits));
    Arena arena(buffer.data(), buffer.size());
    planners::ViewpointGraph inserted;
    planners::ViewpointGraphStats stats;
    Status st = inserted.configure(base, limits, arena);
    if (st == Status::kOk) st = inserted.build(s.planner, probe, Span<const uint8_t>(), Budget{}, &stats);
    if (st != Status::kOk) {
      *error = std::string("mission: viewpoint insertion failed (") + status_name(st) + ")";
      return false;
    }
    const planners::GraphView& g = inserted.graph();
    uint32_t j = 0;
    for (size_t c = 0; c < candidates.size(); ++c) {
      for (const sim::Vec3& v : candidates[c]) {
        const uint32_t id = base.vertex_count + j++;
        if (sampled_for[open[c]].size() < p.viewpoints_per_poi && g.row_offsets[id + 1] > g.row_offsets[id]) {
          sampled_for[open[c]].push_back(static_cast<uint32_t>(out->positions.size()));
          out->positions.push_back(v);
        }
      }
    }
  }
  // Each kept viewpoint joins the group of the POI it was sampled for, and of every other POI
  // it sees robustly.
  std::vector<std::vector<uint32_t>> joins(pois.size());
  for (size_t poi = 0; poi < pois.size(); ++poi) {
    for (uint32_t k : sampled_for[poi]) joins[poi].push_back(k);
    for (uint32_t k = 0; k < out->positions.size(); ++k) {
      if (std::find(sampled_for[poi].begin(), sampled_for[poi].end(), k) != sampled_for[poi].end()) continue;
      if (sees_from_around(*s.sight, out->positions[k], pois[poi], p.viewpoint_robust_offset_m, vp))
        joins[poi].push_back(k);
    }
    std::sort(joins[poi].begin(), joins[poi].end());
    for (uint32_t k : joins[poi]) (*groups)[poi].push_back(base.vertex_count + k);
  }
  return true;
}

bool SurveyContext::run(const SurveyParams& p, SurveyResult* out, std::string* error) {
  Impl& s = *impl_;
  *out = SurveyResult{};
  if (p.pois == 0 || p.pois > 128 || p.window_segments == 0 ||
      p.window_segments > s.planner.config().max_segments || p.execute_env_steps == 0 ||
      !(p.guidance >= 0.0f && p.guidance <= 1.0f)) {
    *error = "survey: pois 1..128, window segments 1..max, execute steps >= 1, guidance in [0, 1]";
    return false;
  }
  if (p.float_networks && !s.has_float_networks) {
    *error = std::string("survey: float networks asked for, but the pack ") + env() +
             " has int8 weights only (export it with --float-weights)";
    return false;
  }
  const planners::GraphView& g = s.planner.pack().graph();
  planners::CostGraph cost_graph = planners::CostGraph::of(g);

  // 1. Mission: POIs, viewpoint groups over the pack's graph, the onboard mission file.
  PackMission mission;
  if (!build_mission(p, &mission, error)) return false;
  out->poi_positions = mission.poi_positions;
  out->pois = mission.stats.pois;
  out->pois_without_viewpoint = mission.stats.pois_without_viewpoint;
  const std::vector<uint8_t>& blob = mission.blob;
  const MissionFileStats& mission_stats = mission.stats;
  ViewpointParams vp;  // coverage counts r_obs
  planners::InspectionMission onboard;
  const char* why = "fingerprint";
  if (planners::open_inspection_mission(ByteSpan(blob.data(), blob.size()), &onboard, &why) != Status::kOk ||
      onboard.graph_fingerprint != planners::graph_fingerprint(cost_graph)) {
    *error = std::string("survey: the mission file does not read back: ") + why;
    return false;
  }
  if (onboard.blocked_edge_count != 0) {
    if (onboard.blocked_edge_count != cost_graph.neighbors.size()) {
      *error = "survey: the mission's route blocks do not match the graph's edges";
      return false;
    }
    cost_graph.blocked = onboard.blocked_edges;  // the tour, and so the waypoints, avoid them
  }
  out->blocked_edges = mission_stats.blocked_edges;

  // 1b. Onboard: the mission's viewpoints join the graph (TDR embedding, kNN links kept off
  // the parts); the tour and the schedule work on the graph with them.
  const planners::ViewpointGraphLimits vg_limits{std::max(onboard.viewpoint_count, 1u),
                                                 std::max(onboard.viewpoint_link_k, 1u)};
  std::vector<uint8_t> vg_buffer(planners::ViewpointGraph::arena_bytes(g, vg_limits));
  Arena vg_arena(vg_buffer.data(), vg_buffer.size());
  planners::ViewpointGraph inserted;
  planners::ViewpointGraphStats vg_stats;
  uint64_t heap = 0;
  // The tour solver is sized and configured before the tour job starts, as the daemon does at
  // start-up: for the base graph plus every viewpoint the insertion may add.
  const uint32_t tour_vertices = g.vertex_count + onboard.viewpoint_count;
  const planners::TourLimits limits{tour_vertices, onboard.poi_count, mission_stats.viewpoint_entries + 1,
                                    4 * tour_vertices + 8};
  std::vector<uint8_t> tour_buffer(planners::CoveringTourSolver::arena_bytes(limits));
  Arena tour_arena(tour_buffer.data(), tour_buffer.size());
  planners::CoveringTourSolver solver;
  if (solver.configure(limits, tour_arena) != Status::kOk) {
    *error = "survey: tour solver configure failed";
    return false;
  }
  tour_arena.seal();
  // One budget for the tour job, insertion included, as the daemon's tour job counts it: the
  // tour solver gets what the insertion leaves.
  Budget tour_budget;
  {
    Status st = inserted.configure(g, vg_limits, vg_arena);
    vg_arena.seal();
    test::AllocCounter counter;
    const uint64_t t0 = s.clock.now_us();
    tour_budget.clock = &s.clock;
    tour_budget.deadline = Deadline::after(s.clock, uint64_t{p.tour_budget_ms} * 1000);
    if (st == Status::kOk)
      st = inserted.build(s.planner, onboard, cost_graph.blocked, tour_budget, &vg_stats);
    out->insert_ms = static_cast<double>(s.clock.now_us() - t0) / 1000.0;
    heap += counter.allocations();
    if (st != Status::kOk) {
      *error = std::string("survey: viewpoint insertion failed (") + status_name(st) + ")";
      return false;
    }
  }
  out->viewpoints = vg_stats.viewpoints;
  out->viewpoint_links = vg_stats.links;
  out->viewpoint_links_too_close = vg_stats.links_too_close;
  const planners::GraphView& tour_graph = inserted.graph();
  cost_graph = inserted.cost_graph();

  // 2. Onboard tour from the vertex nearest the start.
  uint32_t root = 0;
  for (uint32_t v = 1; v < g.vertex_count; ++v) {
    if (sim::distance(s.vertex_positions[v], p.start_m) < sim::distance(s.vertex_positions[root], p.start_m))
      root = v;
  }
  out->root_vertex = root;
  planners::TourOptions tour_options;
  tour_options.perturbation_rounds = p.tour_rounds;
  planners::TourResult tour;
  {
    test::AllocCounter counter;
    const uint64_t t0 = s.clock.now_us();
    const Status st = solver.solve(cost_graph, onboard.groups, root, tour_budget, &tour, tour_options);
    out->tour_ms = static_cast<double>(s.clock.now_us() - t0) / 1000.0;
    heap += counter.allocations();
    if (st != Status::kOk || tour.walk.empty()) {
      *error = std::string("survey: onboard tour failed (") + status_name(st) + ")";
      return false;
    }
  }
  out->tour_cost = tour.cost;
  out->tour_covered_fraction = tour.covered_fraction();
  for (uint32_t v : tour.walk) out->tour_positions.push_back(position_of(tour_graph.state(v)));
  for (uint32_t v : tour.stops) out->stop_positions.push_back(position_of(tour_graph.state(v)));
  const std::vector<uint32_t> walk(tour.walk.begin(), tour.walk.end());
  ExactTour exact;
  if (held_karp_tour(cost_graph, onboard.groups, root, p.held_karp_max_work, &exact) == Status::kOk) {
    out->held_karp_cost = exact.cost;
  }
  if (p.milp_timeout_s > 0.0) {
    MilpOptions mo;
    mo.timeout_s = p.milp_timeout_s;
    mo.warm_walk = walk;
    MilpResult milp;
    if (solve_scf_milp(cost_graph, onboard.groups, root, mo, &milp) == Status::kOk && milp.has_solution) {
      out->milp_cost = milp.cost;
      out->milp_bound = milp.has_bound ? milp.bound : kNotComputed;
      out->milp_gap = milp.has_bound ? milp.gap : kNotComputed;
      out->milp_optimal = milp.proven_optimal;
    }
  }

  // 3. Timed waypoints (planners/inspection_flight.h, the same schedule the drone daemon flies).
  planners::FlightLimits flight_limits;
  flight_limits.max_walk_vertices = limits.max_walk_vertices;
  flight_limits.max_groups = onboard.poi_count;
  flight_limits.max_window_segments = p.window_segments;
  flight_limits.min_waypoint_interval_env_steps = p.waypoint_interval_env_steps;
  std::vector<uint8_t> flight_buffer(planners::InspectionFlight::arena_bytes(flight_limits));
  Arena flight_arena(flight_buffer.data(), flight_buffer.size());
  planners::InspectionFlight flight;
  planners::FlightParams flight_params;
  flight_params.pace_env_steps_per_tdr = s.pace;
  flight_params.env_step_s = sim::DroneParams{}.dt_s;
  flight_params.lead_in_speed_mps = kLeadInSpeedMps;
  flight_params.dwell_env_steps = p.dwell_env_steps;
  flight_params.window_segments = p.window_segments;
  flight_params.execute_env_steps = p.execute_env_steps;
  flight_params.waypoint_interval_env_steps = p.waypoint_interval_env_steps;
  flight_params.max_accel_mps2 = p.reference_accel_mps2;
  flight_params.corner_speed_change_mps = p.corner_speed_change_mps;
  flight_params.max_speed_mps = p.max_speed_mps;
  const float start_xyz[3] = {p.start_m.x, p.start_m.y, p.start_m.z};
  Status flight_status = flight.configure(flight_limits, flight_arena);
  if (flight_status == Status::kOk) {
    test::AllocCounter counter;
    flight_status = flight.schedule(tour_graph, onboard.groups, tour, start_xyz, flight_params);
    heap += counter.allocations();
  }
  if (flight_status != Status::kOk) {
    *error = std::string("survey: timed waypoints refused (") + status_name(flight_status) + ")";
    return false;
  }
  const float tour_end_env_steps = flight.end_env_steps();

  // 4. Flight: reference from the planner (receding horizon) or the interpolated waypoints.
  sim::DroneWorld world(s.bridge, sim::DroneParams{}, 1);
  world.set_state(0, sim::DroneState{p.start_m, sim::Vec3{}});
  sim::PidTracker3 pid;
  CoverageTracker coverage(*s.sight, out->poi_positions, vp.observe_radius_m, vp.surface_gap_m);
  const float dt = world.params().dt_s;
  const uint32_t total_steps = static_cast<uint32_t>(ceilf(tour_end_env_steps)) + p.hover_env_steps;
  std::vector<float> reference;  // positions of the current window, 3 per env step
  sim::Vec3 reference_origin;    // where the current window's reference has the drone at its start
  uint32_t window_begin = 0;     // env step where the current reference starts
  uint32_t window_steps = 0;
  planners::Plan plan;
  double contact_run_s = 0.0, error_sum = 0.0;
  sim::Vec3 v_ref_previous{};
  bool was_in_contact = false;
  // reference[i] is where the drone should be after step begin + i.
  auto reference_from_tour = [&](uint32_t begin, uint32_t steps) {
    reference.resize(size_t{steps} * 3);
    float state[kDroneStateDim];
    flight.state_at(static_cast<float>(begin), state);
    reference_origin = position_of(state);
    for (uint32_t i = 0; i < steps; ++i) {
      flight.state_at(static_cast<float>(begin + i + 1), state);
      std::memcpy(&reference[size_t{i} * 3], state, sizeof(float) * 3);
    }
  };
  // The reference's own velocity over step k of the window: from where it had the drone a step
  // before (not from where the drone is: a window's tracking error would become a velocity kick).
  auto step_velocity = [&](int64_t k) {
    k = std::clamp<int64_t>(k, 0, int64_t{window_steps} - 1);
    const float* at = &reference[size_t(k) * 3];
    const sim::Vec3 before = k == 0 ? reference_origin : sim::Vec3{at[-3], at[-2], at[-1]};
    return (1.0f / dt) * (sim::Vec3{at[0], at[1], at[2]} - before);
  };
  // The velocity setpoint (planners/setpoint_velocity.h, as xdiffuserd's drone mode sends it):
  // the step velocities averaged over velocity_window_env_steps around the step.
  auto reference_velocity = [&](uint32_t i) {
    float v[3];
    planners::averaged_step_velocity(
        [&](int64_t k, float* step_v) {
          const sim::Vec3 sv = step_velocity(k);
          step_v[0] = sv.x, step_v[1] = sv.y, step_v[2] = sv.z;
        },
        int64_t{i}, p.velocity_window_env_steps, v);
    return sim::Vec3{v[0], v[1], v[2]};
  };
  for (uint32_t step = 0; step < total_steps; ++step) {
    if (step == window_begin + window_steps || window_steps == 0) {
      window_begin = step;
      const sim::DroneState now = world.state(0);
      const uint32_t left = total_steps - step;
      if (p.method == SurveyMethod::kGraph || flight.done(static_cast<float>(step))) {
        window_steps = left;
        reference_from_tour(step, window_steps);
      } else {
        // Window waypoints on the plan's axis: the drone now, the tour's points ahead, the goal.
        const float here[kDroneStateDim] = {now.position_m.x,   now.position_m.y,   now.position_m.z,
                                            now.velocity_mps.x, now.velocity_mps.y, now.velocity_mps.z};
        planners::PlanRequest request;
        planners::FlightWindow window;
        const Status window_status = flight.window(static_cast<float>(step), here, &request, &window);
        if (window_status != Status::kOk) {
          *error = std::string("survey: window refused (") + status_name(window_status) + ")";
          return false;
        }
        const bool last = window.last;
        request.seed = p.plan_seed * 1000003u + step;
        request.guidance_scale = p.guidance;
        request.precision = p.float_networks ? planners::Precision::kFloat : planners::Precision::kInt8;
        request.guidance_radius_env_steps = p.guidance_radius_env_steps;
        Status st;
        uint64_t plan_us = 0;
        {
          test::AllocCounter counter;
          const uint64_t t_plan = s.clock.now_us();
          st = s.planner.plan_along(request, window.waypoints, Budget{}, &plan);
          plan_us = s.clock.now_us() - t_plan;
          heap += counter.allocations();
        }
        out->plan_ms.push_back(static_cast<double>(plan_us) / 1000.0);
        ++out->windows;
        const uint32_t fly = std::min(last ? left : p.execute_env_steps, left);
        const bool plan_exact =
            st == Status::kOk && plan.outcome == planners::PlanOutcome::kExact && plan.steps >= 2;
        bool plan_usable = plan_exact;
        if (plan_usable && onboard.part_count > 0) {
          // The knots to be flown (and the held end of a last window) keep off the parts.
          const uint32_t knots = std::min(fly, plan.steps - 1);
          const planners::ClearanceCheck check = planners::check_part_clearance(
              plan.state(1), knots, kDroneStateDim, onboard.part_boxes, onboard.clearance_m);
          if (!check.ok) {
            plan_usable = false;
            ++out->windows_too_close;
          }
        }
        if (plan_usable && p.dwell_reach_m > 0.0f) {
          const uint32_t knots = std::min(fly, plan.steps - 1);
          if (!flight.reaches_dwells(static_cast<float>(step), plan.state(1), knots, kDroneStateDim,
                                     p.dwell_reach_m)) {
            plan_usable = false;
            ++out->windows_missing_dwell;
          }
        }
        if (plan_usable) {
          window_steps = std::min(fly, plan.steps - 1);
          if (onboard.part_count > 0) {  // what the flown plan knots kept (for the record)
            const planners::ClearanceCheck kept = planners::check_part_clearance(
                plan.state(1), window_steps, kDroneStateDim, onboard.part_boxes, 0.0f);
            if (!(out->plan_reference_min_distance_m <= kept.min_distance_m))
              out->plan_reference_min_distance_m = kept.min_distance_m;
          }
          reference_origin = position_of(plan.state(0));
          reference.resize(size_t{window_steps} * 3);
          for (uint32_t i = 0; i < window_steps; ++i) {
            std::memcpy(&reference[size_t{i} * 3], plan.state(i + 1), sizeof(float) * 3);
          }
          if (last && window_steps < fly) {  // the plan ends before the hover does: hold its end
            const sim::Vec3 end = position_of(plan.state(plan.steps - 1));
            for (uint32_t i = window_steps; i < fly; ++i)
              reference.insert(reference.end(), {end.x, end.y, end.z});
            window_steps = fly;
          }
        } else {
          // No usable plan (e.g. a state off the data, or too close to a part): fly the tour's
          // waypoints for this window.
          if (!plan_exact) ++out->windows_not_exact;
          window_steps = fly;
          reference_from_tour(step, window_steps);
        }
      }
    }
    const uint32_t i = step - window_begin;
    const sim::Vec3 target{reference[size_t{i} * 3], reference[size_t{i} * 3 + 1],
                           reference[size_t{i} * 3 + 2]};
    const sim::Vec3 v_ref = reference_velocity(i);
    // Feed-forward of the reference's acceleration (second difference), so the PID corrects
    // errors instead of lagging behind every turn of the reference.
    const sim::Vec3 a_ff = (1.0f / dt) * (v_ref - v_ref_previous);
    v_ref_previous = v_ref;
    const sim::Vec3 accel = pid.command(world.state(0), target, v_ref, dt) + p.feed_forward * a_ff;
    const sim::Vec3 applied = world.clip_accel(accel);
    out->control_effort += static_cast<double>(sim::dot(applied, applied)) * dt;
    world.step(&accel);
    const sim::Vec3 at = world.state(0).position_m;
    error_sum += sim::distance(at, target);
    out->flown.push_back(at);
    coverage.observe(at);
    out->coverage_over_time.push_back(coverage.fraction());
    if (world.in_contact(0)) {
      // Whose fault: a reference that itself touches the bridge (the plan), or tracking.
      out->contact_steps_reference_in_contact +=
          world.collider().sphere_collides(target, world.params().radius_m) ? 1 : 0;
      contact_run_s += dt;
      out->longest_contact_s = std::max(out->longest_contact_s, contact_run_s);
      out->collisions += was_in_contact ? 0 : 1;
    } else {
      contact_run_s = 0.0;
    }
    was_in_contact = world.in_contact(0);
  }
  out->coverage = coverage.fraction();
  out->poi_seen = coverage.seen();
  out->mission_s = total_steps * dt;
  for (size_t k = 0; k < out->coverage_over_time.size(); ++k) {
    if (out->coverage_over_time[k] >= out->coverage) {
      out->full_coverage_s = (k + 1) * dt;
      break;
    }
  }
  out->contact_s = world.contact_s(0);
  out->max_penetration_m = world.max_penetration_m(0);
  out->tracking_error_mean_m = total_steps > 0 ? error_sum / total_steps : 0.0;
  out->heap_allocations = heap;
  return true;
}

}  // namespace xd::inspect
