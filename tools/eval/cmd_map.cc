// xdtool map: checks a user's map (ROS map_server YAML + PGM/PNG, or MovingAI .map), says what
// the world made from it looks like, writes random problems in its frame and draws it.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "map_problems.h"
#include "optimal_steps.h"
#include "xd/host/atomic_file.h"
#include "xd/host/file_reader.h"
#include "xd/sim/map_file.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/problems_json.h"
#include "xd/sim/svg_plot.h"
#include "xd/host/cli.h"

namespace xd::tool {
namespace {

struct MapOptions {
  std::string map, problems_out, problems, svg;
  double map_cell_m = 1.0;
  uint64_t count = 100, seed = 0, min_steps = 20, max_steps = 600;
  bool png = false;
};

void add_options(CLI::App& app, MapOptions* o) {
  app.description(
      "Reads a map (FILE.yaml: ROS map_server with a PGM or PNG image; FILE.map: MovingAI), checks it and\n"
      "prints the world made from it: merged wall boxes, free space, the optimum lattice. Optionally\n"
      "writes random problems in the map's frame (metres) and a picture. Exit 1 for a bad map.");
  app.add_option("--map", o->map, "FILE.yaml or FILE.map")->required();
  app.add_option("--map-cell-m", o->map_cell_m, "metres per character of a MovingAI .map file")
      ->check(cli::real(0.01, 1000.0))
      ->capture_default_str();
  app.add_option("--problems-out", o->problems_out, "write --count random problems here (JSON)");
  app.add_option("--count", o->count, "random problems")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "seed of the random problems")
      ->transform(cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--min-steps", o->min_steps, "least map-aware optimum (env steps) of a random problem")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--max-steps", o->max_steps, "most map-aware optimum (env steps; episodes end at 1000)")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--problems", o->problems, "a problem file in the map's frame to check and draw");
  app.add_option("--svg", o->svg, "draw the map (and the problems) to FILE.svg");
  app.add_flag("--png", o->png, "also FILE.png through rsvg-convert when it is on PATH");
}

}  // namespace

int run_map(int argc, char** argv) {
  MapOptions opt;
  const int parsed = cli::parse_command(
      "map", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  if (opt.min_steps > opt.max_steps) {
    std::fprintf(stderr, "map: --min-steps %llu is above --max-steps %llu\n",
                 static_cast<unsigned long long>(opt.min_steps),
                 static_cast<unsigned long long>(opt.max_steps));
    return 2;
  }
  sim::MapFileOptions map_options;
  map_options.movingai_cell_m = opt.map_cell_m;
  map_options.clearance_m = sim::kAgentRadius_m;
  sim::LoadedMap map;
  std::string error;
  if (sim::load_map_file(opt.map, map_options, &map, &error) != Status::kOk) {
    std::fprintf(stderr, "map: %s\n", error.c_str());
    return 1;
  }
  const eval::OptimalSteps optimum(map.walls, sim::kAgentRadius_m);
  std::printf("map %s\n  %s\n  optimum lattice  %d x %d nodes of 0.2 m\n  spawn            (%.2f, %.2f)\n",
              opt.map.c_str(), sim::describe_map(map).c_str(), optimum.lattice_width(),
              optimum.lattice_height(), static_cast<double>(map.walls.spawn().x),
              static_cast<double>(map.walls.spawn().y));

  sim::ProblemFile problems;
  if (!opt.problems.empty()) {
    std::vector<uint8_t> text;
    std::string read_err = host::read_whole_file(opt.problems, host::kMaxProblemFileBytes, &text);
    if (!read_err.empty() || sim::parse_problems_json(reinterpret_cast<const char*>(text.data()), text.size(),
                                                      &problems, &error) != Status::kOk) {
      std::fprintf(stderr, "map: %s: %s\n", opt.problems.c_str(),
                   read_err.empty() ? error.c_str() : read_err.c_str());
      return 1;
    }
    if (!problems.maze.empty()) {
      std::fprintf(stderr, "map: %s is for the %s maze, not in this map's frame\n", opt.problems.c_str(),
                   problems.maze.c_str());
      return 1;
    }
  }
  if (!opt.problems_out.empty()) {
    eval::MapProblemOptions po;
    po.count = static_cast<uint32_t>(opt.count);
    po.seed = opt.seed;
    po.clearance_m = sim::kAgentRadius_m;
    po.min_steps = static_cast<int>(opt.min_steps);
    po.max_steps = static_cast<int>(opt.max_steps);
    sim::ProblemFile generated;
    if (eval::sample_map_problems(map.walls, optimum, po, &generated.problems, &error) != Status::kOk) {
      std::fprintf(stderr, "map: %s: %s\n", opt.map.c_str(), error.c_str());
      return 1;
    }
    const std::string text = sim::write_problems_json(generated);
    const std::string write_err = host::write_file_atomically(opt.problems_out, text.data(), text.size());
    if (!write_err.empty()) {
      std::fprintf(stderr, "map: %s\n", write_err.c_str());
      return 1;
    }
    double steps_sum = 0;
    for (const sim::Problem& p : generated.problems) steps_sum += optimum.steps(p.start, p.goal);
    std::printf("  problems         %zu written to %s (seed %llu, optimum %.1f steps on average)\n",
                generated.problems.size(), opt.problems_out.c_str(),
                static_cast<unsigned long long>(opt.seed), steps_sum / generated.problems.size());
    if (problems.problems.empty()) problems = generated;
  }
  // Problems that the map cannot hold are reported here, before anyone evaluates them.
  int unreachable = 0;
  for (size_t i = 0; i < problems.problems.size(); ++i) {
    const sim::Problem& p = problems.problems[i];
    const bool fits = map.walls.distance_to_walls_m(p.start) >= sim::kAgentRadius_m &&
                      map.walls.distance_to_walls_m(p.goal) >= sim::kAgentRadius_m;
    if (!fits || optimum.steps(p.start, p.goal) < 0) {
      std::fprintf(
          stderr, "map: problem %zu: %s\n", i,
          fits ? "the goal cannot be reached from the start" : "the start or the goal is not in free space");
      ++unreachable;
    }
  }
  if (!opt.svg.empty()) {
    sim::PlotScene scene;
    scene.title = opt.map;
    for (const sim::Problem& p : problems.problems) scene.start_goal.push_back({p.start, p.goal});
    const float extent = std::max(map.walls.max_corner().x - map.walls.min_corner().x,
                                  map.walls.max_corner().y - map.walls.min_corner().y);
    scene.pixels_per_m = extent > 0 ? std::min(12.0f, 1200.0f / extent) : 12.0f;  // <= ~1200 px wide
    const std::string svg = sim::render_svg(map.walls, scene);
    const std::string write_err = host::write_file_atomically(opt.svg, svg.data(), svg.size());
    if (!write_err.empty()) {
      std::fprintf(stderr, "map: %s\n", write_err.c_str());
      return 1;
    }
    std::string why;
    const std::string png =
        opt.svg.size() > 4 ? opt.svg.substr(0, opt.svg.size() - 4) + ".png" : opt.svg + ".png";
    if (!opt.png) {
      std::printf("  picture          %s\n", opt.svg.c_str());
    } else if (sim::svg_to_png(opt.svg, png, &why)) {
      std::printf("  picture          %s (+ %s)\n", opt.svg.c_str(), png.c_str());
    } else {
      std::printf("  picture          %s (no PNG: %s)\n", opt.svg.c_str(), why.c_str());
    }
  }
  return unreachable > 0 ? 1 : 0;
}

}  // namespace xd::tool
