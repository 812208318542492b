// xdtool eval: closed-loop evaluation of a planner pack in the Box2D maze, the way the paper
// evaluates (5 OGBench tasks x episodes x seeds, success within 1 m in 1000 steps).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cli_args.h"
#include "xd/host/cli.h"
#include "car_closed_loop.h"
#include "closed_loop.h"
#include "deadline_sweep.h"
#include "commands.h"
#include "eval_common.h"
#include "eval_options.h"
#include "multi_agent_eval.h"
#include "optimal_steps.h"
#include "path_metrics.h"
#include "xd/host/atomic_file.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/rtcore/random.h"
#include "xd/sim/map_file.h"
#include "xd/sim/car_footprint.h"
#include "xd/sim/car_reference.h"
#include "xd/sim/problems_json.h"
#include "xd/sim/svg_plot.h"
#include "xd/sim/tasks.h"

namespace xd::tool {
namespace {

// Every option, with its range; CLI11 prints them in --help and names the range on an error.
struct EvalOptions {
  std::string pack, problems, json, svg, map;
  double map_cell_m = 1.0;
  bool tasks = false, quiet = false, deadline_sweep = false;
  std::string method = "xdiffuser", prev_chunk = "before", horizon = "adaptive";
  eval::SamplerOptions sampler;
  std::string batch_segments = "on", route_blocks = "on";
  uint64_t seeds = 5, episodes = 20, segments = 0, deadline_ms = 50;
  int64_t max_replans = -1;
  float steps_per_tdr = 0.0f;
};

void add_options(CLI::App& app, EvalOptions* o) {
  const planners::PlannerConfig caps;
  app.description(
      "Plans with the onboard planner and executes in the Box2D maze (or a user's map, --map): the daemon's "
      "plan follower\n"
      "(planners/plan_follower.h) drives the maze vehicle, one env step per plan state; success\n"
      "within 1.0 m of the goal in 1000 steps. Exit 1 when the pack, a problem or a write fails.\n"
      "Several agents in one world: xdtool eval --agents N --help.");
  app.add_option("--pack", o->pack, "planner pack (.xdp)")->required();
  app.add_option("--problems", o->problems, "problem file (JSON); every start and goal must be in free space");
  app.add_option(
      "--map", o->map,
      "a user's map instead of the pack's maze: FILE.yaml (ROS map_server) or FILE.map (MovingAI); "
      "needs --problems in the map's frame (docs/maps.md)");
  app.add_option("--map-cell-m", o->map_cell_m, "metres per character of a MovingAI .map file")
      ->check(cli::real(0.01, 1000.0))
      ->capture_default_str();
  app.add_flag(
      "--tasks", o->tasks,
      "the 5 OGBench tasks with +-1 m start/goal noise (car packs: and a random start heading whose body "
      "fits)");
  app.add_option(
         "--method", o->method,
         "xdiffuser | cd (compositional diffusion, no graph) | graph | graph-rs (car packs: the route's "
         "states joined by Reeds-Shepp curves)")
      ->check(CLI::IsMember({"xdiffuser", "cd", "graph", "graph-rs"}))
      ->capture_default_str();
  app.add_option("--episodes", o->episodes, "episodes per task per seed with --tasks")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--seeds", o->seeds, "number of seeds 0..S-1; mean +- std over seeds")
      ->transform(cli::integer(1, 1000))
      ->capture_default_str();
  app.add_option("--json", o->json, "write the results as JSON");
  app.add_option("--svg", o->svg, "write one picture per task (seed 0, episode 0) as SVG (+ PNG)");
  add_sampler_options(app, &o->sampler);
  app.add_option("--segments", o->segments, "segments (0: the pack's K)")
      ->transform(cli::integer(0, caps.max_segments))
      ->capture_default_str();
  app.add_option("--max-replans", o->max_replans,
                 "replans per episode (default: 10 giant and --map, 0 otherwise)")
      ->transform(cli::integer(0, 1000));
  app.add_option("--deadline-ms", o->deadline_ms, "count plan calls slower than D ms")
      ->transform(cli::integer(0, 60000))
      ->capture_default_str();
  app.add_option("--prev-chunk", o->prev_chunk,
                 "before (the previous segment's x_t before its update) | updated (its x_{t-1})")
      ->check(CLI::IsMember({"before", "updated"}))->capture_default_str();
  app.add_option("--batch-segments", o->batch_segments,
                 "on: one network call per DDIM step for all K segments (the same plans) | off: K calls")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  app.add_option("--horizon", o->horizon,
                 "adaptive (timing from the learned TDR) | fixed (the paper's dilation over K segments)")
      ->check(CLI::IsMember({"fixed", "adaptive"}))->capture_default_str();
  app.add_option("--steps-per-tdr", o->steps_per_tdr,
                 "env steps per TDR unit for --horizon adaptive (0: the pack's calibrated pace)")
      ->check(cli::real(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--route-blocks", o->route_blocks,
                 "on: a replan of a vehicle stuck at its plan's start blocks the route edge it is stuck on "
                 "(planners/edge_blocks.h) | off: replans ignore it")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_flag("--quiet", o->quiet, "no progress bar");
  app.add_flag("--deadline-sweep", o->deadline_sweep,
               "instead: plan the task problems under deadlines of 1 us .. 20 ms and report the worst "
               "overrun and the cut-short plans (docs/planner.md)");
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

// The car's outline every 10 env steps (1 s) along its executed path, orange in reverse.
void add_car_footprints(const std::vector<float>& executed_car, sim::PlotScene* scene) {
  const planners::CarModel model;
  bool labelled[2] = {false, false};
  for (size_t i = 0; i + 4 <= executed_car.size(); i += 4 * 10) {
    const float* s = &executed_car[i];
    double corners[4][2];
    sim::car_corners(model, {s[0], s[1], s[2]}, 0.0, corners);
    std::vector<sim::Vec2> outline;
    for (int k = 0; k <= 4; ++k) {
      outline.push_back({static_cast<float>(corners[k % 4][0]), static_cast<float>(corners[k % 4][1])});
    }
    const bool reverse = s[3] < -0.05f;
    std::string label;
    if (!labelled[reverse]) label = reverse ? "body, reversing" : "body, forward";
    labelled[reverse] = true;
    scene->paths.push_back(
        {outline, reverse ? sim::PathStyle::kFootprintReverse : sim::PathStyle::kFootprintForward, label});
  }
}

}  // namespace

int run_eval(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {  // several agents in one world: its own command line
    if (std::strcmp(argv[i], "--agents") == 0) return run_multi_agent_eval(argc, argv);
  }
  EvalOptions opt;
  const int parsed = cli::parse_command(
      "eval", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  const char* pack_path = opt.pack.c_str();
  if (opt.deadline_sweep) {
    hal::PosixClock sweep_clock;
    planners::PlannerConfig sweep_config;
    eval::LoadedPlanner sweep;
    const std::string sweep_err = eval::load_planner(pack_path, sweep_config, &sweep_clock, &sweep);
    if (!sweep_err.empty()) {
      std::fprintf(stderr, "eval: %s\n", sweep_err.c_str());
      return 1;
    }
    return eval::run_deadline_sweep(sweep.planner, sweep.maze, sweep_clock, sweep_config.max_candidates);
  }
  const char* problems_path = opt.problems.empty() ? nullptr : opt.problems.c_str();
  const bool tasks = opt.tasks;
  if (opt.problems.empty() == !tasks) {
    std::fprintf(stderr, "eval: need exactly one of --problems / --tasks (see --help)\n");
    return 2;
  }
  const bool on_map = !opt.map.empty();
  if (on_map && tasks) {
    std::fprintf(
        stderr,
        "eval: --tasks are the OGBench maze tasks; on a map give --problems (xdtool map writes them)\n");
    return 2;
  }
  planners::Method method = planners::Method::kXDiffuser;
  const bool reeds_shepp = opt.method == "graph-rs";
  if (reeds_shepp) {
    method = planners::Method::kGraphOnly;
  } else {
    (void)eval::parse_method(opt.method.c_str(), &method);
  }
  const uint64_t seeds = opt.seeds, episodes = opt.episodes, ddim_steps = opt.sampler.ddim_steps,
                 segments = opt.segments;
  const uint64_t deadline_ms = opt.deadline_ms;
  const uint64_t candidates =
      opt.sampler.candidates_or_default(method == planners::Method::kCompositionalDiffusion);
  const uint64_t max_replans = opt.max_replans < 0 ? UINT64_MAX : static_cast<uint64_t>(opt.max_replans);
  const char* precision = opt.sampler.precision.c_str();
  const float guidance = opt.sampler.guidance;

  hal::PosixClock clock;
  planners::PlannerConfig config;
  config.max_candidates = static_cast<uint32_t>(std::max<uint64_t>(candidates, 1));
  config.batch_segments = opt.batch_segments == "on";
  config.float_from_int8 = std::strcmp(precision, "float") == 0;  // packs without float weights too
  eval::LoadedPlanner loaded;
  const std::string err = eval::load_planner(pack_path, config, &clock, &loaded, !on_map);
  if (!err.empty()) {
    std::fprintf(stderr, "eval: %s\n", err.c_str());
    return 1;
  }
  // The world: the pack's maze, or the user's map (the planner never sees either).
  sim::LoadedMap map;
  if (on_map) {
    sim::MapFileOptions map_options;
    map_options.movingai_cell_m = opt.map_cell_m;
    std::string map_err;
    if (sim::load_map_file(opt.map, map_options, &map, &map_err) != Status::kOk) {
      std::fprintf(stderr, "eval: %s\n", map_err.c_str());
      return 1;
    }
  }
  const sim::WallMap& layout = on_map ? map.walls : sim::MazeLayout::get(loaded.maze).wall_map();
  const sim::MazeLayout& maze_layout = sim::MazeLayout::get(loaded.maze);  // the car's world
  // A car pack (env carmaze-...): the car world, the car's control law and its metrics.
  const bool car = std::strncmp(loaded.planner.pack().meta().env, "carmaze-", 8) == 0;
  if (car && on_map) {
    std::fprintf(stderr, "eval: car packs fly in their own maze; --map is for point packs\n");
    return 2;
  }
  if (reeds_shepp && !car) {
    std::fprintf(stderr, "eval: --method graph-rs is for car packs (env carmaze-...), %s is %s\n", pack_path,
                 loaded.planner.pack().meta().env);
    return 2;
  }
  const eval::CarPlanShape car_shape = reeds_shepp ? eval::CarPlanShape::kReedsShepp
                                       : method == planners::Method::kGraphOnly
                                           ? eval::CarPlanShape::kGraphHeading
                                           : eval::CarPlanShape::kAsPlanned;

  // The problems: a file, or the OGBench tasks drawn per seed.
  sim::ProblemFile file;
  if (problems_path != nullptr) {
    std::vector<uint8_t> text;
    std::string read_err = host::read_whole_file(problems_path, host::kMaxProblemFileBytes, &text);
    std::string parse_err;
    if (!read_err.empty() ||
        sim::parse_problems_json(reinterpret_cast<const char*>(text.data()), text.size(), &file, &parse_err) !=
            Status::kOk) {
      std::fprintf(stderr, "eval: %s: %s\n", problems_path, read_err.empty() ? parse_err.c_str() : read_err.c_str());
      return 1;
    }
    if (on_map && !file.maze.empty()) {
      std::fprintf(stderr, "eval: %s is for the %s maze, not in the frame of the map %s\n", problems_path,
                   file.maze.c_str(), opt.map.c_str());
      return 1;
    }
    if (!on_map && file.maze.empty()) {
      std::fprintf(stderr, "eval: %s names no maze (problems in a map's frame): give the map with --map\n",
                   problems_path);
      return 1;
    }
    if (!on_map && file.maze != sim::maze_kind_name(loaded.maze)) {
      std::fprintf(stderr, "eval: %s is for the %s maze but the pack is for %s\n", problems_path, file.maze.c_str(),
                   loaded.planner.pack().meta().env);
      return 1;
    }
    // The evaluator knows the walls (the planner does not): a start or goal the point cannot
    // occupy is a broken problem file, not a 0 % result.
    if (car && !file.start_headings) {
      std::fprintf(stderr, "eval: %s: a car's problems need a start heading ([x, y, heading_rad])\n",
                   problems_path);
      return 1;
    }
    for (size_t i = 0; i < file.problems.size(); ++i) {
      const std::string why = car ? eval::car_problem_error(maze_layout, file.problems[i])
                                  : eval::problem_error(layout, file.problems[i]);
      if (!why.empty()) {
        std::fprintf(stderr, "eval: %s: problem %zu (task %d): %s\n", problems_path, i, file.problems[i].task,
                     why.c_str());
        return 1;
      }
    }
    if (file.problems.empty()) {
      std::fprintf(stderr, "eval: %s: no problems\n", problems_path);
      return 1;
    }
  }

  eval::EpisodeConfig ec;
  ec.request.method = method;
  ec.request.precision = opt.sampler.precision_value();
  ec.request.candidates = static_cast<uint32_t>(candidates);
  ec.request.ddim_steps = static_cast<uint32_t>(ddim_steps);
  ec.request.segments = static_cast<uint32_t>(segments);
  ec.request.guidance_scale = guidance;
  ec.request.link_k = loaded.planner.pack().meta().graph_k;
  ec.request.prev_chunk_updated = opt.prev_chunk == "updated";
  ec.request.horizon = opt.horizon == "adaptive" ? planners::HorizonMode::kAdaptive
                                                 : planners::HorizonMode::kFixedSegments;
  ec.request.steps_per_tdr_unit = opt.steps_per_tdr;
  if (loaded.planner.check_request(ec.request) != Status::kOk) {
    std::fprintf(stderr, "eval: the planner refuses these settings for %s (--ddim-steps 0..%u, --segments 0..%u)\n",
                 pack_path, loaded.planner.pack().meta().diffusion_steps_t, loaded.planner.config().max_segments);
    return 2;
  }
  ec.follower.max_replans = max_replans != UINT64_MAX
                                ? static_cast<uint32_t>(max_replans)
                                : (on_map || loaded.maze == sim::MazeKind::kGiant ? 10u : 0u);
  if (opt.route_blocks == "off") ec.follower.stuck_distance_m = 0.0f;
  ec.deadline_us = deadline_ms * 1000;

  std::vector<Episode> runs;
  const uint64_t per_seed = tasks ? sim::kTaskCount * episodes : file.problems.size();
  ProgressBar bar("episodes");
  const bool quiet = opt.quiet;
  for (uint64_t seed = 0; seed < seeds; ++seed) {
    for (uint64_t n = 0; n < per_seed; ++n) {
      sim::Problem problem;
      if (tasks) {
        const int task = static_cast<int>(n / episodes) + 1;
        Pcg32 rng(seed * 1000003ull + static_cast<uint64_t>(task) * 1009ull + n % episodes, 0xe7a1);
        (void)sim::sample_task_problem(loaded.maze, task, rng, &problem);
        if (car) {
          // A random start heading from the same seeded stream, drawn again while the body
          // would overlap a wall (a start 1 m off a cell's centre facing a wall).
          const planners::CarModel model;
          problem.has_start_heading = true;
          for (int draw = 0; draw < 64; ++draw) {
            problem.start_heading_rad = static_cast<float>(rng.uniform(-M_PI, M_PI));
            if (!sim::car_hits_walls(maze_layout, model,
                                     {problem.start.x, problem.start.y, problem.start_heading_rad}, 0.0))
              break;
          }
        }
      } else {
        problem = file.problems[n];
      }
      ec.request.seed = seed * 7919ull + n;
      Episode e;
      e.seed = static_cast<int>(seed);
      e.task = problem.task;
      e.problem = problem;
      e.result = car ? eval::run_car_episode(loaded.planner, maze_layout, problem, ec, car_shape, clock)
                     : eval::run_episode(loaded.planner, layout, problem, ec, clock);
      runs.push_back(std::move(e));
      if (!quiet) bar.update(runs.size(), seeds * per_seed);
    }
  }

  // Aggregate.
  std::vector<uint64_t> latency;
  double route_cost_sum = 0, segments_sum = 0;
  uint64_t first_plans = 0;
  uint64_t heap = 0, misses = 0, successes = 0, steps_sum = 0, replans = 0, resyncs = 0, blocks_added = 0;
  std::map<int, std::vector<double>> task_seed_success;  // task -> per-seed success rates
  std::map<int, uint64_t> task_episodes;
  std::vector<double> seed_success(seeds, 0.0);
  std::map<std::string, uint64_t> outcomes, errors_by_reason;
  // Time to goal against the map's optimum (the evaluator knows the walls, the planner does
  // not), and the smoothness of what the vehicle really ran, over successful episodes.
  // A car's optimum is the map-aware Reeds-Shepp reference (sim/car_reference.h).
  const eval::OptimalSteps optimum(layout);
  const planners::CarModel car_model;
  double ratio_sum = 0, optimal_sum = 0, jerk_sum = 0;
  uint64_t ratio_count = 0;
  for (const Episode& e : runs) {
    if (!e.result.success) continue;
    const int best =
        car ? sim::car_optimal_steps(maze_layout, car_model,
                                     {e.problem.start.x, e.problem.start.y, e.problem.start_heading_rad},
                                     e.problem.goal.x, e.problem.goal.y)
            : optimum.steps(e.problem.start, e.problem.goal);
    const size_t executed = std::min(e.result.executed.size(), static_cast<size_t>(e.result.steps_to_goal) + 1);
    jerk_sum += eval::mean_squared_jerk(
        std::vector<sim::Vec2>(e.result.executed.begin(), e.result.executed.begin() + executed), 0.1);
    if (best <= 0) continue;
    ratio_sum += static_cast<double>(e.result.steps_to_goal) / best;
    optimal_sum += best;
    ++ratio_count;
  }
  // The car's own figures: wall contact, reversing, plans tighter than the car can turn.
  uint64_t contact_episodes = 0, contact_successes = 0, reversing_steps = 0, driven_steps = 0, knots = 0,
           sharp = 0;
  for (const Episode& e : runs) {
    contact_episodes += e.result.contact_steps > 0 ? 1 : 0;
    contact_successes += e.result.contact_steps > 0 && e.result.success ? 1 : 0;
    reversing_steps += e.result.reversing_steps;
    driven_steps += e.result.driven_steps;
    knots += e.result.plan_knots;
    sharp += e.result.sharp_plan_knots;
  }
  const double reversing_share = driven_steps ? static_cast<double>(reversing_steps) / driven_steps : 0.0;
  const double sharp_share = knots ? static_cast<double>(sharp) / knots : 0.0;
  for (const Episode& e : runs) {
    latency.insert(latency.end(), e.result.plan_latency_us.begin(), e.result.plan_latency_us.end());
    heap += e.result.heap_allocations;
    for (const planners::PlanStats& st : e.result.plan_stats) blocks_added += st.block_added ? 1 : 0;
    if (!e.result.plan_stats.empty()) {
      route_cost_sum += e.result.plan_stats.front().route_cost_tdr;
      segments_sum += e.result.plan_stats.front().segments;
      ++first_plans;
    }
    misses += e.result.deadline_misses;
    replans += e.result.replans;
    resyncs += e.result.resyncs;
    if (e.result.success) {
      ++successes;
      steps_sum += static_cast<uint64_t>(e.result.steps_to_goal);
      seed_success[e.seed] += 1.0 / per_seed;
    }
    ++outcomes[e.result.error.empty() ? planners::plan_outcome_name(e.result.first_outcome) : "error"];
    if (!e.result.error.empty()) ++errors_by_reason[e.result.error];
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

  const char* method_label = reeds_shepp ? "graph-rs" : planners::method_name(method);
  std::printf("eval %s  method=%s precision=%s  seeds=%llu episodes=%zu\n", pack_path, method_label,
              precision, static_cast<unsigned long long>(seeds), runs.size());
  if (on_map) std::printf("  map              %s: %s\n", opt.map.c_str(), sim::describe_map(map).c_str());
  std::printf("  success          %.1f%% +- %.1f (over seeds)\n", 100 * mean_of(seed_success), 100 * std_of(seed_success));
  for (const auto& [task, rates] : task_seed_success) {
    std::printf("  task %d           %.1f%% +- %.1f\n", task, 100 * mean_of(rates), 100 * std_of(rates));
  }
  std::printf("  steps to goal    %.1f (mean over successes)\n", successes ? double(steps_sum) / successes : 0.0);
  std::printf("  over optimum     %.3fx (mean of steps / map optimum; optimum %.1f steps)\n",
              ratio_count ? ratio_sum / ratio_count : 0.0, ratio_count ? optimal_sum / ratio_count : 0.0);
  std::printf("  jerk             %.1f m^2/s^6 (mean squared, executed paths)\n", successes ? jerk_sum / successes : 0.0);
  std::printf(
      "  plan latency     p50 %.2f ms  p99 %.2f ms  max %.2f ms  (%zu plan calls, %llu replans, %llu "
      "re-times)\n",
      p50, p99, pmax, latency.size(), static_cast<unsigned long long>(replans),
      static_cast<unsigned long long>(resyncs));
  std::printf(
      "  route blocks     %llu added (replans of a vehicle stuck at its plan's start; --route-blocks %s)\n",
      static_cast<unsigned long long>(blocks_added), opt.route_blocks.c_str());
  std::printf("  first plans      route cost %.1f TDR units, %.2f segments (means)\n",
              first_plans ? route_cost_sum / first_plans : 0.0, first_plans ? segments_sum / first_plans : 0.0);
  std::printf("  deadline misses  %llu (> %llu ms)\n", static_cast<unsigned long long>(misses),
              static_cast<unsigned long long>(deadline_ms));
  if (car) {
    std::printf("  wall contact     %llu episodes (%llu of them successful)\n",
                static_cast<unsigned long long>(contact_episodes),
                static_cast<unsigned long long>(contact_successes));
    std::printf("  reversing        %.1f%% of env steps\n", 100 * reversing_share);
    std::printf("  sharp plan knots %.1f%% (curvature > 1.01/%.1f m, of %llu knots)\n", 100 * sharp_share,
                eval::kCarMinTurningRadius_m, static_cast<unsigned long long>(knots));
  }
  std::printf("  heap allocations inside plan(): %llu\n", static_cast<unsigned long long>(heap));
  std::printf("  arena            %zu bytes (high water %zu)\n", loaded.arena->capacity_bytes(),
              loaded.arena->high_water_bytes());
  for (const auto& [name, count] : outcomes) std::printf("  first plan %-12s %llu\n", name.c_str(), static_cast<unsigned long long>(count));
  for (const auto& [why, count] : errors_by_reason) {
    std::printf("  error            %llu x %s\n", static_cast<unsigned long long>(count), why.c_str());
  }

  if (!opt.json.empty()) {
    const char* json_path = opt.json.c_str();
    const std::filesystem::path parent = std::filesystem::path(json_path).parent_path();
    std::error_code dir_error;
    if (!parent.empty()) std::filesystem::create_directories(parent, dir_error);
    std::ofstream out(json_path);
    out << "{\n  \"pack\": \"" << pack_path << "\",\n  \"env\": \"" << loaded.planner.pack().meta().env
        << "\",\n  \"method\": \"" << method_label << "\",\n  \"precision\": \"" << precision
        << "\",\n  \"seeds\": " << seeds << ",\n  \"episodes\": " << runs.size()
        << ",\n  \"success_rate\": " << rate
        << ",\n  \"success_rate_mean_over_seeds\": " << mean_of(seed_success)
        << ",\n  \"success_rate_std_over_seeds\": " << std_of(seed_success)
        << ",\n  \"steps_to_goal_mean\": " << (successes ? double(steps_sum) / successes : 0.0)
        << ",\n  \"optimal_steps_mean\": " << (ratio_count ? optimal_sum / ratio_count : 0.0)
        << ",\n  \"steps_over_optimal_mean\": " << (ratio_count ? ratio_sum / ratio_count : 0.0)
        << ",\n  \"mean_squared_jerk\": " << (successes ? jerk_sum / successes : 0.0)
        << ",\n  \"latency_ms\": {\"p50\": " << p50 << ", \"p99\": " << p99 << ", \"max\": " << pmax
        << "},\n  \"plan_calls\": " << latency.size() << ",\n  \"replans\": " << replans
        << ",\n  \"resyncs\": " << resyncs << ",\n  \"route_blocks_added\": " << blocks_added
        << ",\n  \"deadline_ms\": " << deadline_ms << ",\n  \"deadline_misses\": " << misses
        << ",\n  \"heap_allocations_after_configure\": " << heap;
    if (car) {
      out << ",\n  \"wall_contact_episodes\": " << contact_episodes
          << ",\n  \"wall_contact_successful_episodes\": " << contact_successes
          << ",\n  \"reversing_share\": " << reversing_share
          << ",\n  \"sharp_plan_knot_share\": " << sharp_share
          << ",\n  \"sharp_curvature_per_m\": " << eval::kSharpCurvature_per_m;
    }
    out << ",\n  \"arena_bytes\": " << loaded.arena->capacity_bytes()
        << ",\n  \"arena_high_water_bytes\": " << loaded.arena->high_water_bytes()
        << ",\n  \"first_outcomes\": {";
    bool first_outcome = true;
    for (const auto& [name, count] : outcomes) {
      out << (first_outcome ? "" : ", ") << "\"" << name << "\": " << count;
      first_outcome = false;
    }
    out << "},\n  \"episodes_detail\": [";
    for (size_t i = 0; i < runs.size(); ++i) out << (i ? ",\n" : "\n") << "    " << eval::episode_json(runs[i].seed, runs[i].problem, runs[i].result);
    out << "\n  ],\n  \"per_task\": {";
    bool first = true;
    for (const auto& [task, rates] : task_seed_success) {
      out << (first ? "\n" : ",\n") << "    \"" << task << "\": {\"episodes\": " << task_episodes[task]
          << ", \"success_rate_mean\": " << mean_of(rates) << ", \"success_rate_std\": " << std_of(rates) << "}";
      first = false;
    }
    out << "\n  }\n}\n";
    out.close();
    if (!out) {
      std::fprintf(stderr, "eval: cannot write %s\n", json_path);
      return 1;
    }
  }

  if (!opt.svg.empty()) {
    const char* svg_dir = opt.svg.c_str();
    std::error_code ec_dir;
    std::filesystem::create_directories(svg_dir, ec_dir);
    std::map<int, bool> drawn;
    int failed_writes = 0;
    for (const Episode& e : runs) {
      if (e.seed != 0 || drawn[e.task]) continue;
      drawn[e.task] = true;
      sim::PlotScene scene;
      scene.title = std::string(loaded.planner.pack().meta().env) + "  " + method_label + "  task " +
                    std::to_string(e.task) + (e.result.success ? "  success" : "  failure");
      scene.paths.push_back({e.result.planned, sim::PathStyle::kPlanned, "planned"});
      scene.paths.push_back({e.result.executed, sim::PathStyle::kExecuted, "executed"});
      if (car) add_car_footprints(e.result.executed_car, &scene);
      scene.start_goal.push_back({e.problem.start, e.problem.goal});
      const std::string path =
          std::string(svg_dir) + "/" + method_label + "-task" + std::to_string(e.task) + ".svg";
      const std::string svg_text = sim::render_svg(layout, scene);
      const std::string write_error = host::write_file_atomically(path, svg_text.data(), svg_text.size());
      if (!write_error.empty()) {
        std::fprintf(stderr, "eval: %s\n", write_error.c_str());
        ++failed_writes;
        continue;
      }
      std::string why;
      const std::string png = path.substr(0, path.size() - 4) + ".png";
      if (sim::svg_to_png(path, png, &why)) {
        std::printf("  picture          %s (+ .png)\n", path.c_str());
      } else {
        std::printf("  picture          %s (no PNG: %s)\n", path.c_str(), why.c_str());
      }
    }
    if (failed_writes > 0) return 1;
  }
  return 0;
}

}  // namespace xd::tool
