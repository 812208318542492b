// xdtool mission: bridge + dataset states -> stand-in graph, POIs, CGAL viewpoint groups,
// the mission file, IRIS files, an onboard tour and pictures.
#include <math.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "xd/hal/posix_clock.h"
#include "xd/host/cli.h"
#include "xd/inspect/inputs.h"
#include "xd/inspect/iris.h"
#include "xd/inspect/mission_file.h"
#include "xd/inspect/output_file.h"
#include "xd/inspect/survey.h"
#include "xd/inspect/viewpoints.h"
#include "xd/planners/covering_tour.h"
#include "xd/planners/inspection_mission.h"
#include "xd/rtcore/random.h"
#include "xd/sim/bridge.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/drone_svg.h"
#include "xd/sim/drone_world.h"
#include "xd/sim/svg_plot.h"

namespace xd::tool {
namespace {

struct MissionOptions {
  std::string dataset, pack, out;
  uint64_t bridge_seed = 1, vertices = 3000, knn = 10, pois = 0, seed = 0, budget_ms = 1000, rounds = 2000;
  bool bridge_seed_given = false;
  uint64_t viewpoints_per_poi = 2;  // --pack: sampled viewpoints per POI, inserted onboard
  float viewpoint_robust_m = 0.2f;  // --pack: a viewpoint sees its POI from this far around it

  std::optional<uint64_t> requested_bridge_seed() const {
    return bridge_seed_given ? std::optional<uint64_t>(bridge_seed) : std::nullopt;
  }
};

void add_options(CLI::App& app, MissionOptions* o) {
  app.description(
      "Builds a drone inspection mission over the bridge of the pack or dataset (env\n"
      "drone-bridge-s<seed>; --bridge-seed, when given, must be that seed; an npz dataset whose\n"
      "file name names no bridge flies the bridge of --bridge-seed, default 1).\n"
      "With --pack: on the drone pack's own graph, as `xdtool survey` builds it (the mission file\n"
      "xdiffuserd --mission flies): POIs by farthest-point sampling (first point from --seed),\n"
      "viewpoints within 1 m with a clear CGAL line of sight and 0.35 m of clearance; writes\n"
      "PREFIX.xdim only. With --dataset:\n"
      "  graph:      N dataset states (seeded), each joined to its K nearest (K < N) by\n"
      "              collision-free straight edges with Euclidean cost -- a STAND-IN for the TDR\n"
      "              pack graph\n"
      "  POIs:       farthest-point sampling on the visible mesh vertices\n"
      "  viewpoints: graph vertices within 1 m with a clear CGAL line of sight\n"
      "Writes PREFIX.xdim (the onboard mission file), PREFIX_vertex/_edge/_conf (IRIS, for\n"
      "`xdtool tour --iris PREFIX`), runs the onboard tour of the mission as read back from its\n"
      "bytes from the vertex nearest (1, 1, 1) under the budget (up to R ruin-and-recreate rounds)\n"
      "and draws PREFIX_top/_side.svg(.png).\n"
      "Every output is created first (a bad PREFIX fails at once) and written atomically once\n"
      "everything is computed: a refused input writes nothing.");
  CLI::Option* dataset =
      app.add_option("--dataset", o->dataset, "the drone dataset (xdtool gen-data --world drone-bridge)");
  CLI::Option* pack =
      app.add_option("--pack", o->pack, "a drone pack: the mission on its graph, for xdiffuserd");
  dataset->excludes(pack);
  pack->excludes(dataset);
  app.add_option("--bridge-seed", o->bridge_seed,
                 "the bridge's seed B (default: the pack's or dataset's, else 1)")
      ->transform(cli::integer(0, UINT64_MAX))
      ->each([o](const std::string&) { o->bridge_seed_given = true; });
  app.add_option("--vertices", o->vertices, "graph vertices N")
      ->transform(cli::integer(2, 200000))
      ->capture_default_str();
  app.add_option("--knn", o->knn, "neighbours K per vertex, below N")
      ->transform(cli::integer(1, 64))
      ->capture_default_str();
  app.add_option("--pois", o->pois, "POIs n")->transform(cli::integer(1, 128))->required();
  app.add_option("--seed", o->seed, "seed of the graph's states and of the POIs' first point")
      ->transform(cli::integer(0, UINT64_MAX))
      ->required();
  app.add_option("--budget-ms", o->budget_ms, "the onboard tour's budget")
      ->transform(cli::integer(1, 3600000))
      ->capture_default_str();
  app.add_option("--rounds", o->rounds, "ruin-and-recreate rounds R at most")
      ->transform(cli::integer(0, 10000000))
      ->capture_default_str();
  app.add_option("--viewpoints-per-poi", o->viewpoints_per_poi,
                 "--pack: viewpoints sampled around each POI and carried for onboard insertion (mission v3; "
                 "0: graph vertices only, a mission today's xdiffuserd --mission flies)")
      ->transform(cli::integer(0, 16))
      ->capture_default_str();
  app.add_option(
         "--viewpoint-robust-m", o->viewpoint_robust_m,
         "--pack: a viewpoint must see its POI from this far around it along the axes too (0: itself only)")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  app.add_option("--out", o->out, "PREFIX of every file written")->required();
}

// The outputs of one run, created up front and committed together at the end.
class Outputs {
 public:
  bool open(const std::vector<std::string>& paths, std::string* error) {
    files_.clear();
    for (const std::string& path : paths) {
      files_.push_back(std::make_unique<inspect::AtomicOutputFile>());
      if (!files_.back()->open(path, error)) return false;
    }
    return true;
  }
  bool commit(size_t k, const std::string& bytes, std::string* error) {
    return files_[k]->commit(bytes, error);
  }

 private:
  std::vector<std::unique_ptr<inspect::AtomicOutputFile>> files_;
};

void svg_to_png_or_warn(const std::string& base) {
  std::string why;
  if (!sim::svg_to_png(base + ".svg", base + ".png", &why))
    std::fprintf(stderr, "mission: %s\n", why.c_str());
  std::printf("wrote %s.svg\n", base.c_str());
}

// The mission file as the onboard side reads it, from the very bytes that are written.
bool open_as_onboard(const std::vector<uint8_t>& blob, const planners::CostGraph& graph,
                     planners::InspectionMission* onboard, std::string* error) {
  const char* why = "its graph fingerprint is not the graph's";
  if (planners::open_inspection_mission(ByteSpan(blob.data(), blob.size()), onboard, &why) != Status::kOk ||
      onboard->graph_fingerprint != planners::graph_fingerprint(graph)) {
    *error = std::string("the mission does not read back: ") + why;
    return false;
  }
  return true;
}

// --pack: the survey's mission on the pack graph (tools/inspect/survey.h).
int run_pack_mission(const MissionOptions& opt) {
  std::string error;
  const std::string path = opt.out + ".xdim";
  inspect::AtomicOutputFile file;
  if (!file.open(path, &error)) {
    std::fprintf(stderr, "mission: --out %s\n", error.c_str());
    return 1;
  }
  const std::unique_ptr<inspect::SurveyContext> context =
      inspect::SurveyContext::open(opt.pack, opt.requested_bridge_seed(), &error);
  if (context == nullptr) {
    std::fprintf(stderr, "mission: %s\n", error.c_str());
    return 1;
  }
  inspect::SurveyParams params;
  params.pois = static_cast<uint32_t>(opt.pois);
  params.poi_seed = opt.seed;
  params.viewpoints_per_poi = static_cast<uint32_t>(opt.viewpoints_per_poi);
  params.viewpoint_robust_offset_m = opt.viewpoint_robust_m;
  inspect::PackMission mission;
  planners::InspectionMission onboard;
  if (!context->build_mission(params, &mission, &error) ||
      !open_as_onboard(mission.blob, context->cost_graph(), &onboard, &error) ||
      !file.commit(mission.blob.data(), mission.blob.size(), &error)) {
    std::fprintf(stderr, "mission: %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "mission %s: %u POIs (%u with no viewpoint), %u viewpoint entries on the graph of %s (%u vertices, "
      "fingerprint %08x), %u sampled viewpoints to insert, %u of %u stored edges blocked, %u parts at "
      "clearance "
      "%.2f m, %zu bytes\n",
      path.c_str(), mission.stats.pois, mission.stats.pois_without_viewpoint, mission.stats.viewpoint_entries,
      opt.pack.c_str(), onboard.vertex_count, onboard.graph_fingerprint, onboard.viewpoint_count,
      mission.stats.blocked_edges, onboard.blocked_edge_count, mission.stats.parts,
      static_cast<double>(onboard.clearance_m), mission.blob.size());
  return 0;
}

}  // namespace

int run_mission(int argc, char** argv) {
  MissionOptions opt;
  const int parsed = cli::parse_command(
      "mission", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  if (!opt.pack.empty()) return run_pack_mission(opt);
  if (opt.dataset.empty()) {
    std::fprintf(stderr, "mission: --dataset or --pack is required\n");
    return 2;
  }
  const uint64_t vertices = opt.vertices, knn = opt.knn, pois_n = opt.pois;
  const uint64_t seed = opt.seed, budget_ms = opt.budget_ms, rounds = opt.rounds;
  std::string error;
  // The options together, before anything is read or written (the dataset's rows come below).
  if (!inspect::check_knn_graph_options(vertices, knn, UINT64_MAX, &error)) {
    std::fprintf(stderr, "mission: %s\n", error.c_str());
    return 2;
  }
  const std::string prefix = opt.out;
  enum { kXdim, kVertex, kEdge, kConf, kTop, kSide };
  Outputs outputs;
  if (!outputs.open({prefix + ".xdim", prefix + "_vertex", prefix + "_edge", prefix + "_conf",
                     prefix + "_top.svg", prefix + "_side.svg"},
                    &error)) {
    std::fprintf(stderr, "mission: --out %s\n", error.c_str());
    return 1;
  }
  sim::Dataset data;
  if (sim::read_dataset_file(opt.dataset.c_str(), &data, &error) != Status::kOk) {
    std::fprintf(stderr, "mission: %s\n", error.c_str());
    return 1;
  }
  if (data.observation_dim < 3) {
    std::fprintf(stderr, "mission: %s: the states have %u dimensions, the mission needs positions (>= 3)\n",
                 opt.dataset.c_str(), data.observation_dim);
    return 1;
  }
  if (!inspect::check_knn_graph_options(vertices, knn, data.rows(), &error)) {
    std::fprintf(stderr, "mission: %s: %s\n", opt.dataset.c_str(), error.c_str());
    return 1;
  }
  // xdds files name their bridge; npz files carry no env (it is the file's stem), so a name
  // like drone.npz leaves the bridge to --bridge-seed.
  uint64_t bridge_seed = opt.bridge_seed;
  const bool named = inspect::bridge_seed_of_env(data.env, &bridge_seed);
  if (!named) {
    std::fprintf(stderr, "mission: %s names no bridge (env '%s', not drone-bridge-s<seed>): bridge %llu%s\n",
                 opt.dataset.c_str(), data.env.c_str(), static_cast<unsigned long long>(bridge_seed),
                 opt.bridge_seed_given ? " (--bridge-seed)" : " (the default; --bridge-seed sets it)");
  } else if (opt.bridge_seed_given && opt.bridge_seed != bridge_seed) {
    std::fprintf(stderr, "mission: --bridge-seed %llu is not the bridge of %s (made for bridge %llu)\n",
                 static_cast<unsigned long long>(opt.bridge_seed), opt.dataset.c_str(),
                 static_cast<unsigned long long>(bridge_seed));
    return 1;
  }
  sim::Bridge bridge;
  sim::BridgeParams bp;
  bp.seed = bridge_seed;
  if (sim::generate_bridge(bp, &bridge) != Status::kOk) {
    std::fprintf(stderr, "mission: cannot generate the bridge of seed %llu\n",
                 static_cast<unsigned long long>(bridge_seed));
    return 1;
  }
  const sim::BridgeCollider collider(bridge.parts);
  const auto t0 = std::chrono::steady_clock::now();
  // Graph vertices: a seeded random subset of dataset rows.
  std::vector<uint32_t> rows(data.rows());
  for (uint32_t r = 0; r < rows.size(); ++r) rows[r] = r;
  Pcg32 rng(seed, 0x3a1);
  for (uint32_t k = 0; k < vertices; ++k)
    std::swap(rows[k], rows[k + rng.bounded(static_cast<uint32_t>(rows.size()) - k)]);
  rows.resize(vertices);
  std::sort(rows.begin(), rows.end());
  inspect::IrisInstance inst;
  inst.vertex_count = static_cast<uint32_t>(vertices);
  std::vector<sim::Vec3> pos(vertices);
  std::vector<float> xyz(vertices * 3);
  inst.conf.resize(vertices);
  for (uint32_t v = 0; v < vertices; ++v) {
    const float* o = data.observation(rows[v]);
    pos[v] = {o[0], o[1], o[2]};
    xyz[size_t{v} * 3] = o[0], xyz[size_t{v} * 3 + 1] = o[1], xyz[size_t{v} * 3 + 2] = o[2];
    inst.conf[v].assign(o, o + data.observation_dim);
  }
  // Euclidean k-NN, symmetrised, collision-checked every 5 cm (at least 5 samples).
  std::vector<inspect::UndirectedEdge> edges;
  for (const inspect::KnnCandidate& c :
       inspect::knn_candidates(xyz.data(), static_cast<uint32_t>(vertices), static_cast<uint32_t>(knn))) {
    const int samples = std::max(5, static_cast<int>(ceilf(c.distance_m / 0.05f)) + 1);
    if (c.distance_m > 0.0f && collider.segment_free(pos[c.from], pos[c.to], 0.15f, samples)) {
      edges.push_back({std::min(c.from, c.to), std::max(c.from, c.to), c.distance_m});
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const auto& a, const auto& b) { return a.u != b.u ? a.u < b.u : a.v < b.v; });
  edges.erase(std::unique(edges.begin(), edges.end(),
                          [](const auto& a, const auto& b) { return a.u == b.u && a.v == b.v; }),
              edges.end());
  inspect::build_csr(inst.vertex_count, edges, &inst.row_offsets, &inst.neighbors, &inst.costs);
  const auto t1 = std::chrono::steady_clock::now();
  // POIs and viewpoint groups.
  const std::vector<uint32_t> poi_vertices = inspect::farthest_point_sampling(
      bridge.mesh.vertices, inspect::visible_mesh_vertices(bridge), static_cast<uint32_t>(pois_n), seed);
  std::vector<sim::Vec3> pois;
  for (uint32_t v : poi_vertices) pois.push_back(bridge.mesh.vertices[v]);
  const inspect::LineOfSight sight(bridge.mesh);
  const std::vector<std::vector<uint32_t>> groups =
      inspect::viewpoint_groups(sight, pois, pos, inspect::ViewpointParams{});
  const auto t2 = std::chrono::steady_clock::now();
  inst.vertex_pois.assign(vertices, {});
  inst.poi_count = static_cast<uint32_t>(pois.size());
  for (uint32_t p = 0; p < groups.size(); ++p) {
    for (uint32_t v : groups[p]) inst.vertex_pois[v].push_back(p);
  }
  // The mission file, read back from its bytes as the onboard side would.
  std::vector<uint8_t> blob;
  inspect::MissionFileStats mission_stats;
  planners::InspectionMission onboard;
  if (!inspect::encode_mission_file(pois, groups, inst.graph(), inspect::ViewpointParams{}.observe_radius_m,
                                    &blob, &mission_stats, &error) ||
      !open_as_onboard(blob, inst.graph(), &onboard, &error)) {
    std::fprintf(stderr, "mission: %s\n", error.c_str());
    return 1;
  }
  // Onboard tour from the mission file's groups.
  uint32_t root = 0;
  for (uint32_t v = 1; v < vertices; ++v) {
    if (sim::distance(pos[v], {1, 1, 1}) < sim::distance(pos[root], {1, 1, 1})) root = v;
  }
  const planners::TourLimits limits{inst.vertex_count, std::max(onboard.poi_count, 1u),
                                    mission_stats.viewpoint_entries + 1, 4 * inst.vertex_count + 8};
  std::vector<uint8_t> arena_buffer(planners::CoveringTourSolver::arena_bytes(limits));
  Arena arena(arena_buffer.data(), arena_buffer.size());
  planners::CoveringTourSolver solver;
  Status st = solver.configure(limits, arena);
  if (st != Status::kOk) {
    std::fprintf(stderr, "mission: the onboard tour solver refuses the limits (%s)\n", status_name(st));
    return 1;
  }
  arena.seal();
  hal::PosixClock clock;
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline::after(clock, budget_ms * 1000);
  planners::TourResult tour;
  const uint64_t s0 = clock.now_us();
  planners::TourOptions options;
  options.perturbation_rounds = static_cast<uint32_t>(rounds);
  st = solver.solve(inst.graph(), onboard.groups, root, budget, &tour, options);
  if (st != Status::kOk) {
    std::fprintf(stderr, "mission: onboard tour failed (%s)\n", status_name(st));
    return 1;
  }
  const double tour_ms = static_cast<double>(clock.now_us() - s0) / 1000.0;
  // Pictures: POIs seen by a walk vertex are green.
  sim::DroneScene scene;
  char title[160];
  std::snprintf(title, sizeof title, "bridge %llu, %zu POIs, tour %.1f m, %u/%u seen",
                static_cast<unsigned long long>(bridge_seed), pois.size(), tour.cost, tour.groups_covered,
                tour.groups_total);
  scene.title = title;
  scene.pois = pois;
  std::vector<uint8_t> on_walk(vertices, 0);
  for (uint32_t v : tour.walk) {
    on_walk[v] = 1;
    scene.tour.push_back(pos[v]);
  }
  for (uint32_t v : tour.stops) scene.viewpoints.push_back(pos[v]);
  for (const auto& g : groups) {
    scene.poi_seen.push_back(
        std::any_of(g.begin(), g.end(), [&](uint32_t v) { return on_walk[v] != 0; }) ? 1 : 0);
  }
  // Everything is computed: write it all.
  const inspect::IrisText iris = inspect::format_iris(inst);
  if (!outputs.commit(kXdim, std::string(blob.begin(), blob.end()), &error) ||
      !outputs.commit(kVertex, iris.vertex, &error) || !outputs.commit(kEdge, iris.edge, &error) ||
      !outputs.commit(kConf, iris.conf, &error) ||
      !outputs.commit(kTop, sim::render_drone_svg(bridge, scene, sim::OrthoView::kTop), &error) ||
      !outputs.commit(kSide, sim::render_drone_svg(bridge, scene, sim::OrthoView::kSide), &error)) {
    std::fprintf(stderr, "mission: %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "mission %s.xdim: %zu POIs (%u with no viewpoint), %zu viewpoint entries; graph %u vertices, %zu edges "
      "(k-NN stand-in); graph %.2f s, viewpoints %.2f s (CGAL AABB tree over %zu triangles)\n",
      prefix.c_str(), pois.size(), mission_stats.pois_without_viewpoint,
      size_t{mission_stats.viewpoint_entries}, inst.vertex_count, edges.size(),
      std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count(),
      sight.triangle_count());
  std::printf(
      "onboard tour from vertex %u: cost %.3f m, %zu stops, %zu walk vertices, %s in %.2f ms, covered %u/%u "
      "POIs (%u unreachable)\n",
      root, tour.cost, tour.stops.size(), tour.walk.size(), planners::tour_outcome_name(tour.outcome),
      tour_ms, tour.groups_covered, tour.groups_total, tour.groups_unreachable);
  svg_to_png_or_warn(prefix + "_top");
  svg_to_png_or_warn(prefix + "_side");
  return 0;
}

}  // namespace xd::tool
