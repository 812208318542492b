// xdtool tour: the onboard covering tour against Held-Karp and the CBC MILP on an IRIS instance.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/host/cli.h"
#include "xd/inspect/exact_tour.h"
#include "xd/inspect/inputs.h"
#include "xd/inspect/iris.h"
#include "xd/inspect/output_file.h"
#include "xd/planners/covering_tour.h"

namespace xd::tool {
namespace {

struct TourOptions {
  std::string iris, poi_list, json;
  uint64_t pois = 0, seed = 0, root = 0, budget_ms = 0, rounds = 2000, milp_log = 0;
  double milp_timeout_s = 60.0, hk_max_work = 4e8;
};

void add_options(CLI::App& app, TourOptions* o) {
  app.description(
      "Solves the graph inspection problem on an IRIS instance (PREFIX_vertex, PREFIX_edge,\n"
      "PREFIX_conf): the cheapest closed walk from V visiting one viewpoint of every POI.\n"
      "  onboard: planners/ CoveringTourSolver under a B ms budget (no heap after configure):\n"
      "           local search, then up to R ruin-and-recreate rounds\n"
      "  exact:   Held-Karp over the POI groups when 2^G * C^2 <= W\n"
      "  MILP:    the Graph-IP single-commodity-flow MILP on CBC, warm-started with the onboard\n"
      "           tour, for T seconds (0 skips it)\n"
      "--pois N keeps a seeded random subset of N POIs, --poi-list reads POI ids one a line\n"
      "(each once: a repeated id is refused); without either all POIs count.\n"
      "The files are read through the bounded reader: a FIFO, device or directory is refused, as\n"
      "is an IRIS file over 256 MiB or a POI list over 16 MiB. --json is created first (a bad\n"
      "path fails at once) and written atomically at the end; keys without a value are null:\n"
      "held_karp_cost when Held-Karp was skipped, the milp_* keys without --milp-timeout-s,\n"
      "milp_cost and milp_gap without a MILP solution, milp_bound and milp_gap when CBC proved\n"
      "no bound (neither the root LP nor the search).");
  app.add_option("--iris", o->iris, "the instance's PREFIX")->required();
  CLI::Option* pois = app.add_option("--pois", o->pois, "a seeded random subset of N POIs (default: all)")
                          ->transform(cli::integer(1, UINT32_MAX));
  app.add_option("--seed", o->seed, "seed of the --pois subset")
      ->transform(cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--poi-list", o->poi_list, "a file of POI ids, one a line")->excludes(pois);
  app.add_option("--root", o->root, "the tour's start vertex V")
      ->transform(cli::integer(0, UINT32_MAX))
      ->required();
  app.add_option("--budget-ms", o->budget_ms, "the onboard solver's budget B")
      ->transform(cli::integer(1, 3600000))
      ->required();
  app.add_option("--rounds", o->rounds, "ruin-and-recreate rounds R at most")
      ->transform(cli::integer(0, 10000000))
      ->capture_default_str();
  app.add_option("--milp-timeout-s", o->milp_timeout_s, "the MILP's time T (0 skips it)")
      ->check(cli::real(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--hk-max-work", o->hk_max_work, "Held-Karp runs when 2^G * C^2 <= W")
      ->check(cli::real(0.0, 1e18))
      ->capture_default_str();
  app.add_option("--milp-log", o->milp_log, "CBC's log level")
      ->transform(cli::integer(0, 4))
      ->capture_default_str();
  app.add_option("--json", o->json, "write the results as JSON (null where no value exists)")->required();
}

constexpr size_t kMaxPoiListBytes = size_t{16} << 20;

}  // namespace

int run_tour(int argc, char** argv) {
  TourOptions opt;
  const int parsed = cli::parse_command(
      "tour", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  const char* prefix = opt.iris.c_str();
  const char* json_path = opt.json.c_str();
  const uint64_t root = opt.root, budget_ms = opt.budget_ms, pois_n = opt.pois, seed = opt.seed;
  const uint64_t rounds = opt.rounds;
  const double milp_timeout_s = opt.milp_timeout_s, hk_max_work = opt.hk_max_work;
  std::string error;
  inspect::AtomicOutputFile json_file;
  if (!json_file.open(json_path, &error)) {
    std::fprintf(stderr, "tour: --json %s\n", error.c_str());
    return 1;
  }
  inspect::IrisInstance inst;
  if (inspect::read_iris(prefix, &inst, &error) != Status::kOk) {
    std::fprintf(stderr, "tour: %s\n", error.c_str());
    return 1;
  }
  if (root >= inst.vertex_count) {
    std::fprintf(stderr, "tour: --root %llu is not a vertex (the instance has %u)\n",
                 static_cast<unsigned long long>(root), inst.vertex_count);
    return 2;
  }
  std::vector<uint32_t> pois;
  if (pois_n != 0) {  // given: at least 1
    pois = inspect::random_pois(inst, static_cast<uint32_t>(pois_n), seed);
  } else if (!opt.poi_list.empty()) {
    std::vector<uint8_t> bytes;
    const std::string why = host::read_whole_file(opt.poi_list, kMaxPoiListBytes, &bytes);
    if (!why.empty()) {
      std::fprintf(stderr, "tour: --poi-list %s\n", why.c_str());
      return 2;
    }
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (!inspect::parse_poi_id_list(text, inst.poi_count, &pois, &error)) {
      std::fprintf(stderr, "tour: %s: %s\n", opt.poi_list.c_str(), error.c_str());
      return 2;
    }
  } else {
    pois = inspect::all_pois(inst);
  }
  if (pois.empty()) {
    std::fprintf(stderr, "tour: the instance has no POIs\n");
    return 1;
  }
  const inspect::GroupSet groups = inspect::groups_for_pois(inst, pois);
  const planners::CostGraph graph = inst.graph();
  // Onboard solver: configure (allocates the arena once), then the bounded call.
  const planners::TourLimits limits{inst.vertex_count, static_cast<uint32_t>(pois.size()),
                                    static_cast<uint32_t>(groups.members.size()) + 1,
                                    4 * inst.vertex_count + 4 * static_cast<uint32_t>(pois.size()) + 8};
  std::vector<uint8_t> arena_buffer(planners::CoveringTourSolver::arena_bytes(limits));
  Arena arena(arena_buffer.data(), arena_buffer.size());
  planners::CoveringTourSolver solver;
  if (solver.configure(limits, arena) != Status::kOk) {
    std::fprintf(stderr, "tour: solver configure failed\n");
    return 1;
  }
  arena.seal();
  hal::PosixClock clock;
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline::after(clock, budget_ms * 1000);
  planners::TourOptions tour_options;
  tour_options.perturbation_rounds = static_cast<uint32_t>(rounds);
  planners::TourResult onboard;
  const uint64_t t0 = clock.now_us();
  const Status s =
      solver.solve(graph, groups.view(), static_cast<uint32_t>(root), budget, &onboard, tour_options);
  const double onboard_ms = static_cast<double>(clock.now_us() - t0) / 1000.0;
  if (s != Status::kOk) {
    std::fprintf(stderr, "tour: onboard solver failed: %s\n", status_name(s));
    return 1;
  }
  std::vector<uint32_t> walk(onboard.walk.begin(), onboard.walk.end());
  double walk_cost = 0.0;
  std::string why;
  if (walk.size() > 1 &&
      !inspect::check_closed_walk(graph, walk, static_cast<uint32_t>(root), &walk_cost, &why)) {
    std::fprintf(stderr, "tour: onboard walk invalid: %s\n", why.c_str());
    return 1;
  }
  // Held-Karp when small enough.
  inspect::ExactTour exact;
  const auto t1 = std::chrono::steady_clock::now();
  const Status hk =
      inspect::held_karp_tour(graph, groups.view(), static_cast<uint32_t>(root), hk_max_work, &exact);
  const double hk_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  inspect::MilpResult milp;
  const bool run_milp = milp_timeout_s > 0.0;
  if (run_milp) {
    inspect::MilpOptions options;
    options.timeout_s = milp_timeout_s;
    options.log_level = static_cast<int>(opt.milp_log);
    options.warm_walk = walk.size() > 1 ? walk : std::vector<uint32_t>{};
    if (inspect::solve_scf_milp(graph, groups.view(), static_cast<uint32_t>(root), options, &milp) !=
        Status::kOk) {
      std::fprintf(stderr, "tour: MILP setup failed\n");
      return 1;
    }
  }
  const double covered = onboard.covered_fraction();
  std::printf("instance %s: %u vertices, %zu edges, %zu POIs (%u unreachable from root %llu)\n", prefix,
              inst.vertex_count, inst.undirected_edge_count(), pois.size(), onboard.groups_unreachable,
              static_cast<unsigned long long>(root));
  std::printf("%-10s %12s %12s %10s  %s\n", "solver", "cost", "bound", "time", "notes");
  std::printf(
      "%-10s %12.4f %12s %8.2fms  %s, %u stops, %u Dijkstras, %u moves, %u/%u rounds improved, "
      "covered %.1f %%\n",
      "onboard", onboard.cost, "-", onboard_ms, planners::tour_outcome_name(onboard.outcome),
      static_cast<uint32_t>(onboard.stops.size()), onboard.dijkstra_runs, onboard.improving_moves,
      onboard.improving_rounds, onboard.perturbation_rounds, 100 * covered);
  if (hk == Status::kOk) {
    std::printf("%-10s %12.4f %12.4f %9.2fs  exact over %u candidates; onboard %+.2f %%\n", "held-karp",
                exact.cost, exact.cost, hk_s, exact.candidates,
                exact.cost > 0 ? 100.0 * (onboard.cost / exact.cost - 1.0) : 0.0);
  } else {
    std::printf("%-10s %12s %12s %10s  skipped: 2^G C^2 above --hk-max-work or 2^G C above 2.5e7\n",
                "held-karp", "-", "-", "-");
  }
  if (run_milp) {
    std::printf("%-10s %12s %12s %10s  root LP %s in %.1f s (value %.4f)\n", "milp", "", "", "",
                milp.root_lp_solved ? "solved" : "NOT solved", milp.root_lp_s, milp.root_lp_value);
    char bound[32] = "none", gap[32] = "-";
    if (milp.has_bound) std::snprintf(bound, sizeof bound, "%.4f", milp.bound);
    if (milp.has_bound && milp.has_solution) std::snprintf(gap, sizeof gap, "%.2f %%", 100 * milp.gap);
    std::printf("%-10s %12s %12s %9.2fs  %s, gap %s, warm start %s%s%s\n", "milp",
                milp.has_solution ? std::to_string(milp.cost).c_str() : "none", bound, milp.seconds,
                milp.proven_optimal ? "optimal" : "time limit", gap,
                milp.warm_start_accepted ? "used" : "not used", milp.note.empty() ? "" : ": ",
                milp.note.c_str());
  }
  using Json = nlohmann::ordered_json;  // the keys in the order below
  const auto null_unless = [](bool valid, double x) { return valid ? Json(x) : Json(); };
  const Json out = {{"instance", opt.iris},
                    {"vertices", inst.vertex_count},
                    {"edges", inst.undirected_edge_count()},
                    {"pois", pois.size()},
                    {"root", root},
                    {"budget_ms", budget_ms},
                    {"onboard_rounds", onboard.perturbation_rounds},
                    {"onboard_cost", onboard.cost},
                    {"onboard_ms", onboard_ms},
                    {"onboard_outcome", planners::tour_outcome_name(onboard.outcome)},
                    {"covered_fraction", covered},
                    {"groups_unreachable", onboard.groups_unreachable},
                    {"held_karp_cost", null_unless(hk == Status::kOk, exact.cost)},
                    {"milp_cost", null_unless(run_milp && milp.has_solution, milp.cost)},
                    {"milp_bound", null_unless(run_milp && milp.has_bound, milp.bound)},
                    {"milp_gap", null_unless(run_milp && milp.has_solution && milp.has_bound, milp.gap)},
                    {"milp_optimal", run_milp ? Json(milp.proven_optimal) : Json()},
                    {"milp_s", null_unless(run_milp, milp.seconds)},
                    {"milp_root_lp_s", null_unless(run_milp, milp.root_lp_s)},
                    {"milp_warm_start", run_milp ? Json(milp.warm_start_accepted) : Json()}};
  // dump() throws on invalid UTF-8 (a path is bytes): replace such bytes instead.
  if (!json_file.commit(out.dump(2, ' ', false, Json::error_handler_t::replace) + "\n", &error)) {
    std::fprintf(stderr, "tour: --json %s\n", error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace xd::tool
