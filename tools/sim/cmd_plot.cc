// xdtool plot: a maze with dataset trajectories, a graph, and planned/executed paths, to SVG
// (and PNG through rsvg-convert).
#include <cstdio>
#include <string>
#include <vector>

#include "cli_args.h"
#include "commands.h"
#include "xd/host/cli.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/json.h"
#include "xd/sim/problems_json.h"
#include "xd/sim/svg_plot.h"

namespace xd::tool {
namespace {

struct PlotOptions {
  std::string maze, out, title, dataset, graph, paths, problems;
  uint64_t episodes = 200;
  bool png = false;
};

void add_options(CLI::App& app, PlotOptions* o) {
  app.description(
      "Draws a maze with dataset trajectories, a graph, planned/executed paths and problems to SVG.");
  app.add_option("--maze", o->maze, "medium | large | giant")
      ->check(CLI::IsMember({"medium", "large", "giant"}))
      ->required();
  app.add_option("--out", o->out, "FILE.svg")->required();
  app.add_flag("--png", o->png, "also write FILE.png with rsvg-convert when it is on PATH");
  app.add_option("--title", o->title, "the picture's title");
  app.add_option("--dataset", o->dataset, "xdds or npz dataset; its first --episodes are drawn thin");
  app.add_option("--episodes", o->episodes, "dataset episodes drawn")
      ->transform(cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--graph", o->graph, "{\"vertices\": [[x, y], ...], \"edges\": [[i, j], ...]}");
  app.add_option("--paths", o->paths,
                 "{\"paths\": [{\"kind\": \"planned\"|\"executed\", \"label\": \"...\", \"points\": [[x, y], "
                 "...]}, ...]}"
                 " (planned paths are dashed)");
  app.add_option("--problems", o->problems,
                 "a problem file: start (green disk) and goal (red 1 m circle) markers");
}

bool read_text(const std::string& path, std::string* out) {
  std::vector<uint8_t> bytes;
  if (!sim::read_file_bytes(path, &bytes)) return false;
  out->assign(bytes.begin(), bytes.end());
  return true;
}

bool read_points(const sim::json::Value& v, std::vector<sim::Vec2>* out) {
  if (v.type != sim::json::Type::kArray) return false;
  for (const sim::json::Value& p : v.items) {
    if (p.type != sim::json::Type::kArray || p.items.size() != 2 || p.items[0].type != sim::json::Type::kNumber ||
        p.items[1].type != sim::json::Type::kNumber) {
      return false;
    }
    out->push_back({static_cast<float>(p.items[0].number), static_cast<float>(p.items[1].number)});
  }
  return true;
}

bool load_json(const char* path, sim::json::Value* root) {
  std::string text, error;
  if (!read_text(path, &text)) {
    std::fprintf(stderr, "plot: cannot read %s\n", path);
    return false;
  }
  if (!sim::json::parse(text.data(), text.size(), root, &error)) {
    std::fprintf(stderr, "plot: %s: %s\n", path, error.c_str());
    return false;
  }
  return true;
}

bool load_graph(const char* path, sim::PlotGraph* graph) {
  sim::json::Value root;
  if (!load_json(path, &root)) return false;
  const sim::json::Value* vertices = root.find("vertices");
  const sim::json::Value* edges = root.find("edges");
  if (vertices == nullptr || !read_points(*vertices, &graph->vertices)) {
    std::fprintf(stderr, "plot: %s: \"vertices\" must be [[x, y], ...]\n", path);
    return false;
  }
  if (edges != nullptr) {
    bool ok = edges->type == sim::json::Type::kArray;
    for (size_t k = 0; ok && k < edges->items.size(); ++k) {
      const sim::json::Value& e = edges->items[k];
      ok = e.type == sim::json::Type::kArray && e.items.size() == 2 && e.items[0].type == sim::json::Type::kNumber &&
           e.items[1].type == sim::json::Type::kNumber && e.items[0].number >= 0 && e.items[1].number >= 0 &&
           e.items[0].number < graph->vertices.size() && e.items[1].number < graph->vertices.size();
      if (ok) graph->edges.push_back({static_cast<uint32_t>(e.items[0].number), static_cast<uint32_t>(e.items[1].number)});
    }
    if (!ok) {
      std::fprintf(stderr, "plot: %s: \"edges\" must be [[i, j], ...] with valid vertex indices\n", path);
      return false;
    }
  }
  return true;
}

bool load_paths(const char* path, std::vector<sim::PlotPath>* paths) {
  sim::json::Value root;
  if (!load_json(path, &root)) return false;
  const sim::json::Value* list = root.find("paths");
  if (list == nullptr || list->type != sim::json::Type::kArray) {
    std::fprintf(stderr, "plot: %s: expected {\"paths\": [...]}\n", path);
    return false;
  }
  for (size_t k = 0; k < list->items.size(); ++k) {
    const sim::json::Value& p = list->items[k];
    sim::PlotPath out;
    const sim::json::Value* kind = p.find("kind");
    const sim::json::Value* label = p.find("label");
    const sim::json::Value* points = p.find("points");
    if (kind != nullptr && kind->type == sim::json::Type::kString && kind->string == "planned") {
      out.style = sim::PathStyle::kPlanned;
    } else if (kind != nullptr && (kind->type != sim::json::Type::kString || kind->string != "executed")) {
      std::fprintf(stderr, "plot: %s: paths[%zu].kind must be \"planned\" or \"executed\"\n", path, k);
      return false;
    }
    if (label != nullptr && label->type == sim::json::Type::kString) out.label = label->string;
    if (points == nullptr || !read_points(*points, &out.points)) {
      std::fprintf(stderr, "plot: %s: paths[%zu].points must be [[x, y], ...]\n", path, k);
      return false;
    }
    paths->push_back(std::move(out));
  }
  return true;
}

}  // namespace

int run_plot(int argc, char** argv) {
  PlotOptions opt;
  const int parsed = cli::parse_command(
      "plot", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  sim::MazeKind maze;
  if (!sim::parse_maze_kind(opt.maze.c_str(), &maze)) return 2;  // not reached: IsMember lists the same
  const char* out = opt.out.c_str();
  sim::PlotScene scene;
  scene.title = opt.title;
  if (!opt.dataset.empty()) {
    const char* path = opt.dataset.c_str();
    const uint64_t max_episodes = opt.episodes;
    sim::Dataset d;
    std::string error;
    if (sim::read_dataset_file(path, &d, &error) != Status::kOk) {
      std::fprintf(stderr, "plot: %s\n", error.c_str());
      return 1;
    }
    if (d.observation_dim < 2) {
      std::fprintf(stderr, "plot: %s: observations need at least x and y\n", path);
      return 1;
    }
    for (size_t e = 0; e < d.episodes() && e < max_episodes; ++e) {
      sim::PlotPath p;
      p.style = sim::PathStyle::kDataset;
      for (uint32_t r = d.episode_begin(e); r < d.episode_end(e); ++r) {
        p.points.push_back({d.observation(r)[0], d.observation(r)[1]});
      }
      scene.paths.push_back(std::move(p));
    }
  }
  if (!opt.graph.empty() && !load_graph(opt.graph.c_str(), &scene.graph)) return 1;
  if (!opt.paths.empty() && !load_paths(opt.paths.c_str(), &scene.paths)) return 1;
  if (!opt.problems.empty()) {
    const char* path = opt.problems.c_str();
    std::string text, error;
    sim::ProblemFile problems;
    if (!read_text(path, &text) ||
        sim::parse_problems_json(text.data(), text.size(), &problems, &error) != Status::kOk) {
      std::fprintf(stderr, "plot: %s: %s\n", path, error.empty() ? "cannot read" : error.c_str());
      return 1;
    }
    for (const sim::Problem& p : problems.problems) scene.start_goal.push_back({p.start, p.goal});
  }
  const std::string svg = sim::render_svg(sim::MazeLayout::get(maze), scene);
  if (!sim::write_file_bytes(out, svg.data(), svg.size())) {
    std::fprintf(stderr, "plot: cannot write %s\n", out);
    return 1;
  }
  std::printf("wrote %s\n", out);
  if (opt.png) {
    std::string png = out;
    if (png.size() > 4 && png.compare(png.size() - 4, 4, ".svg") == 0) png.resize(png.size() - 4);
    png += ".png";
    std::string why;
    if (sim::svg_to_png(out, png, &why)) {
      std::printf("wrote %s\n", png.c_str());
    } else {
      std::fprintf(stderr, "plot: no PNG: %s\n", why.c_str());
    }
  }
  return 0;
}

}  // namespace xd::tool
