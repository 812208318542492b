// xdtool gen-data --world drone-bridge: the paper's drone recipe in the procedural bridge world.
#include <cstdio>
#include <cstring>
#include <string>

#include "cli_args.h"
#include "commands.h"
#include "xd/host/cli.h"
#include "xd/sim/bridge.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/drone_data.h"

namespace xd::tool {
namespace {

struct DroneDataOptions {
  std::string world, format, out, mesh;
  uint64_t seed = 0, bridge_seed = 1, episodes = 0, rows_per_episode = 0;
  float plan_margin_m = 0.0f;
};

void add_options(CLI::App& app, DroneDataOptions* o, const sim::DroneDataRecipe& defaults) {
  app.description(
      "The drone inspection recipe (paper, \"Inspection planning\"): free space on a 0.25 m grid\n"
      "(18-connected, 5 sphere samples per edge, drone radius 0.15 m + M, default 0.05), A* between\n"
      "uniform start/goal pairs in the 10 m world cube, per-axis PID tracking on the double\n"
      "integrator (dt 0.05 s, |a|inf <= 3), 200-step rollouts, colliding ones discarded.\n"
      "States (p, v) in R^6, actions a in R^3.");
  o->episodes = defaults.episodes;
  o->rows_per_episode = defaults.rows_per_episode;
  o->plan_margin_m = defaults.plan_margin_m;
  app.add_option("--world", o->world, "drone-bridge")->check(CLI::IsMember({"drone-bridge"}))->required();
  app.add_option("--bridge-seed", o->bridge_seed, "the bridge's seed")
      ->transform(cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "the data's seed")->transform(cli::integer(0, UINT64_MAX))->required();
  app.add_option("--episodes", o->episodes, "trajectories")
      ->transform(cli::integer(1, 1000000))
      ->capture_default_str();
  app.add_option("--rows-per-episode", o->rows_per_episode, "rows per trajectory")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--plan-margin", o->plan_margin_m, "metres added to the drone radius for the A* plans")
      ->check(cli::real(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--format", o->format, "xdds | npz (default: npz when FILE ends in .npz, else xdds)")
      ->check(CLI::IsMember({"xdds", "npz"}));
  app.add_option("--out", o->out, "the dataset file to write")->required();
  app.add_option("--mesh", o->mesh, "also write the bridge as PREFIX.off, PREFIX.obj and PREFIX.parts");
}

void on_progress(uint32_t done, uint32_t total, void* user) {
  static_cast<ProgressBar*>(user)->update(done, total);
}

}  // namespace

int run_gen_data_drone(int argc, char** argv) {
  sim::DroneDataRecipe recipe;
  DroneDataOptions opt;
  const int parsed = cli::parse_command(
      "gen-data", [&](CLI::App& app) { add_options(app, &opt, recipe); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  const uint64_t seed = opt.seed, bridge_seed = opt.bridge_seed;
  const char* out = opt.out.c_str();
  recipe.episodes = static_cast<uint32_t>(opt.episodes);
  recipe.rows_per_episode = static_cast<uint32_t>(opt.rows_per_episode);
  recipe.plan_margin_m = opt.plan_margin_m;
  sim::DatasetFormat format = std::strlen(out) > 4 && std::strcmp(out + std::strlen(out) - 4, ".npz") == 0
                                  ? sim::DatasetFormat::kNpz
                                  : sim::DatasetFormat::kXdds;
  if (!opt.format.empty() && !sim::parse_dataset_format(opt.format.c_str(), &format)) return 2;
  sim::Bridge bridge;
  sim::BridgeParams bridge_params;
  bridge_params.seed = bridge_seed;
  if (sim::generate_bridge(bridge_params, &bridge) != Status::kOk) {
    std::fprintf(stderr, "gen-data: bridge generation failed\n");
    return 1;
  }
  std::string error;
  if (!opt.mesh.empty()) {
    const char* mesh = opt.mesh.c_str();
    const std::string prefix = mesh;
    if (sim::write_off(bridge.mesh, prefix + ".off", &error) != Status::kOk ||
        sim::write_obj(bridge.mesh, prefix + ".obj", &error) != Status::kOk ||
        sim::write_parts(bridge.parts, prefix + ".parts", &error) != Status::kOk) {
      std::fprintf(stderr, "gen-data: %s\n", error.c_str());
      return 1;
    }
    std::printf("wrote %s.off/.obj/.parts: %zu parts, %zu vertices, %zu triangles\n", mesh,
                bridge.parts.size(), bridge.mesh.vertices.size(), bridge.mesh.triangles.size());
  }
  std::fprintf(stderr,
               "gen-data: drone-bridge (bridge seed %llu, %zu parts), %u episodes x %u rows, seed %llu\n",
               static_cast<unsigned long long>(bridge_seed), bridge.parts.size(), recipe.episodes,
               recipe.rows_per_episode, static_cast<unsigned long long>(seed));
  ProgressBar bar("trajectories");
  const double t0 = monotonic_s();
  sim::Dataset dataset;
  sim::DroneDataStats stats;
  const Status s = sim::generate_drone_dataset(bridge, sim::DroneParams{}, recipe, seed, &dataset, &stats,
                                               on_progress, &bar);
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
      out, format == sim::DatasetFormat::kNpz ? "npz" : "xdds", dataset.episodes(), dataset.rows(),
      stats.grid_vertices, stats.grid_free_vertices, stats.attempts, stats.discarded_no_path,
      stats.discarded_contact, stats.discarded_out_of_box, t1 - t0, monotonic_s() - t1);
  return 0;
}

}  // namespace xd::tool
