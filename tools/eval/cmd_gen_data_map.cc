// xdtool gen-data --map: an OGBench-style dataset for the point on a user's map (map_dataset.h).
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "cli_args.h"
#include "commands.h"
#include "map_dataset.h"
#include "optimal_steps.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/map_file.h"
#include "xd/sim/maze_world.h"
#include "xd/host/cli.h"

namespace xd::tool {
namespace {

struct GenMapOptions {
  std::string map, kind, format, out;
  double map_cell_m = 1.0;
  uint64_t seed = 0, episodes = 0, rows_per_episode = 0, min_steps = 40, max_steps = 120;
  float noise = -1.0f;
};

void add_options(CLI::App& app, GenMapOptions* o) {
  app.description(
      "Generates an offline dataset for the point on a user's map (docs/maps.md): stitch (the map-aware\n"
      "expert between free places 40..120 optimum steps apart, 5000 x 201 rows, noise 0.5) or explore\n"
      "(random 10-step directions, 2000 x 501 rows, noise 1.0). The same seed gives a bit-identical file.");
  app.add_option("--map", o->map, "FILE.yaml (ROS map_server) or FILE.map (MovingAI)")->required();
  app.add_option("--map-cell-m", o->map_cell_m, "metres per character of a MovingAI .map file")
      ->check(cli::real(0.01, 1000.0))
      ->capture_default_str();
  app.add_option("--kind", o->kind, "stitch | explore")
      ->check(CLI::IsMember({"stitch", "explore"}))
      ->required();
  app.add_option("--seed", o->seed, "the data's seed")->transform(cli::integer(0, UINT64_MAX))->required();
  app.add_option("--episodes", o->episodes, "episodes (default: the recipe's)")
      ->transform(cli::integer(1, 10000000));
  app.add_option("--rows-per-episode", o->rows_per_episode, "rows per episode (default: the recipe's)")
      ->transform(cli::integer(1, 1000000));
  app.add_option("--noise", o->noise, "action noise sigma (default: the recipe's)")
      ->check(cli::real(0.0, 10.0));
  app.add_option("--min-steps", o->min_steps, "stitch: least optimum from start to goal (env steps)")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--max-steps", o->max_steps, "stitch: most optimum from start to goal (env steps)")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--format", o->format, "xdds | npz (default: npz when FILE ends in .npz, else xdds)")
      ->check(CLI::IsMember({"xdds", "npz"}));
  app.add_option("--out", o->out, "the dataset file to write")->required();
}

void on_progress(uint32_t done, uint32_t total, void* user) {
  static_cast<ProgressBar*>(user)->update(done, total);
}

}  // namespace

int run_gen_data_map(int argc, char** argv) {
  GenMapOptions opt;
  const int parsed = cli::parse_command(
      "gen-data", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  if (opt.min_steps > opt.max_steps) {
    std::fprintf(stderr, "gen-data: --min-steps is above --max-steps\n");
    return 2;
  }
  sim::DatasetKind kind;
  if (!sim::parse_dataset_kind(opt.kind.c_str(), &kind)) return 2;  // not reached: IsMember
  sim::MapFileOptions map_options;
  map_options.movingai_cell_m = opt.map_cell_m;
  sim::LoadedMap map;
  std::string error;
  if (sim::load_map_file(opt.map, map_options, &map, &error) != Status::kOk) {
    std::fprintf(stderr, "gen-data: %s\n", error.c_str());
    return 1;
  }
  eval::MapDatasetRecipe recipe = eval::map_recipe(kind);
  if (opt.episodes != 0) recipe.episodes = static_cast<uint32_t>(opt.episodes);
  if (opt.rows_per_episode != 0) recipe.rows_per_episode = static_cast<uint32_t>(opt.rows_per_episode);
  if (opt.noise >= 0.0f) recipe.action_noise = opt.noise;
  recipe.stitch_min_steps = static_cast<int>(opt.min_steps);
  recipe.stitch_max_steps = static_cast<int>(opt.max_steps);
  const std::string out = opt.out;
  sim::DatasetFormat format = out.size() > 4 && out.compare(out.size() - 4, 4, ".npz") == 0
                                  ? sim::DatasetFormat::kNpz
                                  : sim::DatasetFormat::kXdds;
  if (!opt.format.empty() && !sim::parse_dataset_format(opt.format.c_str(), &format)) return 2;
  const std::string name = std::filesystem::path(opt.map).stem().string();
  std::fprintf(stderr, "gen-data: pointmap-%s-%s on %s, %u episodes x %u rows, noise %.2f, seed %llu\n",
               name.c_str(), sim::dataset_kind_name(kind), opt.map.c_str(), recipe.episodes,
               recipe.rows_per_episode, recipe.action_noise, static_cast<unsigned long long>(opt.seed));
  const eval::OptimalSteps optimum(map.walls, sim::kAgentRadius_m);
  ProgressBar bar("episodes");
  const double t0 = monotonic_s();
  sim::Dataset dataset;
  const Status s = eval::generate_map_dataset(map.walls, optimum, name, recipe, opt.seed, &dataset, &error,
                                              on_progress, &bar);
  if (s != Status::kOk) {
    std::fprintf(stderr, "gen-data: %s: generation failed: %s%s%s\n", opt.map.c_str(), status_name(s),
                 error.empty() ? "" : ": ", error.c_str());
    return 1;
  }
  const double t1 = monotonic_s();
  if (sim::write_dataset_file(out, dataset, format, &error) != Status::kOk) {
    std::fprintf(stderr, "gen-data: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s (%s): %zu episodes, %zu rows; generated in %.2f s, written in %.2f s\n", out.c_str(),
              format == sim::DatasetFormat::kNpz ? "npz" : "xdds", dataset.episodes(), dataset.rows(),
              t1 - t0, monotonic_s() - t1);
  return 0;
}

}  // namespace xd::tool
