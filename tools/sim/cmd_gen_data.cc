// xdtool gen-data: an OGBench-recipe dataset in a Box2D point maze, or a car dataset in the
// car world (--world car-maze), as xdds or npz.
#include <cstdio>
#include <cstring>
#include <string>

#include "cli_args.h"
#include "commands.h"
#include "xd/host/cli.h"
#include "xd/sim/car_data.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/dataset_io.h"

namespace xd::tool {
namespace {

struct GenDataOptions {
  std::string world = "maze", maze, kind, format, out;
  uint64_t seed = 0, episodes = 0, rows_per_episode = 0;  // 0: not given (the recipe's)
  float noise = -1.0f;                                    // -1: not given (the recipe's)
  float accel_noise = -1.0f, steer_noise = -1.0f;         // car-maze; -1: the recipe's
};

void add_options(CLI::App& app, GenDataOptions* o) {
  app.description(
      "Generates an offline dataset with OGBench's scripted point oracle (stitch, navigate) or\n"
      "random 10-step directions (explore) in the Box2D maze. Defaults follow OGBench:\n"
      "  stitch 5000 x 201 rows, noise 0.5; navigate 1000 x 1001 (giant 500 x 2001), noise 0.5;\n"
      "  explore 2000 x 501, noise 1.0 (this project's choice: OGBench has no point explore).\n"
      "The same seed gives a bit-identical file. Progress goes to stderr.\n"
      "--world car-maze: a kinematic car (x, y, cos, sin, v; actions acceleration, steering)\n"
      "  driven by the Reeds-Shepp expert (stitch, 5000 x 201) or at random (explore, 2000 x 501)\n"
      "  with noise on both controls; rollouts that touch a wall are discarded (docs/car.md).\n"
      "For the drone bridge world see: xdtool gen-data --world drone-bridge --help\n"
      "For a user's map (ROS map_server YAML, MovingAI): xdtool gen-data --map FILE --help");
  app.add_option("--world", o->world, "maze | car-maze | drone-bridge (its own options)")
      ->check(CLI::IsMember({"maze", "car-maze", "drone-bridge"}))
      ->capture_default_str();
  app.add_option("--maze", o->maze, "medium | large | giant")
      ->check(CLI::IsMember({"medium", "large", "giant"}))
      ->required();
  app.add_option("--kind", o->kind, "stitch | navigate | explore")
      ->check(CLI::IsMember({"stitch", "navigate", "explore"}))
      ->required();
  app.add_option("--seed", o->seed, "the data's seed")->transform(cli::integer(0, UINT64_MAX))->required();
  app.add_option("--episodes", o->episodes, "episodes (default: the recipe's, above)")
      ->transform(cli::integer(1, 10000000));
  app.add_option("--rows-per-episode", o->rows_per_episode, "rows per episode (default: the recipe's)")
      ->transform(cli::integer(1, 1000000));
  app.add_option("--noise", o->noise, "action noise sigma (default: the recipe's)")
      ->check(cli::real(0.0, 10.0));
  app.add_option("--accel-noise", o->accel_noise, "car-maze: acceleration noise sigma, m/s^2 (default 0.3)")
      ->check(cli::real(0.0, 10.0));
  app.add_option("--steer-noise", o->steer_noise, "car-maze: steering noise sigma, rad (default 0.05)")
      ->check(cli::real(0.0, 1.0));
  app.add_option("--format", o->format, "xdds | npz (default: npz when FILE ends in .npz, else xdds)")
      ->check(CLI::IsMember({"xdds", "npz"}));
  app.add_option("--out", o->out, "the dataset file to write")->required();
}

void on_progress(uint32_t done, uint32_t total, void* user) { static_cast<ProgressBar*>(user)->update(done, total); }

// gen-data --world drone-bridge (either spelling of the option) goes to the drone recipe.
bool wants_drone_world(int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--world=drone-bridge") == 0) return true;
    if (k + 1 < argc && std::strcmp(argv[k], "--world") == 0 &&
        std::strcmp(argv[k + 1], "drone-bridge") == 0) {
      return true;
    }
  }
  return false;
}

sim::DatasetFormat format_for(const GenDataOptions& opt) {
  const char* out = opt.out.c_str();
  sim::DatasetFormat format = std::strlen(out) > 4 && std::strcmp(out + std::strlen(out) - 4, ".npz") == 0
                                  ? sim::DatasetFormat::kNpz
                                  : sim::DatasetFormat::kXdds;
  if (!opt.format.empty()) (void)sim::parse_dataset_format(opt.format.c_str(), &format);  // checked by CLI11
  return format;
}

int run_gen_data_car(const GenDataOptions& opt, sim::MazeKind maze, sim::DatasetKind kind) {
  if (kind == sim::DatasetKind::kNavigate) {
    std::fprintf(stderr, "gen-data: --world car-maze has the kinds stitch and explore\n");
    return 2;
  }
  sim::CarDatasetRecipe recipe = sim::car_recipe(kind);
  if (opt.episodes != 0) recipe.episodes = static_cast<uint32_t>(opt.episodes);
  if (opt.rows_per_episode != 0) recipe.rows_per_episode = static_cast<uint32_t>(opt.rows_per_episode);
  if (opt.accel_noise >= 0.0f) recipe.accel_noise_mps2 = opt.accel_noise;
  if (opt.steer_noise >= 0.0f) recipe.steer_noise_rad = opt.steer_noise;
  if (opt.noise >= 0.0f) {
    std::fprintf(stderr, "gen-data: --world car-maze takes --accel-noise and --steer-noise, not --noise\n");
    return 2;
  }
  std::fprintf(
      stderr, "gen-data: carmaze-%s-%s, %u episodes x %u rows, noise %.2f m/s^2 and %.3f rad, seed %llu\n",
      sim::maze_kind_name(maze), sim::dataset_kind_name(kind), recipe.episodes, recipe.rows_per_episode,
      recipe.accel_noise_mps2, recipe.steer_noise_rad, static_cast<unsigned long long>(opt.seed));
  ProgressBar bar("episodes");
  const double t0 = monotonic_s();
  sim::Dataset dataset;
  sim::CarDatasetStats stats;
  const Status s = sim::generate_car_dataset(maze, recipe, opt.seed, &dataset, &stats, on_progress, &bar);
  if (s != Status::kOk) {
    std::fprintf(stderr, "gen-data: generation failed: %s%s\n", status_name(s),
                 s == Status::kIterationLimit ? " (every rollout of an episode touched a wall)" : "");
    return 1;
  }
  const double t1 = monotonic_s();
  const sim::DatasetFormat format = format_for(opt);
  std::string error;
  if (sim::write_dataset_file(opt.out, dataset, format, &error) != Status::kOk) {
    std::fprintf(stderr, "gen-data: %s\n", error.c_str());
    return 1;
  }
  const double rows = stats.rows > 0 ? static_cast<double>(stats.rows) : 1.0;
  const uint32_t drawn = stats.episodes + stats.discarded_contact;
  std::printf(
      "wrote %s (%s): %zu episodes, %zu rows; generated in %.2f s (%.1f kept rollouts/s), written in %.2f "
      "s\n",
      opt.out.c_str(), format == sim::DatasetFormat::kNpz ? "npz" : "xdds", dataset.episodes(),
      dataset.rows(), t1 - t0, stats.episodes / (t1 - t0 > 0 ? t1 - t0 : 1e-9), monotonic_s() - t1);
  std::printf(
      "reversing %.1f %% of rows, mean |v| %.3f m/s; discarded for wall contact %u of %u rollouts (%.1f "
      "%%)\n",
      100.0 * static_cast<double>(stats.reversing_rows) / rows, stats.speed_sum_mps / rows,
      stats.discarded_contact, drawn, drawn > 0 ? 100.0 * stats.discarded_contact / drawn : 0.0);
  if (kind == sim::DatasetKind::kStitch) {
    std::printf("goal reached in %u of %u episodes; expert: %u draws without a path, %u replans\n",
                stats.reached, stats.episodes, stats.failed_plans, stats.replans);
  }
  return 0;
}

}  // namespace

int run_gen_data(int argc, char** argv) {
  // The drone inspection world lives in tools/inspect; the maze path is unchanged.
  if (wants_drone_world(argc, argv)) {
#if defined(XD_TOOL_INSPECT)
    return run_gen_data_drone(argc, argv);
#else
    std::fprintf(stderr, "gen-data: this xdtool was built without the drone world (tools/inspect)\n");
    return 2;
#endif
  }
  // A user's map (docs/maps.md): the map-aware expert lives with the evaluator (tools/eval).
  for (int k = 1; k < argc; ++k) {
    if (std::strcmp(argv[k], "--map") == 0 || std::strncmp(argv[k], "--map=", 6) == 0) {
#if defined(XD_TOOL_EVAL)
      return run_gen_data_map(argc, argv);
#else
      std::fprintf(stderr,
                   "gen-data: this xdtool was built without the evaluator (tools/eval) that --map needs\n");
      return 2;
#endif
    }
  }
  GenDataOptions opt;
  const int parsed = cli::parse_command(
      "gen-data", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  sim::MazeKind maze;
  sim::DatasetKind kind;
  if (!sim::parse_maze_kind(opt.maze.c_str(), &maze) || !sim::parse_dataset_kind(opt.kind.c_str(), &kind)) {
    return 2;  // not reached: the option checks above list the same names
  }
  if (opt.world == "car-maze") return run_gen_data_car(opt, maze, kind);
  const uint64_t seed = opt.seed;
  const char* out = opt.out.c_str();
  sim::DatasetRecipe recipe = sim::ogbench_recipe(maze, kind);
  if (opt.episodes != 0) recipe.episodes = static_cast<uint32_t>(opt.episodes);  // given: at least 1
  if (opt.rows_per_episode != 0) recipe.rows_per_episode = static_cast<uint32_t>(opt.rows_per_episode);
  if (opt.noise >= 0.0f) recipe.action_noise = opt.noise;  // given: in [0, 10]
  sim::DatasetFormat format = std::strlen(out) > 4 && std::strcmp(out + std::strlen(out) - 4, ".npz") == 0
                                  ? sim::DatasetFormat::kNpz
                                  : sim::DatasetFormat::kXdds;
  if (!opt.format.empty() && !sim::parse_dataset_format(opt.format.c_str(), &format)) return 2;

  std::fprintf(stderr, "gen-data: pointmaze-%s-%s, %u episodes x %u rows, noise %.2f, seed %llu\n",
               sim::maze_kind_name(maze), sim::dataset_kind_name(kind), recipe.episodes, recipe.rows_per_episode,
               recipe.action_noise, static_cast<unsigned long long>(seed));
  ProgressBar bar("episodes");
  const double t0 = monotonic_s();
  sim::Dataset dataset;
  const Status s = sim::generate_dataset(maze, recipe, seed, &dataset, on_progress, &bar);
  if (s != Status::kOk) {
    std::fprintf(stderr, "gen-data: generation failed: %s\n", status_name(s));
    return 1;
  }
  const double t1 = monotonic_s();
  std::string error;
  if (sim::write_dataset_file(out, dataset, format, &error) != Status::kOk) {
    std::fprintf(stderr, "gen-data: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s (%s): %zu episodes, %zu rows; generated in %.2f s, written in %.2f s\n", out,
              format == sim::DatasetFormat::kNpz ? "npz" : "xdds", dataset.episodes(), dataset.rows(), t1 - t0,
              monotonic_s() - t1);
  return 0;
}

}  // namespace xd::tool
