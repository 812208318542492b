// xdtool gen-data --world drone-bridge: the paper's drone recipe in the procedural bridge world.
#include <cstdio>
#include <cstring>
#include <string>

#include "cli_args.h"
#include "commands.h"
#include "xd/sim/bridge.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/drone_data.h"

namespace xd::tool {
namespace {

void print_usage() {
  std::printf(
      "usage: xdtool gen-data --world drone-bridge [--bridge-seed B] --seed S [--episodes N]\n"
      "                       [--rows-per-episode R] [--plan-margin M] [--format xdds|npz] --out FILE\n"
      "                       [--mesh PREFIX]\n\n"
      "The drone inspection recipe (paper, \"Inspection planning\"): free space on a 0.25 m grid\n"
      "(18-connected, 5 sphere samples per edge, drone radius 0.15 m + M, default 0.05), A* between\n"
      "uniform start/goal pairs in the 10 m world cube, per-axis PID tracking on the double\n"
      "integrator (dt 0.05 s, |a|inf <= 3), 200-step rollouts, colliding ones discarded.\n"
      "Defaults: 5000 episodes x 200 rows, states (p, v) in R^6, actions a in R^3.\n"
      "--mesh PREFIX also writes the bridge as PREFIX.off, PREFIX.obj and PREFIX.parts.\n");
}

void on_progress(uint32_t done, uint32_t total, void* user) { static_cast<ProgressBar*>(user)->update(done, total); }

}  // namespace

int run_gen_data_drone(int argc, char** argv) {
  if (arg_flag(argc, argv, "--help") || arg_flag(argc, argv, "-h")) {
    print_usage();
    return 0;
  }
  static const char* const kKnown[] = {"--world", "--bridge-seed", "--seed", "--episodes", "--rows-per-episode",
                                       "--plan-margin", "--format", "--out", "--mesh", nullptr};
  if (!args_known(argc, argv, kKnown, "gen-data")) return 2;
  uint64_t seed = 0, bridge_seed = 1, v = 0;
  const char* out = arg_value(argc, argv, "--out");
  if (!parse_u64(arg_value(argc, argv, "--seed"), &seed)) {
    std::fprintf(stderr, "gen-data: --seed must be a non-negative integer\n");
    return 2;
  }
  if (const char* b = arg_value(argc, argv, "--bridge-seed"); b != nullptr && !parse_u64(b, &bridge_seed)) {
    std::fprintf(stderr, "gen-data: --bridge-seed must be a non-negative integer\n");
    return 2;
  }
  if (out == nullptr) {
    std::fprintf(stderr, "gen-data: --out FILE is required\n");
    return 2;
  }
  sim::DroneDataRecipe recipe;
  if (const char* e = arg_value(argc, argv, "--episodes")) {
    if (!parse_u64(e, &v) || v == 0 || v > 1000000) {
      std::fprintf(stderr, "gen-data: --episodes must be 1..1000000\n");
      return 2;
    }
    recipe.episodes = static_cast<uint32_t>(v);
  }
  if (const char* r = arg_value(argc, argv, "--rows-per-episode")) {
    if (!parse_u64(r, &v) || v == 0 || v > 100000) {
      std::fprintf(stderr, "gen-data: --rows-per-episode must be 1..100000\n");
      return 2;
    }
    recipe.rows_per_episode = static_cast<uint32_t>(v);
  }
  if (const char* m = arg_value(argc, argv, "--plan-margin")) {
    char* end = nullptr;
    recipe.plan_margin_m = std::strtof(m, &end);
    if (*end != '\0' || !(recipe.plan_margin_m >= 0.0f && recipe.plan_margin_m <= 1.0f)) {
      std::fprintf(stderr, "gen-data: --plan-margin must be a number in [0, 1] (metres)\n");
      return 2;
    }
  }
  sim::DatasetFormat format = std::strlen(out) > 4 && std::strcmp(out + std::strlen(out) - 4, ".npz") == 0
                                  ? sim::DatasetFormat::kNpz
                                  : sim::DatasetFormat::kXdds;
  if (const char* f = arg_value(argc, argv, "--format"); f != nullptr && !sim::parse_dataset_format(f, &format)) {
    std::fprintf(stderr, "gen-data: --format must be xdds or npz\n");
    return 2;
  }
  sim::Bridge bridge;
  sim::BridgeParams bridge_params;
  bridge_params.seed = bridge_seed;
  if (sim::generate_bridge(bridge_params, &bridge) != Status::kOk) {
    std::fprintf(stderr, "gen-data: bridge generation failed\n");
    return 1;
  }
  std::string error;
  if (const char* mesh = arg_value(argc, argv, "--mesh")) {
    const std::string prefix = mesh;
    if (sim::write_off(bridge.mesh, prefix + ".off", &error) != Status::kOk ||
        sim::write_obj(bridge.mesh, prefix + ".obj", &error) != Status::kOk ||
        sim::write_parts(bridge.parts, prefix + ".parts", &error) != Status::kOk) {
      std::fprintf(stderr, "gen-data: %s\n", error.c_str());
      return 1;
    }
    std::printf("wrote %s.off/.obj/.parts: %zu parts, %zu vertices, %zu triangles\n", mesh, bridge.parts.size(),
                bridge.mesh.vertices.size(), bridge.mesh.triangles.size());
  }
  std::fprintf(stderr, "gen-data: drone-bridge (bridge seed %llu, %zu parts), %u episodes x %u rows, seed %llu\n",
               static_cast<unsigned long long>(bridge_seed), bridge.parts.size(), recipe.episodes,
               recipe.rows_per_episode, static_cast<unsigned long long>(seed));
  ProgressBar bar("trajectories");
  const double t0 = monotonic_s();
  sim::Dataset dataset;
  sim::DroneDataStats stats;
  const Status s = sim::generate_drone_dataset(bridge, sim::DroneParams{}, recipe, seed, &dataset, &stats, on_progress, &bar);
  if (s != Status::kOk) {
    std::fprintf(stderr, "gen-data: generation failed: %s (%u attempts)\n", status_name(s), stats.attempts);
    return 1;
  }
  const double t1 = monotonic_s();
  if (sim::write_dataset_file(out, dataset, format, &error) != Status::kOk) {
    std::fprintf(stderr, "gen-data: %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "wrote %s (%s): %zu episodes, %zu rows; grid %u vertices (%u free); %u attempts, discarded %u no path, "
      "%u contact, %u out of box; generated in %.2f s, written in %.2f s\n",
      out, format == sim::DatasetFormat::kNpz ? "npz" : "xdds", dataset.episodes(), dataset.rows(), stats.grid_vertices,
      stats.grid_free_vertices, stats.attempts, stats.discarded_no_path, stats.discarded_contact,
      stats.discarded_out_of_box, t1 - t0, monotonic_s() - t1);
  return 0;
}

}  // namespace xd::tool
