// xdtool bench --pack P: per-stage latency of the onboard plan call on one core, and in the
// same run the int8/float ratio and the xdiffuser (1 sample) / cd (40 samples) ratio.
#include <sched.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "xd/host/cli.h"
#include "closed_loop.h"
#include "commands.h"
#include "eval_common.h"
#include "graph_search_bench.h"
#include "xd/hal/posix_clock.h"
#include "xd/rtcore/random.h"
#include "xd/sim/tasks.h"

namespace xd::tool {
namespace {

struct StageSamples {
  std::vector<uint64_t> validate, insert, search, waypoints, denoise, total;
  void add(const planners::PlanStats& s) {
    validate.push_back(s.validate_us);
    insert.push_back(s.insert_us);
    search.push_back(s.search_us);
    waypoints.push_back(s.waypoints_us);
    denoise.push_back(s.denoise_us);
    total.push_back(s.total_us);
  }
};

void print_row(const char* name, const std::vector<uint64_t>& v) {
  std::printf("  %-10s p50 %9.3f ms   p99 %9.3f ms   max %9.3f ms\n", name, eval::percentile(v, 50) / 1000.0,
              eval::percentile(v, 99) / 1000.0, eval::percentile(v, 100) / 1000.0);
}

// Plans every problem `repeats` times with the request template; collects stage times.
StageSamples run(planners::Planner& planner, const std::vector<sim::Problem>& problems, planners::PlanRequest request,
                 uint32_t repeats, uint32_t* failures) {
  StageSamples samples;
  for (uint32_t r = 0; r < repeats; ++r) {
    for (size_t i = 0; i < problems.size(); ++i) {
      request.start[0] = problems[i].start.x;
      request.start[1] = problems[i].start.y;
      request.goal[0] = problems[i].goal.x;
      request.goal[1] = problems[i].goal.y;
      request.seed = r * 1000 + i;
      planners::Plan plan;
      if (planner.plan(request, Budget{}, &plan) != Status::kOk || plan.steps == 0) ++*failures;
      samples.add(plan.stats);
    }
  }
  return samples;
}

}  // namespace

int run_plan_bench(int argc, char** argv) {
  CLI::App app("", "bench");
  app.description(
      "Plans the 5 OGBench tasks with the onboard planner on one core and prints each stage's latency,\n"
      "the float/int8 and cd/xdiffuser time ratios, the pack's memory and the route search against\n"
      "Boost Graph Library's Dijkstra. Without --pack: the kernel benchmarks (xdtool bench --help).");
  std::string pack_arg;
  uint64_t repeats = 4, cd_candidates = 40;
  app.add_option("--pack", pack_arg, "planner pack (.xdp)")->required();
  app.add_option("--repeats", repeats, "plans per problem")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--cd-candidates", cd_candidates, "samples per cd plan")
      ->transform(cli::integer(1, 1024))
      ->capture_default_str();
  int exit_code = 0;
  if (!cli::parse(app, argc, argv, &exit_code)) return exit_code;
  const char* pack_path = pack_arg.c_str();
  // One core: the planner is single-threaded; pinning keeps the scheduler from moving it.
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(sched_getcpu() < 0 ? 0 : sched_getcpu(), &set);
  (void)sched_setaffinity(0, sizeof(set), &set);

  hal::PosixClock clock;
  planners::PlannerConfig config;
  config.max_candidates = static_cast<uint32_t>(cd_candidates);
  config.float_from_int8 = true;  // packs without float weights: the float path on dequantized int8
  config.batch_segments = true;   // one denoiser call per DDIM step (same plans), for both precisions
  eval::LoadedPlanner loaded;
  const std::string err = eval::load_planner(pack_path, config, &clock, &loaded);
  if (!err.empty()) {
    std::fprintf(stderr, "bench: %s\n", err.c_str());
    return 1;
  }
  std::vector<sim::Problem> problems;
  for (int task = 1; task <= sim::kTaskCount; ++task) {
    for (uint64_t e = 0; e < 4; ++e) {
      Pcg32 rng(task * 31 + e, 0xbe7c);
      sim::Problem p;
      (void)sim::sample_task_problem(loaded.maze, task, rng, &p);
      problems.push_back(p);
    }
  }
  planners::PlanRequest request;
  request.link_k = loaded.planner.pack().meta().graph_k;
  uint32_t failures = 0;
  // Warm-up: caches and page faults out of the figures.
  (void)run(loaded.planner, problems, request, 1, &failures);
  failures = 0;

  const StageSamples int8 = run(loaded.planner, problems, request, static_cast<uint32_t>(repeats), &failures);
  // The float path: the pack's float weights, or the int8 ones dequantized at configure (same
  // shapes, so the speed comparison is fair; the float GEMV runs AVX2 + FMA where the CPU has it).
  const bool pack_float = loaded.planner.pack().denoiser_info().has_float_weights &&
                          loaded.planner.pack().tdr_info().has_float_weights;
  planners::PlanRequest float_request = request;
  float_request.precision = planners::Precision::kFloat;
  uint32_t float_failures = 0;
  const StageSamples fp =
      run(loaded.planner, problems, float_request, static_cast<uint32_t>(repeats), &float_failures);
  planners::PlanRequest cd_request = request;
  cd_request.method = planners::Method::kCompositionalDiffusion;
  cd_request.candidates = static_cast<uint32_t>(cd_candidates);
  uint32_t cd_failures = 0;
  const std::vector<sim::Problem> few(problems.begin(), problems.begin() + sim::kTaskCount);
  const StageSamples cd = run(loaded.planner, few, cd_request, 1, &cd_failures);

  const planners::PackMeta& m = loaded.planner.pack().meta();
  std::printf("bench %s (%s), one core, %zu plans per configuration\n", pack_path, m.env, int8.total.size());
  std::printf("xdiffuser, int8, 1 sample, K=%u, %u DDIM steps:\n", m.default_segments_k, m.default_ddim_steps);
  print_row("validate", int8.validate);
  print_row("insert", int8.insert);
  print_row("search", int8.search);
  print_row("waypoints", int8.waypoints);
  print_row("denoise", int8.denoise);
  print_row("total", int8.total);
  std::printf("xdiffuser, float (%s weights, same networks):\n",
              pack_float ? "the pack's float" : "dequantized int8");
  print_row("denoise", fp.denoise);
  print_row("total", fp.total);
  std::printf("cd, int8, %llu samples (CompDiffuser's best-of-N), %zu plans:\n",
              static_cast<unsigned long long>(cd_candidates), cd.total.size());
  print_row("total", cd.total);
  const double t_int8 = eval::percentile(int8.total, 50), t_float = eval::percentile(fp.total, 50);
  const double t_cd = eval::percentile(cd.total, 50);
  std::printf("ratios (p50, same run):\n");
  std::printf("  float / int8 plan time           %.2fx\n", t_int8 > 0 ? t_float / t_int8 : 0.0);
  std::printf("  float / int8 denoise time        %.2fx\n",
              eval::percentile(int8.denoise, 50) > 0
                  ? eval::percentile(fp.denoise, 50) / eval::percentile(int8.denoise, 50)
                  : 0.0);
  std::printf("  cd(N=%llu) / xdiffuser(N=1) time  %.2fx\n", static_cast<unsigned long long>(cd_candidates),
              t_int8 > 0 ? t_cd / t_int8 : 0.0);
  std::printf("memory: pack %zu bytes, arena %zu bytes (high water %zu) for max %llu candidates\n",
              loaded.pack_bytes.size(), loaded.arena->capacity_bytes(), loaded.arena->high_water_bytes(),
              static_cast<unsigned long long>(cd_candidates));
  size_t one_sample = 0;
  planners::PlannerConfig small = config;
  small.max_candidates = 1;
  small.float_from_int8 = false;
  small.batch_segments = false;
  if (planners::Planner::arena_bytes(ByteSpan(loaded.pack_bytes.data(), loaded.pack_bytes.size()), small,
                                     &one_sample) == Status::kOk) {
    std::printf("        arena for 1 candidate (the onboard xdiffuser setting): %zu bytes\n", one_sample);
  }
  // The route search against BGL's Dijkstra: same graph, same virtual links, same problems.
  std::vector<GraphSearchQuery> queries;
  for (const sim::Problem& p : problems) {
    GraphSearchQuery q;
    q.start[0] = p.start.x;
    q.start[1] = p.start.y;
    q.goal[0] = p.goal.x;
    q.goal[1] = p.goal.y;
    queries.push_back(q);
  }
  GraphSearchComparison graph;
  const std::string graph_err = compare_route_search_with_bgl(loaded.planner.pack(), queries, 3, &graph);
  if (graph_err.empty()) {
    const std::vector<uint64_t> ours(graph.ours_us.begin(), graph.ours_us.end());
    const std::vector<uint64_t> bgl(graph.bgl_us.begin(), graph.bgl_us.end());
    const double ours_p50 = eval::percentile(ours, 50), bgl_p50 = eval::percentile(bgl, 50);
    std::printf("route search vs Boost Graph Library Dijkstra (same graph, links and %u queries, best of 3):\n",
                graph.queries);
    std::printf("  xdiffuser kNN + A*   p50 %9.3f ms   p99 %9.3f ms\n", ours_p50 / 1000.0,
                eval::percentile(ours, 99) / 1000.0);
    std::printf("  BGL kNN + Dijkstra   p50 %9.3f ms   p99 %9.3f ms\n", bgl_p50 / 1000.0,
                eval::percentile(bgl, 99) / 1000.0);
    const std::vector<uint64_t> dijkstra(graph.bgl_dijkstra_us.begin(), graph.bgl_dijkstra_us.end());
    std::printf("  of which BGL Dijkstra p50 %9.3f ms (its kNN: brute force in double)\n",
                eval::percentile(dijkstra, 50) / 1000.0);
    std::printf("  BGL / xdiffuser search time      %.2fx   (route costs agree on %u of %u)\n",
                ours_p50 > 0 ? bgl_p50 / ours_p50 : 0.0, graph.costs_agree, graph.queries);
  } else {
    std::printf("route search vs BGL: %s\n", graph_err.c_str());
  }
  if (failures + float_failures + cd_failures > 0) {
    std::printf("note: %u plans had no trajectory (outcomes other than exact/approximate)\n",
                failures + float_failures + cd_failures);
  }
  return 0;
}

}  // namespace xd::tool
