// xdtool eval: closed-loop evaluation of a planner pack in the Box2D maze, the way the paper
// evaluates (5 OGBench tasks x episodes x seeds, success within 1 m in 1000 steps).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cli_args.h"
#include "closed_loop.h"
#include "commands.h"
#include "eval_common.h"
#include "xd/hal/posix_clock.h"
#include "xd/rtcore/random.h"
#include "xd/sim/problems_json.h"
#include "xd/sim/svg_plot.h"
#include "xd/sim/tasks.h"

namespace xd::tool {
namespace {

const char* const kKnown[] = {"--pack", "--problems", "--tasks", "--method", "--seeds", "--episodes", "--json",
                              "--svg", "--precision", "--candidates", "--ddim-steps", "--guidance", "--segments",
                              "--max-replans", "--deadline-ms", "--prev-chunk", "--batch-segments", "--horizon",
                              "--steps-per-tdr", "--quiet", nullptr};

void usage() {
  std::printf(
      "usage: xdtool eval --pack FILE (--problems FILE.json | --tasks) [options]\n\n"
      "Plans with the onboard planner and executes in the Box2D maze (PD tracking, one env step\n"
      "per plan state, success within 1.0 m of the goal in 1000 steps).\n\n"
      "  --method M        xdiffuser (default) | cd (compositional diffusion, no graph) | graph\n"
      "  --tasks           the 5 OGBench tasks with +-1 m start/goal noise\n"
      "  --episodes N      episodes per task per seed with --tasks (default 20)\n"
      "  --seeds S         number of seeds 0..S-1 (default 5); mean +- std over seeds\n"
      "  --json OUT        write the results as JSON\n"
      "  --svg DIR         write one picture per task (seed 0, episode 0): planned vs executed,\n"
      "                    as SVG and, when rsvg-convert is installed, PNG\n"
      "  --precision P     int8 (default) | float\n"
      "  --candidates N    samples per plan (default 1; cd: 40 as CompDiffuser)\n"
      "  --ddim-steps N    DDIM steps (default: the pack's)\n"
      "  --guidance G      waypoint guidance scale in [0, 1] (default 0.8)\n"
      "  --segments K      segments (default: the pack's K)\n"
      "  --max-replans N   replans per episode (default: 10 giant, 0 otherwise, as CompDiffuser)\n"
      "  --deadline-ms D   count plan calls slower than D ms (default 50)\n"
      "  --batch-segments B on (default: one network call per DDIM step for all K segments,\n"
      "                    the same plans) | off (K calls)\n"
      "  --prev-chunk P    before (default: the previous segment's x_t before its update) |\n"
      "                    updated (its x_{t-1}, CompDiffuser's Gauss-Seidel order)\n"
      "  --horizon H       fixed (default: waypoints dilated over K segments) | adaptive\n"
      "                    (horizon = steps-per-tdr x route cost, K = the fewest segments)\n"
      "  --steps-per-tdr C env steps per TDR unit for --horizon adaptive (default 1)\n"
      "  --quiet           no progress bar\n");
}

struct Episode {
  int seed = 0;
  int task = 0;
  sim::Problem problem;
  eval::EpisodeResult result;
};

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}
double std_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / v.size());
}

}  // namespace

int run_eval(int argc, char** argv) {
  if (arg_flag(argc, argv, "--help")) {
    usage();
    return 0;
  }
  if (!args_known(argc, argv, kKnown, "eval")) return 2;
  const char* pack_path = arg_value(argc, argv, "--pack");
  const char* problems_path = arg_value(argc, argv, "--problems");
  const bool tasks = arg_flag(argc, argv, "--tasks");
  if (pack_path == nullptr || (problems_path == nullptr) == !tasks) {
    std::fprintf(stderr, "eval: need --pack and exactly one of --problems / --tasks (see --help)\n");
    return 2;
  }
  planners::Method method = planners::Method::kXDiffuser;
  if (!eval::parse_method(arg_value(argc, argv, "--method", "xdiffuser"), &method)) {
    std::fprintf(stderr, "eval: --method must be xdiffuser, cd or graph\n");
    return 2;
  }
  uint64_t seeds = 5, episodes = 20, candidates = method == planners::Method::kCompositionalDiffusion ? 40 : 1;
  uint64_t ddim_steps = 0, segments = 0, deadline_ms = 50, max_replans = UINT64_MAX;
  if (!parse_u64(arg_value(argc, argv, "--seeds", "5"), &seeds) || seeds == 0 ||
      !parse_u64(arg_value(argc, argv, "--episodes", "20"), &episodes) || episodes == 0 ||
      (arg_value(argc, argv, "--candidates") && !parse_u64(arg_value(argc, argv, "--candidates"), &candidates)) ||
      !parse_u64(arg_value(argc, argv, "--ddim-steps", "0"), &ddim_steps) ||
      !parse_u64(arg_value(argc, argv, "--segments", "0"), &segments) ||
      !parse_u64(arg_value(argc, argv, "--deadline-ms", "50"), &deadline_ms) ||
      (arg_value(argc, argv, "--max-replans") && !parse_u64(arg_value(argc, argv, "--max-replans"), &max_replans))) {
    std::fprintf(stderr, "eval: a numeric option is malformed (see --help)\n");
    return 2;
  }
  const char* precision = arg_value(argc, argv, "--precision", "int8");
  if (std::strcmp(precision, "int8") != 0 && std::strcmp(precision, "float") != 0) {
    std::fprintf(stderr, "eval: --precision must be int8 or float\n");
    return 2;
  }
  const float guidance = static_cast<float>(std::atof(arg_value(argc, argv, "--guidance", "0.8")));

  hal::PosixClock clock;
  planners::PlannerConfig config;
  config.max_candidates = static_cast<uint32_t>(std::max<uint64_t>(candidates, 1));
  const char* batch_segments = arg_value(argc, argv, "--batch-segments", "on");
  if (std::strcmp(batch_segments, "on") != 0 && std::strcmp(batch_segments, "off") != 0) {
    std::fprintf(stderr, "eval: --batch-segments must be on or off\n");
    return 2;
  }
  config.batch_segments = std::strcmp(batch_segments, "on") == 0;
  config.float_from_int8 = std::strcmp(precision, "float") == 0;  // packs without float weights too
  eval::LoadedPlanner loaded;
  const std::string err = eval::load_planner(pack_path, config, &clock, &loaded);
  if (!err.empty()) {
    std::fprintf(stderr, "eval: %s\n", err.c_str());
    return 1;
  }
  const sim::MazeLayout& layout = sim::MazeLayout::get(loaded.maze);

  // The problems: a file, or the OGBench tasks drawn per seed.
  sim::ProblemFile file;
  if (problems_path != nullptr) {
    std::vector<uint8_t> text;
    std::string read_err = eval::read_file(problems_path, &text);
    std::string parse_err;
    if (!read_err.empty() ||
        sim::parse_problems_json(reinterpret_cast<const char*>(text.data()), text.size(), &file, &parse_err) !=
            Status::kOk) {
      std::fprintf(stderr, "eval: %s: %s\n", problems_path, read_err.empty() ? parse_err.c_str() : read_err.c_str());
      return 1;
    }
    if (file.maze != sim::maze_kind_name(loaded.maze)) {
      std::fprintf(stderr, "eval: %s is for the %s maze but the pack is for %s\n", problems_path, file.maze.c_str(),
                   loaded.planner.pack().meta().env);
      return 1;
    }
  }

  eval::EpisodeConfig ec;
  ec.request.method = method;
  ec.request.precision = std::strcmp(precision, "float") == 0 ? planners::Precision::kFloat : planners::Precision::kInt8;
  ec.request.candidates = static_cast<uint32_t>(candidates);
  ec.request.ddim_steps = static_cast<uint32_t>(ddim_steps);
  ec.request.segments = static_cast<uint32_t>(segments);
  ec.request.guidance_scale = guidance;
  ec.request.link_k = loaded.planner.pack().meta().graph_k;
  const char* prev_chunk = arg_value(argc, argv, "--prev-chunk", "before");
  if (std::strcmp(prev_chunk, "before") != 0 && std::strcmp(prev_chunk, "updated") != 0) {
    std::fprintf(stderr, "eval: --prev-chunk must be before or updated\n");
    return 2;
  }
  ec.request.prev_chunk_updated = std::strcmp(prev_chunk, "updated") == 0;
  const char* horizon = arg_value(argc, argv, "--horizon", "fixed");
  if (std::strcmp(horizon, "fixed") != 0 && std::strcmp(horizon, "adaptive") != 0) {
    std::fprintf(stderr, "eval: --horizon must be fixed or adaptive\n");
    return 2;
  }
  ec.request.horizon = std::strcmp(horizon, "adaptive") == 0 ? planners::HorizonMode::kAdaptive
                                                              : planners::HorizonMode::kFixedSegments;
  ec.request.steps_per_tdr_unit = static_cast<float>(std::atof(arg_value(argc, argv, "--steps-per-tdr", "1")));
  if (!(ec.request.steps_per_tdr_unit > 0.0f)) {
    std::fprintf(stderr, "eval: --steps-per-tdr must be > 0\n");
    return 2;
  }
  ec.max_replans = max_replans != UINT64_MAX ? static_cast<uint32_t>(max_replans)
                                             : (loaded.maze == sim::MazeKind::kGiant ? 10u : 0u);
  ec.deadline_us = deadline_ms * 1000;

  std::vector<Episode> runs;
  const uint64_t per_seed = tasks ? sim::kTaskCount * episodes : file.problems.size();
  ProgressBar bar("episodes");
  const bool quiet = arg_flag(argc, argv, "--quiet");
  for (uint64_t seed = 0; seed < seeds; ++seed) {
    for (uint64_t n = 0; n < per_seed; ++n) {
      sim::Problem problem;
      if (tasks) {
        const int task = static_cast<int>(n / episodes) + 1;
        Pcg32 rng(seed * 1000003ull + static_cast<uint64_t>(task) * 1009ull + n % episodes, 0xe7a1);
        (void)sim::sample_task_problem(loaded.maze, task, rng, &problem);
      } else {
        problem = file.problems[n];
      }
      ec.request.seed = seed * 7919ull + n;
      Episode e;
      e.seed = static_cast<int>(seed);
      e.task = problem.task;
      e.problem = problem;
      e.result = eval::run_episode(loaded.planner, layout, problem, ec, clock);
      runs.push_back(std::move(e));
      if (!quiet) bar.update(runs.size(), seeds * per_seed);
    }
  }

  // Aggregate.
  std::vector<uint64_t> latency;
  double route_cost_sum = 0, segments_sum = 0;
  uint64_t first_plans = 0;
  uint64_t heap = 0, misses = 0, successes = 0, steps_sum = 0, replans = 0;
  std::map<int, std::vector<double>> task_seed_success;  // task -> per-seed success rates
  std::map<int, uint64_t> task_episodes;
  std::vector<double> seed_success(seeds, 0.0);
  std::map<std::string, uint64_t> outcomes;
  for (const Episode& e : runs) {
    latency.insert(latency.end(), e.result.plan_latency_us.begin(), e.result.plan_latency_us.end());
    heap += e.result.heap_allocations;
    if (!e.result.plan_stats.empty()) {
      route_cost_sum += e.result.plan_stats.front().route_cost_tdr;
      segments_sum += e.result.plan_stats.front().segments;
      ++first_plans;
    }
    misses += e.result.deadline_misses;
    replans += e.result.replans;
    if (e.result.success) {
      ++successes;
      steps_sum += static_cast<uint64_t>(e.result.steps_to_goal);
      seed_success[e.seed] += 1.0 / per_seed;
    }
    ++outcomes[e.result.error.empty() ? planners::plan_outcome_name(e.result.first_outcome) : "error"];
    ++task_episodes[e.task];
  }
  for (const auto& [task, count] : task_episodes) {
    std::vector<double> rates(seeds, 0.0);
    const double per = static_cast<double>(count) / seeds;
    for (const Episode& e : runs) {
      if (e.task == task && e.result.success) rates[e.seed] += 1.0 / per;
    }
    task_seed_success[task] = rates;
  }
  const double rate = runs.empty() ? 0 : static_cast<double>(successes) / runs.size();
  const double p50 = eval::percentile(latency, 50) / 1000.0, p99 = eval::percentile(latency, 99) / 1000.0,
               pmax = eval::percentile(latency, 100) / 1000.0;

  std::printf("eval %s  method=%s precision=%s  seeds=%llu episodes=%zu\n", pack_path, planners::method_name(method),
              precision, static_cast<unsigned long long>(seeds), runs.size());
  std::printf("  success          %.1f%% +- %.1f (over seeds)\n", 100 * mean_of(seed_success), 100 * std_of(seed_success));
  for (const auto& [task, rates] : task_seed_success) {
    std::printf("  task %d           %.1f%% +- %.1f\n", task, 100 * mean_of(rates), 100 * std_of(rates));
  }
  std::printf("  steps to goal    %.1f (mean over successes)\n", successes ? double(steps_sum) / successes : 0.0);
  std::printf("  plan latency     p50 %.2f ms  p99 %.2f ms  max %.2f ms  (%zu plan calls, %llu replans)\n", p50, p99,
              pmax, latency.size(), static_cast<unsigned long long>(replans));
  std::printf("  first plans      route cost %.1f TDR units, %.2f segments (means)\n",
              first_plans ? route_cost_sum / first_plans : 0.0, first_plans ? segments_sum / first_plans : 0.0);
  std::printf("  deadline misses  %llu (> %llu ms)\n", static_cast<unsigned long long>(misses),
              static_cast<unsigned long long>(deadline_ms));
  std::printf("  heap allocations inside plan(): %llu\n", static_cast<unsigned long long>(heap));
  std::printf("  arena            %zu bytes (high water %zu)\n", loaded.arena->capacity_bytes(),
              loaded.arena->high_water_bytes());
  for (const auto& [name, count] : outcomes) std::printf("  first plan %-12s %llu\n", name.c_str(), static_cast<unsigned long long>(count));

  if (const char* json_path = arg_value(argc, argv, "--json")) {
    const std::filesystem::path parent = std::filesystem::path(json_path).parent_path();
    std::error_code dir_error;
    if (!parent.empty()) std::filesystem::create_directories(parent, dir_error);
    std::ofstream out(json_path);
    out << "{\n  \"pack\": \"" << pack_path << "\",\n  \"env\": \"" << loaded.planner.pack().meta().env
        << "\",\n  \"method\": \"" << planners::method_name(method) << "\",\n  \"precision\": \"" << precision
        << "\",\n  \"seeds\": " << seeds << ",\n  \"episodes\": " << runs.size() << ",\n  \"success_rate\": " << rate
        << ",\n  \"success_rate_mean_over_seeds\": " << mean_of(seed_success)
        << ",\n  \"success_rate_std_over_seeds\": " << std_of(seed_success)
        << ",\n  \"steps_to_goal_mean\": " << (successes ? double(steps_sum) / successes : 0.0)
        << ",\n  \"latency_ms\": {\"p50\": " << p50 << ", \"p99\": " << p99 << ", \"max\": " << pmax
        << "},\n  \"plan_calls\": " << latency.size() << ",\n  \"replans\": " << replans
        << ",\n  \"deadline_ms\": " << deadline_ms << ",\n  \"deadline_misses\": " << misses
        << ",\n  \"heap_allocations_after_configure\": " << heap
        << ",\n  \"arena_bytes\": " << loaded.arena->capacity_bytes()
        << ",\n  \"arena_high_water_bytes\": " << loaded.arena->high_water_bytes() << ",\n  \"per_task\": {";
    bool first = true;
    for (const auto& [task, rates] : task_seed_success) {
      out << (first ? "\n" : ",\n") << "    \"" << task << "\": {\"episodes\": " << task_episodes[task]
          << ", \"success_rate_mean\": " << mean_of(rates) << ", \"success_rate_std\": " << std_of(rates) << "}";
      first = false;
    }
    out << "\n  }\n}\n";
    if (!out) {
      std::fprintf(stderr, "eval: cannot write %s\n", json_path);
      return 1;
    }
  }

  if (const char* svg_dir = arg_value(argc, argv, "--svg")) {
    std::error_code ec_dir;
    std::filesystem::create_directories(svg_dir, ec_dir);
    std::map<int, bool> drawn;
    for (const Episode& e : runs) {
      if (e.seed != 0 || drawn[e.task]) continue;
      drawn[e.task] = true;
      sim::PlotScene scene;
      scene.title = std::string(loaded.planner.pack().meta().env) + "  " + planners::method_name(method) + "  task " +
                    std::to_string(e.task) + (e.result.success ? "  success" : "  failure");
      scene.paths.push_back({e.result.planned, sim::PathStyle::kPlanned, "planned"});
      scene.paths.push_back({e.result.executed, sim::PathStyle::kExecuted, "executed"});
      scene.start_goal.push_back({e.problem.start, e.problem.goal});
      const std::string path = std::string(svg_dir) + "/" + planners::method_name(method) + "-task" +
                               std::to_string(e.task) + ".svg";
      {
        std::ofstream svg(path);
        svg << sim::render_svg(layout, scene);
        if (!svg) std::fprintf(stderr, "eval: cannot write %s\n", path.c_str());
      }
      std::string why;
      const std::string png = path.substr(0, path.size() - 4) + ".png";
      if (sim::svg_to_png(path, png, &why)) {
        std::printf("  picture          %s (+ .png)\n", path.c_str());
      } else {
        std::printf("  picture          %s (no PNG: %s)\n", path.c_str(), why.c_str());
      }
    }
  }
  return 0;
}

}  // namespace xd::tool
