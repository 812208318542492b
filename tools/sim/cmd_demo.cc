// xdtool demo: the five OGBench evaluation tasks of the giant maze, run closed loop in the
// Box2D world with the scripted map-aware oracle as the controller (a stand-in until the
// learned planner exists). Prints success, steps and Box2D step times; draws the paths.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli_args.h"
#include "commands.h"
#include "xd/host/cli.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/oracle.h"
#include "xd/sim/problems_json.h"
#include "xd/sim/svg_plot.h"
#include "xd/sim/tasks.h"

namespace xd::tool {
namespace {

struct DemoOptions {
  std::string maze = "giant", problems, out_dir = "out";
  uint64_t seed = 0;
};

void add_options(CLI::App& app, DemoOptions* o) {
  app.description(
      "Runs the 5 OGBench evaluation tasks (start and goal with uniform +-1 m noise) closed loop\n"
      "in the Box2D maze, 1000 steps at most, success within 1.0 m of the goal. The controller is\n"
      "OGBench's map-aware data-collection oracle (no noise), NOT the learned planner. Writes\n"
      "DIR/demo-<maze>.svg (+ .png with rsvg-convert) and DIR/problems-<maze>.json.\n"
      "Exit 3 when a problem is not solved.");
  app.add_option("--maze", o->maze, "medium | large | giant")
      ->check(CLI::IsMember({"medium", "large", "giant"}))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "draws the task noise")
      ->transform(cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--problems", o->problems, "run the problems of a problem file (JSON) instead");
  app.add_option("--out-dir", o->out_dir, "where the pictures and the problem file go")
      ->capture_default_str();
}

double percentile_us(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k = static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[k];
}

}  // namespace

int run_demo(int argc, char** argv) {
  DemoOptions opt;
  const int parsed = cli::parse_command(
      "demo", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  sim::MazeKind maze = sim::MazeKind::kGiant;
  if (!sim::parse_maze_kind(opt.maze.c_str(), &maze)) return 2;  // not reached: IsMember lists the same
  const uint64_t seed = opt.seed;
  const std::string out_dir = opt.out_dir;

  sim::ProblemFile problems;
  if (!opt.problems.empty()) {
    const char* path = opt.problems.c_str();
    std::vector<uint8_t> bytes;
    std::string error;
    if (!sim::read_file_bytes(path, &bytes)) {
      std::fprintf(stderr, "demo: cannot read %s\n", path);
      return 1;
    }
    if (sim::parse_problems_json(reinterpret_cast<const char*>(bytes.data()), bytes.size(), &problems, &error) !=
        Status::kOk) {
      std::fprintf(stderr, "demo: %s: %s\n", path, error.c_str());
      return 1;
    }
    if (!sim::parse_maze_kind(problems.maze.c_str(), &maze)) {
      std::fprintf(stderr, "demo: %s names no maze (a file in a map's frame is for xdtool eval --map)\n",
                   path);
      return 1;
    }
  } else {
    problems.maze = sim::maze_kind_name(maze);
    Pcg32 rng(seed, 0xde70ULL);
    for (int t = 1; t <= sim::kTaskCount; ++t) {
      sim::Problem p;
      if (sim::sample_task_problem(maze, t, rng, &p) != Status::kOk) return 1;
      problems.problems.push_back(p);
    }
  }
  const sim::MazeLayout& maze_layout = sim::MazeLayout::get(maze);
  for (size_t k = 0; k < problems.problems.size(); ++k) {
    std::string why;
    if (sim::validate_problem(maze_layout, problems.problems[k], &why) != Status::kOk) {
      std::fprintf(stderr, "demo: problem %zu: %s\n", k, why.c_str());
      return 1;
    }
  }

  std::printf("xdtool demo: pointmaze-%s, %zu problems, seed %llu\n", problems.maze.c_str(), problems.problems.size(),
              static_cast<unsigned long long>(seed));
  std::printf("controller: OGBench's scripted map-aware data-collection oracle (BFS over the maze grid),\n"
              "            NOT the learned XDiffuser planner, which never sees the map.\n\n");
  std::printf("%-6s %-22s %-22s %-8s %6s %9s\n", "task", "start", "goal", "result", "steps", "final_m");

  sim::MazeWorld world(maze_layout);
  const sim::PointOracle controller(maze_layout, /*exact_goal_in_goal_cell=*/true);
  Pcg32 unused_rng(0);
  Gaussian unused_gaussian;
  sim::PlotScene scene;
  scene.title = std::string("pointmaze-") + problems.maze + ": oracle controller on the OGBench tasks";
  std::vector<double> step_us;
  int successes = 0;
  for (size_t k = 0; k < problems.problems.size(); ++k) {
    const sim::Problem& p = problems.problems[k];
    if (world.set_position(0, p.start) != Status::kOk) return 1;
    sim::PlotPath path;
    path.label = p.task != 0 ? "task " + std::to_string(p.task) : "problem " + std::to_string(k);
    path.points.push_back(p.start);
    bool success = false;
    int steps = 0;
    while (steps < sim::kEvalEpisodeSteps && !success) {
      const sim::Vec2 a = controller.action(world.position(0), p.goal, 0.0f, unused_rng, unused_gaussian);
      const auto t0 = std::chrono::steady_clock::now();
      if (world.step(a) != Status::kOk) return 1;
      step_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      ++steps;
      path.points.push_back(world.position(0));
      success = sim::is_success(world.position(0), p.goal);  // checked after the step, like OGBench
    }
    successes += success ? 1 : 0;
    const sim::Vec2 end = world.position(0);
    const float dx = end.x - p.goal.x, dy = end.y - p.goal.y;
    char start[32], goal[32];
    std::snprintf(start, sizeof(start), "(%.2f, %.2f)", p.start.x, p.start.y);
    std::snprintf(goal, sizeof(goal), "(%.2f, %.2f)", p.goal.x, p.goal.y);
    std::printf("%-6s %-22s %-22s %-8s %6d %9.3f\n", p.task != 0 ? std::to_string(p.task).c_str() : "-", start, goal,
                success ? "success" : "timeout", steps, std::sqrt(dx * dx + dy * dy));
    scene.paths.push_back(std::move(path));
    scene.start_goal.push_back({p.start, p.goal});
  }
  std::printf("\nsuccess %d/%zu\n", successes, problems.problems.size());
  std::printf("Box2D env step (5 substeps), %zu steps: p50 %.2f us, p90 %.2f us, p99 %.2f us, max %.2f us\n",
              step_us.size(), percentile_us(step_us, 0.5), percentile_us(step_us, 0.9), percentile_us(step_us, 0.99),
              percentile_us(step_us, 1.0));

  ::mkdir(out_dir.c_str(), 0755);  // may exist already; the writes below report real failures
  const std::string base = out_dir + "/demo-" + problems.maze;
  const std::string svg = sim::render_svg(maze_layout, scene);
  const std::string problems_path = out_dir + "/problems-" + problems.maze + ".json";
  const std::string problems_text = sim::write_problems_json(problems);
  if (!sim::write_file_bytes(base + ".svg", svg.data(), svg.size()) ||
      !sim::write_file_bytes(problems_path, problems_text.data(), problems_text.size())) {
    std::fprintf(stderr, "demo: cannot write into %s\n", out_dir.c_str());
    return 1;
  }
  std::printf("wrote %s.svg and %s\n", base.c_str(), problems_path.c_str());
  std::string why;
  if (sim::svg_to_png(base + ".svg", base + ".png", &why)) {
    std::printf("wrote %s.png\n", base.c_str());
  } else {
    std::printf("no PNG: %s\n", why.c_str());
  }
  return successes == static_cast<int>(problems.problems.size()) ? 0 : 3;
}

}  // namespace xd::tool
