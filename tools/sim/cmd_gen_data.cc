// xdtool gen-data: an OGBench-recipe dataset in a Box2D point maze, as xdds or npz.
#include <cstdio>
#include <cstring>
#include <string>

#include "cli_args.h"
#include "commands.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/dataset_io.h"

namespace xd::tool {
namespace {

void print_usage() {
  std::printf(
      "usage: xdtool gen-data [--world maze] --maze medium|large|giant --kind stitch|navigate|explore --seed S\n"
      "                       [--episodes N] [--rows-per-episode R] [--noise SIGMA]\n"
      "                       [--format xdds|npz] --out FILE\n\n"
      "Generates an offline dataset with OGBench's scripted point oracle (stitch, navigate) or\n"
      "random 10-step directions (explore) in the Box2D maze. Defaults follow OGBench:\n"
      "  stitch 5000 x 201 rows, noise 0.5; navigate 1000 x 1001 (giant 500 x 2001), noise 0.5;\n"
      "  explore 2000 x 501, noise 1.0 (this project's choice: OGBench has no point explore).\n"
      "The same seed gives a bit-identical file. --format defaults to npz when FILE ends in\n"
      ".npz, else xdds. Progress goes to stderr.\n"
      "For the drone bridge world see: xdtool gen-data --world drone-bridge --help\n");
}

void on_progress(uint32_t done, uint32_t total, void* user) { static_cast<ProgressBar*>(user)->update(done, total); }

}  // namespace

int run_gen_data(int argc, char** argv) {
  if (arg_flag(argc, argv, "--help") || arg_flag(argc, argv, "-h")) {
    print_usage();
    return 0;
  }
  // The drone inspection world lives in tools/inspect (issue 10); the maze path is unchanged.
  const char* world = arg_value(argc, argv, "--world", "maze");
  if (std::strcmp(world, "drone-bridge") == 0) {
#if defined(XD_TOOL_INSPECT)
    return run_gen_data_drone(argc, argv);
#else
    std::fprintf(stderr, "gen-data: this xdtool was built without the drone world (tools/inspect)\n");
    return 2;
#endif
  }
  if (std::strcmp(world, "maze") != 0) {
    std::fprintf(stderr, "gen-data: --world must be maze or drone-bridge\n");
    return 2;
  }
  static const char* const kKnown[] = {"--world", "--maze", "--kind", "--seed", "--episodes", "--rows-per-episode",
                                       "--noise", "--format", "--out", nullptr};
  if (!args_known(argc, argv, kKnown, "gen-data")) return 2;
  sim::MazeKind maze;
  sim::DatasetKind kind;
  uint64_t seed = 0;
  const char* out = arg_value(argc, argv, "--out");
  if (!sim::parse_maze_kind(arg_value(argc, argv, "--maze"), &maze)) {
    std::fprintf(stderr, "gen-data: --maze must be medium, large or giant\n");
    return 2;
  }
  if (!sim::parse_dataset_kind(arg_value(argc, argv, "--kind"), &kind)) {
    std::fprintf(stderr, "gen-data: --kind must be stitch, navigate or explore\n");
    return 2;
  }
  if (!parse_u64(arg_value(argc, argv, "--seed"), &seed)) {
    std::fprintf(stderr, "gen-data: --seed must be an integer in 0..18446744073709551615\n");
    return 2;
  }
  if (out == nullptr) {
    std::fprintf(stderr, "gen-data: --out FILE is required\n");
    return 2;
  }
  sim::DatasetRecipe recipe = sim::ogbench_recipe(maze, kind);
  uint64_t v = 0;
  if (const char* e = arg_value(argc, argv, "--episodes")) {
    if (!parse_u64(e, &v) || v == 0 || v > 10000000) {
      std::fprintf(stderr, "gen-data: --episodes must be 1..10000000\n");
      return 2;
    }
    recipe.episodes = static_cast<uint32_t>(v);
  }
  if (const char* r = arg_value(argc, argv, "--rows-per-episode")) {
    if (!parse_u64(r, &v) || v == 0 || v > 1000000) {
      std::fprintf(stderr, "gen-data: --rows-per-episode must be 1..1000000\n");
      return 2;
    }
    recipe.rows_per_episode = static_cast<uint32_t>(v);
  }
  if (const char* n = arg_value(argc, argv, "--noise")) {
    char* end = nullptr;
    recipe.action_noise = std::strtof(n, &end);
    if (*end != '\0' || !(recipe.action_noise >= 0.0f && recipe.action_noise <= 10.0f)) {
      std::fprintf(stderr, "gen-data: --noise must be a number in [0, 10]\n");
      return 2;
    }
  }
  sim::DatasetFormat format = std::strlen(out) > 4 && std::strcmp(out + std::strlen(out) - 4, ".npz") == 0
                                  ? sim::DatasetFormat::kNpz
                                  : sim::DatasetFormat::kXdds;
  if (const char* f = arg_value(argc, argv, "--format")) {
    if (!sim::parse_dataset_format(f, &format)) {
      std::fprintf(stderr, "gen-data: --format must be xdds or npz\n");
      return 2;
    }
  }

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
