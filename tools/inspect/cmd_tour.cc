// xdtool tour: the onboard covering tour against Held-Karp and the CBC MILP on an IRIS instance.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cli_args.h"
#include "commands.h"
#include "xd/inspect/exact_tour.h"
#include "xd/inspect/iris.h"
#include "xd/planners/covering_tour.h"

namespace xd::tool {
namespace {

class SteadyClock final : public Clock {
 public:
  uint64_t now_us() const override {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
  }
};

void print_usage() {
  std::printf(
      "usage: xdtool tour --iris PREFIX [--pois N --seed S | --poi-list FILE] --root V --budget-ms B\n"
      "                   [--milp-timeout-s T] [--hk-max-work W] --json OUT\n\n"
      "Solves the graph inspection problem on an IRIS instance (PREFIX_vertex, PREFIX_edge,\n"
      "PREFIX_conf): the cheapest closed walk from V visiting one viewpoint of every POI.\n"
      "  onboard: planners/ CoveringTourSolver under a B ms budget (no heap after configure)\n"
      "  exact:   Held-Karp over the POI groups when 2^G * C^2 <= W (default 4e8)\n"
      "  MILP:    the Graph-IP single-commodity-flow MILP on CBC, warm-started with the onboard\n"
      "           tour, for T seconds (default 60; 0 skips it)\n"
      "--pois N keeps a seeded random subset of N POIs, --poi-list reads POI ids one a line;\n"
      "without either all POIs count.\n");
}

std::string json_number(double v, bool valid) {
  if (!valid) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

}  // namespace

int run_tour(int argc, char** argv) {
  if (arg_flag(argc, argv, "--help") || arg_flag(argc, argv, "-h")) {
    print_usage();
    return 0;
  }
  static const char* const kKnown[] = {"--iris", "--pois", "--seed", "--poi-list", "--root", "--budget-ms",
                                       "--milp-timeout-s", "--hk-max-work", "--json", nullptr};
  if (!args_known(argc, argv, kKnown, "tour")) return 2;
  const char* prefix = arg_value(argc, argv, "--iris");
  const char* json_path = arg_value(argc, argv, "--json");
  uint64_t root = 0, budget_ms = 0, pois_n = 0, seed = 0;
  if (prefix == nullptr || json_path == nullptr) {
    std::fprintf(stderr, "tour: --iris PREFIX and --json OUT are required\n");
    return 2;
  }
  if (!parse_u64(arg_value(argc, argv, "--root"), &root) || !parse_u64(arg_value(argc, argv, "--budget-ms"), &budget_ms) ||
      budget_ms == 0 || budget_ms > 3600000) {
    std::fprintf(stderr, "tour: --root V and --budget-ms B (1..3600000) are required\n");
    return 2;
  }
  double milp_timeout_s = 60.0, hk_max_work = 4e8;
  if (const char* t = arg_value(argc, argv, "--milp-timeout-s")) {
    char* end = nullptr;
    milp_timeout_s = std::strtod(t, &end);
    if (*end != '\0' || !(milp_timeout_s >= 0.0 && milp_timeout_s <= 86400.0)) {
      std::fprintf(stderr, "tour: --milp-timeout-s must be in [0, 86400]\n");
      return 2;
    }
  }
  if (const char* w = arg_value(argc, argv, "--hk-max-work")) {
    char* end = nullptr;
    hk_max_work = std::strtod(w, &end);
    if (*end != '\0' || !(hk_max_work >= 0.0)) {
      std::fprintf(stderr, "tour: --hk-max-work must be a non-negative number\n");
      return 2;
    }
  }
  inspect::IrisInstance inst;
  std::string error;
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
  const char* poi_list = arg_value(argc, argv, "--poi-list");
  if (const char* n = arg_value(argc, argv, "--pois")) {
    if (poi_list != nullptr || !parse_u64(n, &pois_n) || pois_n == 0 || !parse_u64(arg_value(argc, argv, "--seed", "0"), &seed)) {
      std::fprintf(stderr, "tour: --pois N (>= 1) with --seed S, or --poi-list FILE, not both\n");
      return 2;
    }
    pois = inspect::random_pois(inst, static_cast<uint32_t>(pois_n), seed);
  } else if (poi_list != nullptr) {
    std::ifstream in(poi_list);
    uint64_t id = 0;
    for (std::string tok; in >> tok;) {
      if (!parse_u64(tok.c_str(), &id) || id >= inst.poi_count) {
        std::fprintf(stderr, "tour: %s: '%s' is not a POI id of this instance (0..%u)\n", poi_list, tok.c_str(),
                     inst.poi_count ? inst.poi_count - 1 : 0);
        return 2;
      }
      pois.push_back(static_cast<uint32_t>(id));
    }
    if (!in.eof() || pois.empty()) {
      std::fprintf(stderr, "tour: cannot read POI ids from %s\n", poi_list);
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
  SteadyClock clock;
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline::after(clock, budget_ms * 1000);
  planners::TourResult onboard;
  const uint64_t t0 = clock.now_us();
  const Status s = solver.solve(graph, groups.view(), static_cast<uint32_t>(root), budget, &onboard);
  const double onboard_ms = static_cast<double>(clock.now_us() - t0) / 1000.0;
  if (s != Status::kOk) {
    std::fprintf(stderr, "tour: onboard solver failed: %s\n", status_name(s));
    return 1;
  }
  std::vector<uint32_t> walk(onboard.walk.begin(), onboard.walk.end());
  double walk_cost = 0.0;
  std::string why;
  if (walk.size() > 1 && !inspect::check_closed_walk(graph, walk, static_cast<uint32_t>(root), &walk_cost, &why)) {
    std::fprintf(stderr, "tour: onboard walk invalid: %s\n", why.c_str());
    return 1;
  }
  // Held-Karp when small enough.
  inspect::ExactTour exact;
  const auto t1 = std::chrono::steady_clock::now();
  const Status hk = inspect::held_karp_tour(graph, groups.view(), static_cast<uint32_t>(root), hk_max_work, &exact);
  const double hk_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  inspect::MilpResult milp;
  const bool run_milp = milp_timeout_s > 0.0;
  if (run_milp) {
    inspect::MilpOptions options;
    options.timeout_s = milp_timeout_s;
    options.warm_walk = walk.size() > 1 ? walk : std::vector<uint32_t>{};
    if (inspect::solve_scf_milp(graph, groups.view(), static_cast<uint32_t>(root), options, &milp) != Status::kOk) {
      std::fprintf(stderr, "tour: MILP setup failed\n");
      return 1;
    }
  }
  const double covered = onboard.covered_fraction();
  std::printf("instance %s: %u vertices, %zu edges, %zu POIs (%u unreachable from root %llu)\n", prefix,
              inst.vertex_count, inst.undirected_edge_count(), pois.size(), onboard.groups_unreachable,
              static_cast<unsigned long long>(root));
  std::printf("%-10s %12s %12s %10s  %s\n", "solver", "cost", "bound", "time", "notes");
  std::printf("%-10s %12.4f %12s %8.2fms  %s, %u stops, %u Dijkstras, %u moves, covered %.1f %%\n", "onboard",
              onboard.cost, "-", onboard_ms, planners::tour_outcome_name(onboard.outcome),
              static_cast<uint32_t>(onboard.stops.size()), onboard.dijkstra_runs, onboard.improving_moves, 100 * covered);
  if (hk == Status::kOk) {
    std::printf("%-10s %12.4f %12.4f %9.2fs  exact over %u candidates; onboard +%.2f %%\n", "held-karp", exact.cost,
                exact.cost, hk_s, exact.candidates, exact.cost > 0 ? 100.0 * (onboard.cost / exact.cost - 1.0) : 0.0);
  } else {
    std::printf("%-10s %12s %12s %10s  skipped: 2^G C^2 above --hk-max-work\n", "held-karp", "-", "-", "-");
  }
  if (run_milp) {
    std::printf("%-10s %12s %12.4f %9.2fs  %s, gap %.2f %%, warm start %s%s%s\n", "milp",
                milp.has_solution ? std::to_string(milp.cost).c_str() : "none", milp.bound, milp.seconds,
                milp.proven_optimal ? "optimal" : "time limit", 100 * milp.gap, milp.warm_start_accepted ? "used" : "not used",
                milp.note.empty() ? "" : ": ", milp.note.c_str());
  }
  FILE* f = std::fopen(json_path, "w");
  if (f == nullptr) {
    std::fprintf(stderr, "tour: cannot write %s\n", json_path);
    return 1;
  }
  std::fprintf(f,
               "{\n  \"instance\": \"%s\",\n  \"vertices\": %u,\n  \"edges\": %zu,\n  \"pois\": %zu,\n  \"root\": %llu,\n"
               "  \"budget_ms\": %llu,\n  \"onboard_cost\": %s,\n  \"onboard_ms\": %s,\n  \"onboard_outcome\": \"%s\",\n"
               "  \"covered_fraction\": %s,\n  \"groups_unreachable\": %u,\n  \"held_karp_cost\": %s,\n"
               "  \"milp_cost\": %s,\n  \"milp_bound\": %s,\n  \"milp_gap\": %s,\n  \"milp_optimal\": %s,\n"
               "  \"milp_s\": %s,\n  \"milp_warm_start\": %s\n}\n",
               prefix, inst.vertex_count, inst.undirected_edge_count(), pois.size(), static_cast<unsigned long long>(root),
               static_cast<unsigned long long>(budget_ms), json_number(onboard.cost, true).c_str(),
               json_number(onboard_ms, true).c_str(), planners::tour_outcome_name(onboard.outcome),
               json_number(covered, true).c_str(), onboard.groups_unreachable, json_number(exact.cost, hk == Status::kOk).c_str(),
               json_number(milp.cost, run_milp && milp.has_solution).c_str(), json_number(milp.bound, run_milp).c_str(),
               json_number(milp.gap, run_milp && milp.has_solution).c_str(),
               run_milp ? (milp.proven_optimal ? "true" : "false") : "null", json_number(milp.seconds, run_milp).c_str(),
               run_milp ? (milp.warm_start_accepted ? "true" : "false") : "null");
  std::fclose(f);
  return 0;
}

}  // namespace xd::tool
