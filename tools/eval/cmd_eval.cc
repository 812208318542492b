// xdtool eval: closed-loop evaluation of a planner pack in the Box2D maze, the way the paper
// evaluates (5 OGBench tasks x episodes x seeds, success within 1 m in 1000 steps).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_args.h"
#include "xd/host/cli.h"
#include "car_closed_loop.h"
#include "closed_loop.h"
#include "deadline_sweep.h"
#include "commands.h"
#include "eval_common.h"
#include "eval_options.h"
#include "eval_summary.h"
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
  float guidance_radius = 0.0f, waypoint_interval = 12.0f;
  double rs_radius_m = eval::kCarMinTurningRadius_m;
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
  app.add_option("--guidance-radius", o->guidance_radius,
                 "half-width of each waypoint's guidance window in plan env steps (0: the pack's overlap)")
      ->check(cli::real(0.0, 1024.0))
      ->capture_default_str();
  app.add_option("--waypoint-interval", o->waypoint_interval, "TDR units between the route's waypoints")
      ->check(cli::real(0.1, 1000.0))
      ->capture_default_str();
  app.add_option(
         "--rs-radius", o->rs_radius_m,
         "graph-rs on a car pack: the turning radius of the Reeds-Shepp joins, metres (>= the car's 2.0)")
      ->check(cli::real(eval::kCarMinTurningRadius_m, 100.0))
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

// What one run is: the planner, the world, the problems and the episode settings, prepared and
// checked from the options by run_eval.
struct EvalRun {
  const EvalOptions& opt;
  eval::LoadedPlanner& loaded;
  const sim::WallMap& layout;          // the point's world (the pack's maze or the user's map)
  const sim::MazeLayout& maze_layout;  // the car's world
  const sim::ProblemFile& file;        // the problems unless --tasks
  eval::EpisodeConfig& ec;
  bool car = false;
  eval::CarPlanShape car_shape = eval::CarPlanShape::kAsPlanned;
  const char* method_label = "";
  uint64_t per_seed = 0;  // episodes per seed
};

// The problem n of a seed: the file's, or an OGBench task drawn from the seed (a car's with a
// random start heading whose body fits).
sim::Problem problem_of(const EvalRun& run, uint64_t seed, uint64_t n) {
  if (!run.opt.tasks) return run.file.problems[n];
  sim::Problem problem;
  const uint64_t episodes = run.opt.episodes;
  const int task = static_cast<int>(n / episodes) + 1;
  Pcg32 rng(seed * 1000003ull + static_cast<uint64_t>(task) * 1009ull + n % episodes, 0xe7a1);
  (void)sim::sample_task_problem(run.loaded.maze, task, rng, &problem);
  if (run.car) {
    // A random start heading from the same seeded stream, drawn again while the body would
    // overlap a wall (a start 1 m off a cell's centre facing a wall).
    const planners::CarModel model;
    problem.has_start_heading = true;
    for (int draw = 0; draw < 64; ++draw) {
      problem.start_heading_rad = static_cast<float>(rng.uniform(-M_PI, M_PI));
      if (!sim::car_hits_walls(run.maze_layout, model,
                               {problem.start.x, problem.start.y, problem.start_heading_rad}, 0.0))
        break;
    }
  }
  return problem;
}

// Run: every seed's episodes in order (seed 0's per_seed problems, then seed 1's ...).
std::vector<eval::Episode> run_episodes(const EvalRun& run, const Clock& clock) {
  std::vector<eval::Episode> runs;
  ProgressBar bar("episodes");
  for (uint64_t seed = 0; seed < run.opt.seeds; ++seed) {
    for (uint64_t n = 0; n < run.per_seed; ++n) {
      eval::Episode e;
      e.seed = static_cast<int>(seed);
      e.problem = problem_of(run, seed, n);
      e.task = e.problem.task;
      run.ec.request.seed = seed * 7919ull + n;
      e.result = run.car ? eval::run_car_episode(run.loaded.planner, run.maze_layout, e.problem, run.ec,
                                                 run.car_shape, clock)
                         : eval::run_episode(run.loaded.planner, run.layout, e.problem, run.ec, clock);
      runs.push_back(std::move(e));
      if (!run.opt.quiet) bar.update(runs.size(), run.opt.seeds * run.per_seed);
    }
  }
  return runs;
}

// Aggregate: the figures of the episodes, time to goal against the world's optimum (the
// evaluator knows the walls, the planner does not; a car's is the map-aware Reeds-Shepp
// reference, sim/car_reference.h).
eval::EvalSummary summarize(const EvalRun& run, const std::vector<eval::Episode>& runs) {
  const eval::OptimalSteps optimum(run.layout);
  const planners::CarModel car_model;
  const eval::OptimalStepsOf optimal_steps = [&](const sim::Problem& p) {
    return run.car ? sim::car_optimal_steps(run.maze_layout, car_model,
                                            {p.start.x, p.start.y, p.start_heading_rad}, p.goal.x, p.goal.y)
                   : optimum.steps(p.start, p.goal);
  };
  return eval::aggregate(runs, run.opt.seeds, run.per_seed, optimal_steps);
}

// Report, as text on stdout.
void print_report(const EvalRun& run, const eval::EvalSummary& s, const sim::LoadedMap& map) {
  const EvalOptions& opt = run.opt;
  std::printf("eval %s  method=%s precision=%s  seeds=%llu episodes=%llu\n", opt.pack.c_str(),
              run.method_label, opt.sampler.precision.c_str(), static_cast<unsigned long long>(s.seeds),
              static_cast<unsigned long long>(s.episodes));
  if (!opt.map.empty())
    std::printf("  map              %s: %s\n", opt.map.c_str(), sim::describe_map(map).c_str());
  std::printf("  success          %.1f%% +- %.1f (over seeds)\n", 100 * s.success_mean_over_seeds,
              100 * s.success_std_over_seeds);
  for (const auto& [task, t] : s.per_task) {
    std::printf("  task %d           %.1f%% +- %.1f\n", task, 100 * t.success_mean, 100 * t.success_std);
  }
  std::printf("  steps to goal    %.1f (mean over successes)\n", s.steps_to_goal_mean);
  std::printf("  over optimum     %.3fx (mean of steps / map optimum; optimum %.1f steps)\n",
              s.steps_over_optimal_mean, s.optimal_steps_mean);
  std::printf("  jerk             %.1f m^2/s^6 (mean squared, executed paths)\n", s.mean_squared_jerk);
  std::printf(
      "  plan latency     p50 %.2f ms  p99 %.2f ms  max %.2f ms  (%llu plan calls, %llu replans, %llu "
      "re-times)\n",
      s.latency_p50_ms, s.latency_p99_ms, s.latency_max_ms, static_cast<unsigned long long>(s.plan_calls),
      static_cast<unsigned long long>(s.replans), static_cast<unsigned long long>(s.resyncs));
  std::printf(
      "  route blocks     %llu added (replans of a vehicle stuck at its plan's start; --route-blocks %s)\n",
      static_cast<unsigned long long>(s.route_blocks_added), opt.route_blocks.c_str());
  std::printf("  first plans      route cost %.1f TDR units, %.2f segments (means)\n",
              s.first_route_cost_mean, s.first_segments_mean);
  std::printf("  deadline misses  %llu (> %llu ms)\n", static_cast<unsigned long long>(s.deadline_misses),
              static_cast<unsigned long long>(opt.deadline_ms));
  if (run.car) {
    std::printf("  wall contact     %llu episodes (%llu of them successful)\n",
                static_cast<unsigned long long>(s.contact_episodes),
                static_cast<unsigned long long>(s.contact_successful_episodes));
    std::printf("  reversing        %.1f%% of env steps\n", 100 * s.reversing_share);
    std::printf("  sharp plan knots %.1f%% (curvature > 1.01/%.1f m, of %llu knots)\n",
                100 * s.sharp_plan_knot_share, eval::kCarMinTurningRadius_m,
                static_cast<unsigned long long>(s.plan_knots));
    std::printf(
        "  plan feasibility %.1f%% of plan states with the rear axle in a wall, %.1f%% of steps faster "
        "than %.1f m/s\n",
        100 * s.plan_in_wall_share, 100 * s.plan_too_fast_share,
        static_cast<double>(planners::CarModel{}.max_speed_mps));
  }
  std::printf("  heap allocations inside plan(): %llu\n",
              static_cast<unsigned long long>(s.heap_allocations));
  std::printf("  arena            %zu bytes (high water %zu)\n", run.loaded.arena->capacity_bytes(),
              run.loaded.arena->high_water_bytes());
  for (const auto& [name, count] : s.first_outcomes) {
    std::printf("  first plan %-12s %llu\n", name.c_str(), static_cast<unsigned long long>(count));
  }
  for (const auto& [why, count] : s.errors_by_reason) {
    std::printf("  error            %llu x %s\n", static_cast<unsigned long long>(count), why.c_str());
  }
}

// Report, as the --json document (the keys in a fixed order).
nlohmann::ordered_json report_json(const EvalRun& run, const eval::EvalSummary& s,
                                   const std::vector<eval::Episode>& runs) {
  nlohmann::ordered_json j;
  j["pack"] = run.opt.pack;
  j["env"] = run.loaded.planner.pack().meta().env;
  j["method"] = run.method_label;
  j["precision"] = run.opt.sampler.precision;
  j["seeds"] = s.seeds;
  j["episodes"] = s.episodes;
  j["success_rate"] = s.success_rate;
  j["success_rate_mean_over_seeds"] = s.success_mean_over_seeds;
  j["success_rate_std_over_seeds"] = s.success_std_over_seeds;
  j["steps_to_goal_mean"] = s.steps_to_goal_mean;
  j["optimal_steps_mean"] = s.optimal_steps_mean;
  j["steps_over_optimal_mean"] = s.steps_over_optimal_mean;
  j["mean_squared_jerk"] = s.mean_squared_jerk;
  j["latency_ms"] = {{"p50", s.latency_p50_ms}, {"p99", s.latency_p99_ms}, {"max", s.latency_max_ms}};
  j["plan_calls"] = s.plan_calls;
  j["replans"] = s.replans;
  j["resyncs"] = s.resyncs;
  j["route_blocks_added"] = s.route_blocks_added;
  j["deadline_ms"] = run.opt.deadline_ms;
  j["deadline_misses"] = s.deadline_misses;
  j["heap_allocations_after_configure"] = s.heap_allocations;
  if (run.car) {
    j["wall_contact_episodes"] = s.contact_episodes;
    j["wall_contact_successful_episodes"] = s.contact_successful_episodes;
    j["reversing_share"] = s.reversing_share;
    j["sharp_plan_knot_share"] = s.sharp_plan_knot_share;
    j["sharp_curvature_per_m"] = eval::kSharpCurvature_per_m;
    j["plan_in_wall_share"] = s.plan_in_wall_share;
    j["plan_too_fast_share"] = s.plan_too_fast_share;
    j["rs_radius_m"] = run.opt.rs_radius_m;
  }
  j["arena_bytes"] = run.loaded.arena->capacity_bytes();
  j["arena_high_water_bytes"] = run.loaded.arena->high_water_bytes();
  j["first_outcomes"] = s.first_outcomes;
  nlohmann::ordered_json detail = nlohmann::ordered_json::array();
  for (const eval::Episode& e : runs) detail.push_back(eval::episode_json(e.seed, e.problem, e.result));
  j["episodes_detail"] = std::move(detail);
  nlohmann::ordered_json per_task = nlohmann::ordered_json::object();
  for (const auto& [task, t] : s.per_task) {
    per_task[std::to_string(task)] = {
        {"episodes", t.episodes}, {"success_rate_mean", t.success_mean}, {"success_rate_std", t.success_std}};
  }
  j["per_task"] = std::move(per_task);
  return j;
}

// Report, as one picture per task (seed 0, its first episode): SVG (+ PNG). The directory is
// created; 0, or 1 after naming every write that failed.
int write_pictures(const EvalRun& run, const std::vector<eval::Episode>& runs) {
  const std::string& svg_dir = run.opt.svg;
  std::error_code dir_error;
  std::filesystem::create_directories(svg_dir, dir_error);  // a failure shows as the writes' errors
  std::map<int, bool> drawn;
  int failed_writes = 0;
  for (const eval::Episode& e : runs) {
    if (e.seed != 0 || drawn[e.task]) continue;
    drawn[e.task] = true;
    sim::PlotScene scene;
    scene.title = std::string(run.loaded.planner.pack().meta().env) + "  " + run.method_label + "  task " +
                  std::to_string(e.task) + (e.result.success ? "  success" : "  failure");
    scene.paths.push_back({e.result.planned, sim::PathStyle::kPlanned, "planned"});
    scene.paths.push_back({e.result.executed, sim::PathStyle::kExecuted, "executed"});
    if (run.car) add_car_footprints(e.result.executed_car, &scene);
    scene.start_goal.push_back({e.problem.start, e.problem.goal});
    const std::string path = svg_dir + "/" + run.method_label + "-task" + std::to_string(e.task) + ".svg";
    const std::string write_error = host::write_file_atomically(path, sim::render_svg(run.layout, scene));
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
  return failed_writes > 0 ? 1 : 0;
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
  const uint64_t episodes = opt.episodes, ddim_steps = opt.sampler.ddim_steps, segments = opt.segments;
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
  ec.request.guidance_radius_env_steps = opt.guidance_radius;
  ec.request.waypoint_interval_tdr = opt.waypoint_interval;
  ec.car_rs_radius_m = opt.rs_radius_m;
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

  const EvalRun run{opt,
                    loaded,
                    layout,
                    maze_layout,
                    file,
                    ec,
                    car,
                    car_shape,
                    reeds_shepp ? "graph-rs" : planners::method_name(method),
                    tasks ? sim::kTaskCount * episodes : file.problems.size()};
  const std::vector<eval::Episode> runs = run_episodes(run, clock);
  const eval::EvalSummary summary = summarize(run, runs);
  print_report(run, summary, map);
  int status = 0;
  if (!opt.json.empty()) {
    const std::filesystem::path parent = std::filesystem::path(opt.json).parent_path();
    std::error_code dir_error;
    if (!parent.empty()) std::filesystem::create_directories(parent, dir_error);  // else the write says why
    const std::string why =
        host::write_file_atomically(opt.json, eval::json_text(report_json(run, summary, runs)));
    if (!why.empty()) {
      std::fprintf(stderr, "eval: %s\n", why.c_str());
      status = 1;
    }
  }
  if (!opt.svg.empty() && write_pictures(run, runs) != 0) status = 1;
  return status;
}

}  // namespace xd::tool
