// xdtool make-pack: a user's map to a planner pack in one command (docs/maps.md). The recipe is
// the point maze's (tools/learn/reproduce_packs.sh, large maze): data on the map, TDR (gamma
// 0.99, then 0.999, n-step 64), graph (N 2000, k 30, alpha from 8 up to connected), denoiser,
// int8 export with the parity check, then a closed-loop check on random problems of the map.
// The trainers, the exporter and the evaluator run in this process (tools/learn, tools/eval);
// their step counts come from the throughput measured here, so the recipe fits --minutes.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "closed_loop.h"
#include "cli_args.h"
#include "commands.h"
#include "eval_common.h"
#include "graph_builder.h"
#include "learn_data.h"
#include "make_pack_budget.h"
#include "map_dataset.h"
#include "map_problems.h"
#include "optimal_steps.h"
#include "pack_export.h"
#include "run_state.h"
#include "trainers.h"
#include "xd/hal/posix_clock.h"
#include "xd/host/atomic_file.h"
#include "xd/host/cli.h"
#include "xd/host/file_reader.h"
#include "xd/planners/planner_pack.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/map_file.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/problems_json.h"

namespace xd::tool {
namespace {

namespace mp = make_pack;
namespace fs = std::filesystem;

struct MakePackOptions {
  std::string map, vehicle = "point", out, run;
  double minutes = 60.0, map_cell_m = 1.0;
  bool restart = false, quiet = false;
  uint64_t seed = 1, stitch_episodes = 5000, explore_episodes = 200, graph_n = 2000, graph_k = 30,
           check_problems = 100, probe_steps = 100, max_tdr_steps = 12000, max_denoiser_steps = 100000;
};

void add_options(CLI::App& app, MakePackOptions* o) {
  app.description(
      "Makes a planner pack for a user's map in one command (docs/maps.md): data on the map (the\n"
      "map-aware expert between free places, plus random exploration), TDR, graph, denoiser, int8\n"
      "export with the parity check, then a closed-loop check on random problems of the map. The\n"
      "step counts are chosen from the trainers' throughput measured first, so that the whole\n"
      "recipe fits --minutes. Checkpoints and the progress file live in --run DIR (default\n"
      "~/.cache/xdiffuser/runs/make-pack-<out's name>); running the same command again resumes an\n"
      "interrupted run there. --out is written (atomically) only at the end. Exit 1: a bad map, an\n"
      "unwritable --out, a failed stage; exit 2: a usage error or a budget too small.");
  app.add_option("--map", o->map, "FILE.yaml (ROS map_server) or FILE.map (MovingAI)")->required();
  app.add_option("--map-cell-m", o->map_cell_m, "metres per character of a MovingAI .map file")
      ->check(cli::real(0.01, 1000.0))
      ->capture_default_str();
  app.add_option("--vehicle", o->vehicle, "point | car")
      ->check(CLI::IsMember({"point", "car"}))
      ->capture_default_str();
  app.add_option("--minutes", o->minutes, "wall-clock budget of the whole recipe")
      ->check(cli::real(0.05, 100000.0))
      ->capture_default_str();
  app.add_option("--out", o->out, "the pack to write (.xdp)")->required();
  app.add_option("--run", o->run, "run directory: data, checkpoints, progress (resumed when it holds one)");
  app.add_flag("--restart", o->restart, "discard the run directory's make-pack files and start afresh");
  app.add_option("--seed", o->seed, "seed of the data, the training and the check problems")
      ->transform(cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--stitch-episodes", o->stitch_episodes, "expert episodes of 201 rows")
      ->transform(cli::integer(1, 1000000))
      ->capture_default_str();
  app.add_option("--explore-episodes", o->explore_episodes, "random-exploration episodes of 501 rows")
      ->transform(cli::integer(0, 1000000))
      ->capture_default_str();
  app.add_option("--graph-n", o->graph_n, "graph vertices N")
      ->transform(cli::integer(2, 100000))
      ->capture_default_str();
  app.add_option("--graph-k", o->graph_k, "graph nearest neighbours k")
      ->transform(cli::integer(1, 1024))
      ->capture_default_str();
  app.add_option("--check-problems", o->check_problems, "random problems of the closed-loop check")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--probe-steps", o->probe_steps, "steps of each trainer timed to plan the budget")
      ->transform(cli::integer(2, 100000))
      ->capture_default_str();
  app.add_option("--max-tdr-steps", o->max_tdr_steps, "cap of the TDR's steps")
      ->transform(cli::integer(1, 100000000))
      ->capture_default_str();
  app.add_option("--max-denoiser-steps", o->max_denoiser_steps, "cap of the denoiser's steps")
      ->transform(cli::integer(1, 100000000))
      ->capture_default_str();
  app.add_flag("--quiet", o->quiet, "no trainer progress lines (the stage lines stay)");
}

// Wall time of this session plus the sessions before it (the run state's spent_ms).
class Budget {
 public:
  Budget(double budget_s, double spent_before_s) : budget_s_(budget_s), before_s_(spent_before_s) {}
  double spent_s() const { return before_s_ + monotonic_s() - start_s_; }
  double left_s() const { return budget_s_ - spent_s(); }
  double budget_s() const { return budget_s_; }

 private:
  double budget_s_, before_s_;
  double start_s_ = monotonic_s();
};

std::string clock_text(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char text[32];
  std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

void say(const Budget& budget, const char* stage, const std::string& what) {
  std::printf("make-pack [%s elapsed, %s left of %s] %s: %s\n", clock_text(budget.spent_s()).c_str(),
              clock_text(budget.left_s()).c_str(), clock_text(budget.budget_s()).c_str(), stage,
              what.c_str());
  std::fflush(stdout);
}

uint64_t fnv1a(uint64_t h, const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

uint64_t world_hash(const sim::WallMap& walls) {
  uint64_t h = 1469598103934665603ull;
  for (const sim::WallRect& w : walls.walls()) {
    const float v[4] = {w.center.x, w.center.y, w.half_x_m, w.half_y_m};
    h = fnv1a(h, v, sizeof v);
  }
  const float b[4] = {walls.min_corner().x, walls.min_corner().y, walls.max_corner().x, walls.max_corner().y};
  return fnv1a(h, b, sizeof b);
}

uint64_t recipe_hash(const MakePackOptions& o) {
  const uint64_t v[] = {o.seed,
                        o.stitch_episodes,
                        o.explore_episodes,
                        o.graph_n,
                        o.graph_k,
                        o.check_problems,
                        o.probe_steps,
                        o.max_tdr_steps,
                        o.max_denoiser_steps,
                        static_cast<uint64_t>(std::llround(o.minutes * 1000.0))};
  return fnv1a(1469598103934665603ull, v, sizeof v);
}

// Stitch and explore episodes in one dataset, the explore ones spread evenly among the stitch
// ones: the trainers hold out the last episodes, which must not all be of one kind.
sim::Dataset interleave(const sim::Dataset& stitch, const sim::Dataset& explore, const std::string& env) {
  sim::Dataset out;
  out.env = env;
  out.observation_dim = stitch.observation_dim;
  out.action_dim = stitch.action_dim;
  auto append = [&](const sim::Dataset& d, size_t e) {
    const size_t b = d.episode_begin(e), end = d.episode_end(e);
    out.observations.insert(out.observations.end(), d.observations.begin() + b * d.observation_dim,
                            d.observations.begin() + end * d.observation_dim);
    out.actions.insert(out.actions.end(), d.actions.begin() + b * d.action_dim,
                       d.actions.begin() + end * d.action_dim);
    out.episode_ends.push_back(static_cast<uint32_t>(out.rows()));
  };
  const size_t s = stitch.episodes(), x = explore.episodes();
  size_t next_explore = 0;
  for (size_t e = 0; e < s; ++e) {
    append(stitch, e);
    // After stitch episode e, the explore episodes due by then ((e + 1) x / s of them).
    while (next_explore < x && next_explore < (e + 1) * x / s) append(explore, next_explore++);
  }
  while (next_explore < x) append(explore, next_explore++);
  return out;
}

// The pack's default segments K by the map's extent, as the mazes' (medium 32 x 32 m: 3, large
// 48 x 36 m: 6, giant 64 x 48 m: 8); the adaptive horizon sizes each plan within it.
uint32_t segments_for(const sim::WallMap& walls) {
  const double area = static_cast<double>(walls.max_corner().x - walls.min_corner().x) *
                      static_cast<double>(walls.max_corner().y - walls.min_corner().y);
  return area <= 1200.0 ? 3 : area <= 2400.0 ? 6 : 8;
}

std::string write_state(const std::string& run, mp::RunState state, const Budget& budget) {
  state.spent_ms = static_cast<uint64_t>(std::llround(budget.spent_s() * 1000.0));
  return host::write_file_atomically(run + "/make-pack.state", mp::format_run_state(state));
}

// save_float_net / save_graph write in place: through a temporary and a rename, so a run
// interrupted while saving never leaves half a file where a stage's output belongs.
template <typename Save, typename Thing>
std::string save_replacing(const std::string& path, const Thing& thing, Save save) {
  const std::string tmp = path + ".tmp";
  std::string err = save(tmp, thing);
  std::error_code ec;
  if (err.empty()) fs::rename(tmp, path, ec);
  if (err.empty() && ec) err = path + ": " + ec.message();
  if (!err.empty()) fs::remove(tmp, ec);
  return err;
}

// "" when --out can be written: its directory exists and is writable, it is not a directory.
std::string out_error(const std::string& out) {
  std::error_code ec;
  if (fs::is_directory(out, ec)) return out + " is a directory";
  const fs::path parent = fs::path(out).parent_path();
  const std::string dir = parent.empty() ? "." : parent.string();
  if (!fs::is_directory(dir, ec)) return out + ": the directory " + dir + " does not exist";
  if (access(dir.c_str(), W_OK) != 0) return out + ": the directory " + dir + " is not writable";
  if (fs::exists(out, ec) && access(out.c_str(), W_OK) != 0) return out + " is not writable";
  return "";
}

std::string default_run(const std::string& out) {
  const char* home = std::getenv("HOME");
  return std::string(home != nullptr && *home != '\0' ? home : ".") + "/.cache/xdiffuser/runs/make-pack-" +
         fs::path(out).stem().string();
}

// The files make-pack keeps in a run directory (--restart removes exactly these).
const char* const kRunFiles[] = {"make-pack.state", "data.xdds",     "tdr.ckpt",      "tdr.xdfn",
                                 "graph.xdg",       "denoiser.ckpt", "denoiser.xdfn", "pack.xdp",
                                 "problems.json",   "check.txt"};

// The recipe's estimated cost after training (graph, export with up to three calibrations, the
// check's episodes), for the budget. Measured on the 9 x 12 test maze at N 2000 (docs/maps.md).
double reserve_after_training_s(const MakePackOptions& o) {
  const double n = static_cast<double>(o.graph_n) / 2000.0;
  return 5.0 + 4.0 * n * n + 25.0 + 1.5 * static_cast<double>(o.check_problems);
}
double reserve_after_denoiser_s(const MakePackOptions& o) {
  return 25.0 + 1.5 * static_cast<double>(o.check_problems);
}

struct Trainers {
  const sim::Dataset* data;
  std::string run;
  uint64_t seed;
  bool quiet;
};

learn::TdrTrainOptions tdr_options(const Trainers& t, uint32_t steps, double gamma) {
  learn::TdrTrainOptions o;
  o.common.steps = steps;
  o.common.batch = 512;
  o.common.learning_rate = 3e-4f;
  o.common.seed = t.seed;
  o.common.out_dir = t.run;
  o.common.resume = true;
  o.common.checkpoint_every = 1000;
  o.common.progress_every = 500;
  o.common.quiet = t.quiet;
  o.gamma = gamma;
  o.n_step_max = 64;
  return o;
}

learn::DenoiserTrainOptions denoiser_options(const Trainers& t, uint32_t steps) {
  learn::DenoiserTrainOptions o;
  o.common.steps = steps;
  o.common.batch = 256;
  o.common.learning_rate = 2e-4f;
  o.common.seed = t.seed;
  o.common.out_dir = t.run;
  o.common.resume = true;
  o.common.checkpoint_every = 1000;
  o.common.progress_every = 2000;
  o.common.quiet = t.quiet;
  o.common.warmup_steps = std::min<uint32_t>(1000, steps / 10);
  o.common.lr_final_ratio = 0.1f;
  return o;
}

// Steps of each trainer in a scratch directory, timed; steps per second (0 on failure).
double probe_rate(const Trainers& t, bool tdr, uint32_t steps, std::string* error) {
  Trainers scratch = t;
  scratch.run = t.run + "/probe";
  scratch.quiet = true;
  std::error_code ec;
  fs::remove_all(scratch.run, ec);
  fs::create_directories(scratch.run, ec);
  const double t0 = monotonic_s();
  learn::FloatNet net;
  *error = tdr ? learn::train_tdr(*t.data, tdr_options(scratch, steps, 0.99), &net)
               : learn::train_denoiser(*t.data, denoiser_options(scratch, steps), &net);
  const double seconds = monotonic_s() - t0;
  fs::remove_all(scratch.run, ec);
  return error->empty() && seconds > 0.0 ? steps / seconds : 0.0;
}

constexpr uint32_t kFirstPieceSteps = 200;

// Trains in pieces of 1000 steps (the checkpoint interval, so that a resumed run continues
// exactly where the pieces would have) up to *total, on the schedule of *total; before each
// piece, cuts *total to what fits in the time left minus reserve_s, or (extend_cap > 0) raises
// it up to extend_cap when the trainer runs ahead of its plan. After each piece,
// after_piece(*total) records the progress. "" or the trainer's error.
// extend_left() gives the seconds the trainer may fill when it raises its steps.
// first_half_only: raise only in the first half (a decaying learning rate).
template <typename Train, typename AfterPiece, typename ExtendLeft>
std::string train_in_pieces(const char* stage, Budget& budget, uint32_t first, uint32_t* total,
                            double planned_rate, double reserve_s, uint32_t extend_cap, bool first_half_only,
                            ExtendLeft extend_left, Train train, AfterPiece after_piece) {
  uint32_t done = first;
  double rate = planned_rate;
  bool measured = false;  // the rate is this session's (not the plan's, nor a resumed no-op piece's)
  while (done < *total) {
    if (extend_cap > 0 && measured) {
      const uint32_t raised =
          mp::extend_total(done, *total, extend_cap, rate, extend_left(), first_half_only);
      if (raised > *total) {
        say(budget, stage,
            "ahead of the plan: raising " + std::to_string(*total) + " to " + std::to_string(raised) +
                " steps");
        *total = raised;
      }
    }
    const uint32_t fitted = mp::fit_total(done, *total, rate, budget.left_s() - reserve_s);
    if (fitted < *total) {
      say(budget, stage,
          "behind the plan: stopping at " + std::to_string(fitted) + " of " + std::to_string(*total) +
              " steps");
      *total = fitted;
      if (done >= *total) break;
    }
    // The pieces end at the phase's first + 200 (a first measure of the rate, so that a trainer
    // ahead of its plan can raise its steps early) and at the multiples of 1000 after it.
    const uint32_t stop = std::min(
        *total, done < first + kFirstPieceSteps ? first + kFirstPieceSteps : (done / 1000 + 1) * 1000);
    const double t0 = monotonic_s();
    const std::string err = train(*total, stop);
    if (!err.empty()) return err;
    const double seconds = monotonic_s() - t0;
    // A piece the checkpoint had already passed trains nothing: its time says nothing of the rate.
    if (seconds > 1.0 && stop - done >= kFirstPieceSteps) {
      rate = (stop - done) / seconds;
      measured = true;
    }
    done = stop;
    char text[160];
    std::snprintf(text, sizeof text, "%u/%u steps, %.1f steps/s", done, *total, rate);
    say(budget, stage, text);
    const std::string err_after = after_piece(*total);
    if (!err_after.empty()) return err_after;
  }
  return "";
}

struct CheckResult {
  uint32_t episodes = 0, successes = 0, ratio_count = 0;
  double ratio_sum = 0.0;
  uint64_t heap = 0;
  std::vector<uint64_t> latency_us;
};

CheckResult closed_loop_check(planners::Planner& planner, const sim::WallMap& walls,
                              const eval::OptimalSteps& optimum, const std::vector<sim::Problem>& problems,
                              planners::Method method, const Clock& clock) {
  eval::EpisodeConfig ec;  // xdtool eval --map's defaults (one seed)
  ec.request.method = method;
  ec.request.precision = planners::Precision::kInt8;
  ec.request.candidates = 1;
  ec.request.ddim_steps = 0;
  ec.request.segments = 0;
  ec.request.guidance_scale = 0.8f;
  ec.request.link_k = planner.pack().meta().graph_k;
  ec.request.horizon = planners::HorizonMode::kAdaptive;
  ec.follower.max_replans = 10;
  ec.deadline_us = 50000;
  CheckResult r;
  for (size_t n = 0; n < problems.size(); ++n) {
    ec.request.seed = n;
    const eval::EpisodeResult e = eval::run_episode(planner, walls, problems[n], ec, clock);
    ++r.episodes;
    r.heap += e.heap_allocations;
    r.latency_us.insert(r.latency_us.end(), e.plan_latency_us.begin(), e.plan_latency_us.end());
    if (!e.success) continue;
    ++r.successes;
    const int best = optimum.steps(problems[n].start, problems[n].goal);
    if (best > 0) {
      r.ratio_sum += static_cast<double>(e.steps_to_goal) / best;
      ++r.ratio_count;
    }
  }
  return r;
}

std::string describe_check(const char* method, const CheckResult& r) {
  char text[256];
  std::snprintf(text, sizeof text,
                "%s: success %.1f %% (%u/%u), time over the optimum %.3fx, plan p50 %.1f ms, heap after "
                "configure %llu",
                method, r.episodes ? 100.0 * r.successes / r.episodes : 0.0, r.successes, r.episodes,
                r.ratio_count ? r.ratio_sum / r.ratio_count : 0.0,
                eval::percentile(r.latency_us, 50) / 1000.0, static_cast<unsigned long long>(r.heap));
  return text;
}

int fail(const char* what, const std::string& why, int code = 1) {
  std::fprintf(stderr, "make-pack: %s%s%s\n", what, *what != '\0' ? ": " : "", why.c_str());
  return code;
}

}  // namespace

int run_make_pack(int argc, char** argv) {
  MakePackOptions opt;
  const int parsed = cli::parse_command(
      "make-pack", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  if (opt.vehicle == "car") {
    return fail("",
                "--vehicle car is not available on a user's map: the car's expert (sim/car_expert.h) "
                "and its reference optimum plan on an OGBench maze's cells, not on a map's wall boxes, "
                "and xdtool eval runs car packs in their maze only. Car packs come from the mazes "
                "(docs/car.md, tools/learn/reproduce_car_packs.sh); on a map use --vehicle point.",
                2);
  }
  sim::MapFileOptions map_options;
  map_options.movingai_cell_m = opt.map_cell_m;
  map_options.clearance_m = sim::kAgentRadius_m;
  sim::LoadedMap map;
  std::string error;
  if (sim::load_map_file(opt.map, map_options, &map, &error) != Status::kOk) return fail("", error);
  error = out_error(opt.out);
  if (!error.empty()) return fail("--out", error);
  const double budget_s = opt.minutes * 60.0;
  const double reserve_s = reserve_after_training_s(opt);
  if (budget_s <= reserve_s) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "%.1f minutes cannot hold the recipe: the graph, the export and the check of %llu problems "
                  "alone take about %.0f s; give --minutes %.1f or more",
                  opt.minutes, static_cast<unsigned long long>(opt.check_problems), reserve_s,
                  std::ceil((reserve_s + 60.0) / 6.0) / 10.0);
    return fail("", text, 2);
  }
  const std::string run = opt.run.empty() ? default_run(opt.out) : opt.run;
  std::error_code ec;
  fs::create_directories(run, ec);
  if (ec) return fail("--run", run + ": " + ec.message());
  if (opt.restart) {
    for (const char* f : kRunFiles) fs::remove(run + "/" + f, ec);
    fs::remove_all(run + "/probe", ec);
  }

  // The run's state: a fresh one, or the one an earlier session left.
  mp::RunState state;
  state.world_hash = world_hash(map.walls);
  state.recipe_hash = recipe_hash(opt);
  const std::string state_path = run + "/make-pack.state";
  if (fs::exists(state_path, ec)) {
    std::vector<uint8_t> text;
    error = host::read_whole_file(state_path, 4096, &text);
    mp::RunState saved;
    if (error.empty())
      error = mp::parse_run_state(reinterpret_cast<const char*>(text.data()), text.size(), &saved);
    if (!error.empty()) return fail(state_path.c_str(), error + " (--restart starts afresh)");
    if (saved.world_hash != state.world_hash || saved.recipe_hash != state.recipe_hash) {
      return fail("--run", run +
                               " holds a make-pack run of another map or other options: give another --run, "
                               "the same options, or --restart");
    }
    state = saved;
  }
  Budget budget(budget_s, static_cast<double>(state.spent_ms) / 1000.0);
  const std::string name = fs::path(opt.map).stem().string();
  std::string env = "pointmap-" + name;
  if (env.size() >= planners::kEnvNameBytes) env.resize(planners::kEnvNameBytes - 1);
  std::printf("make-pack: %s -> %s (env %s), run directory %s%s\n  %s\n", opt.map.c_str(), opt.out.c_str(),
              env.c_str(), run.c_str(),
              state.stage != mp::Stage::kNone
                  ? (std::string(", resuming after stage ") + mp::stage_name(state.stage)).c_str()
                  : "",
              sim::describe_map(map).c_str());
  auto done = [&](mp::Stage stage) {
    return static_cast<uint32_t>(state.stage) >= static_cast<uint32_t>(stage);
  };
  auto finish = [&](mp::Stage stage) {
    state.stage = stage;
    return write_state(run, state, budget);
  };

  // 1. Data: the map-aware expert between free places, and random exploration.
  const eval::OptimalSteps optimum(map.walls, sim::kAgentRadius_m);
  const std::string data_path = run + "/data.xdds";
  sim::Dataset data;
  if (!done(mp::Stage::kData)) {
    eval::MapDatasetRecipe stitch_recipe = eval::map_recipe(sim::DatasetKind::kStitch);
    stitch_recipe.episodes = static_cast<uint32_t>(opt.stitch_episodes);
    eval::MapDatasetRecipe explore_recipe = eval::map_recipe(sim::DatasetKind::kExplore);
    explore_recipe.episodes = static_cast<uint32_t>(opt.explore_episodes);
    sim::Dataset stitch, explore;
    Status s = eval::generate_map_dataset(map.walls, optimum, name, stitch_recipe, opt.seed, &stitch, &error);
    if (s == Status::kOk && opt.explore_episodes > 0) {
      s = eval::generate_map_dataset(map.walls, optimum, name, explore_recipe, opt.seed + 1, &explore,
                                     &error);
    }
    if (s != Status::kOk) {
      return fail("data", std::string(status_name(s)) + (error.empty() ? "" : ": ") + error);
    }
    data = interleave(stitch, explore, env);
    if (sim::write_dataset_file(data_path, data, sim::DatasetFormat::kXdds, &error) != Status::kOk) {
      return fail("data", error);
    }
    error = finish(mp::Stage::kData);
    if (!error.empty()) return fail("", error);
  } else if (!sim::load_dataset_file(data_path, &data, &error)) {
    return fail("data", error + " (--restart starts afresh)");
  }
  say(budget, "data",
      std::to_string(data.episodes()) + " episodes, " + std::to_string(data.rows()) + " rows (" +
          std::to_string(opt.stitch_episodes) + " expert, " + std::to_string(opt.explore_episodes) +
          " explore)");

  // 2. The plan: the trainers' throughput, then the step counts that fit the budget.
  Trainers trainers{&data, run, opt.seed, opt.quiet};
  if (!done(mp::Stage::kPlan)) {
    const uint32_t probe = static_cast<uint32_t>(opt.probe_steps);
    const double tdr_rate = probe_rate(trainers, true, probe, &error);
    if (!error.empty()) return fail("", error);
    const double den_rate = probe_rate(trainers, false, probe, &error);
    if (!error.empty()) return fail("", error);
    mp::BudgetInputs in;
    in.budget_s = budget_s;
    in.spent_s = budget.spent_s();
    in.reserve_s = reserve_s;
    in.tdr_steps_per_s = tdr_rate;
    in.denoiser_steps_per_s = den_rate;
    in.max_tdr_steps = static_cast<uint32_t>(opt.max_tdr_steps);
    in.max_denoiser_steps = static_cast<uint32_t>(opt.max_denoiser_steps);
    in.min_steps = std::min<uint32_t>(20, std::min(in.max_tdr_steps, in.max_denoiser_steps));
    const mp::StepPlan plan = mp::plan_steps(in);
    if (!plan.error.empty()) return fail("", plan.error, 2);
    state.tdr_early_steps = plan.tdr_early_steps;
    state.tdr_steps = plan.tdr_steps;
    state.denoiser_steps = plan.denoiser_steps;
    state.tdr_milli_steps_per_s = static_cast<uint64_t>(std::llround(tdr_rate * 1000.0));
    state.denoiser_milli_steps_per_s = static_cast<uint64_t>(std::llround(den_rate * 1000.0));
    error = finish(mp::Stage::kPlan);
    if (!error.empty()) return fail("", error);
  }
  const double tdr_rate = state.tdr_milli_steps_per_s / 1000.0,
               den_rate = state.denoiser_milli_steps_per_s / 1000.0;
  {
    char text[256];
    std::snprintf(text, sizeof text,
                  "TDR %llu steps (%llu at gamma 0.99, the rest at 0.999; %.1f steps/s), denoiser %llu steps "
                  "(%.1f steps/s), graph N %llu k %llu, check on %llu problems",
                  static_cast<unsigned long long>(state.tdr_steps),
                  static_cast<unsigned long long>(state.tdr_early_steps), tdr_rate,
                  static_cast<unsigned long long>(state.denoiser_steps), den_rate,
                  static_cast<unsigned long long>(opt.graph_n), static_cast<unsigned long long>(opt.graph_k),
                  static_cast<unsigned long long>(opt.check_problems));
    say(budget, "plan", text);
  }

  // 3-4. TDR: gamma 0.99, then resumed at 0.999 (the far distances stop saturating).
  // The TDR may take its planned time; what it overruns, the denoiser gives up.
  // A TDR ahead of its plan may fill its planned time (its share of the budget) with more
  // steps, up to --max-tdr-steps: the early part its 5/8, the whole TDR the rest.
  const double denoiser_floor_s = 0.25 * state.denoiser_steps / std::max(den_rate, 1e-9);
  const double tdr_planned_s =
      static_cast<double>(state.tdr_steps - (done(mp::Stage::kTdrEarly) ? state.tdr_early_steps : 0)) /
      std::max(tdr_rate, 1e-9);
  const double tdr_start_s = budget.spent_s();
  learn::FloatNet phi;
  const std::string tdr_path = run + "/tdr.xdfn";
  for (int phase = 0; phase < 2; ++phase) {
    const mp::Stage stage = phase == 0 ? mp::Stage::kTdrEarly : mp::Stage::kTdr;
    if (done(stage)) continue;
    if (phase == 1 && state.tdr_steps * 5 < state.tdr_early_steps * 8) {
      // The early part was raised: the late part keeps its 3/8.
      state.tdr_steps = std::min<uint64_t>(opt.max_tdr_steps, state.tdr_early_steps * 8 / 5);
    }
    uint32_t total = static_cast<uint32_t>(phase == 0 ? state.tdr_early_steps : state.tdr_steps);
    const uint32_t first = static_cast<uint32_t>(phase == 0 ? 0 : state.tdr_early_steps);
    const double gamma = phase == 0 ? 0.99 : 0.999;
    const double phase_end_s =
        tdr_start_s + tdr_planned_s * (phase == 0 && !done(mp::Stage::kTdrEarly) ? 5.0 / 8.0 : 1.0);
    const uint32_t extend_cap =
        static_cast<uint32_t>(phase == 0 ? opt.max_tdr_steps * 5 / 8 : opt.max_tdr_steps);
    error = train_in_pieces(
        phase == 0 ? "tdr (gamma 0.99)" : "tdr (gamma 0.999)", budget, first, &total, tdr_rate,
        reserve_s + denoiser_floor_s, std::max<uint32_t>(extend_cap, total), false,
        [&] { return phase_end_s - budget.spent_s(); },
        [&](uint32_t steps, uint32_t stop) {
          learn::TdrTrainOptions o = tdr_options(trainers, steps, gamma);
          o.common.stop_at_step = stop;
          return learn::train_tdr(data, o, &phi);
        },
        [&](uint32_t) { return write_state(run, state, budget); });
    if (!error.empty()) return fail("", error);
    if (phase == 0) {
      state.tdr_early_steps = total;
      if (state.tdr_steps < total) state.tdr_steps = total;
    } else {
      state.tdr_steps = total;
      // A run cut before any piece of this phase trained has no phi yet: load the checkpoint's.
      if (phi.layers.empty()) {
        learn::TdrTrainOptions o = tdr_options(trainers, total, gamma);
        error = learn::train_tdr(data, o, &phi);
        if (!error.empty()) return fail("", error);
      }
      error = save_replacing(tdr_path, phi, learn::save_float_net);
      if (!error.empty()) return fail("tdr", error);
      char text[128];
      std::snprintf(text, sizeof text, "%u steps, held-out rank correlation with step gaps %.3f",
                    phi.train_steps, learn::heldout_rank_correlation(data, phi, 0.05, 100));
      say(budget, "tdr", text);
    }
    error = finish(stage);
    if (!error.empty()) return fail("", error);
  }
  if (phi.layers.empty()) {
    error = learn::load_float_net(tdr_path, &phi);
    if (!error.empty()) return fail("tdr", error + " (--restart starts afresh)");
  }

  // 5. Graph.
  const std::string graph_path = run + "/graph.xdg";
  learn::Graph graph;
  if (!done(mp::Stage::kGraph)) {
    const learn::Limits lim = learn::compute_limits(data);
    learn::GraphOptions go;
    go.vertices_n = static_cast<uint32_t>(std::min<uint64_t>(opt.graph_n, data.rows()));
    go.knn_k = static_cast<uint32_t>(opt.graph_k);
    go.alpha = 8.0f;
    go.auto_alpha = true;
    go.seed = opt.seed;
    error = learn::build_graph(data, phi, lim.min.data(), lim.max.data(), go, &graph);
    if (error.empty()) error = save_replacing(graph_path, graph, learn::save_graph);
    if (!error.empty()) return fail("graph", error);
    error = finish(mp::Stage::kGraph);
    if (!error.empty()) return fail("", error);
  } else {
    error = learn::load_graph(graph_path, &graph);
    if (!error.empty()) return fail("graph", error + " (--restart starts afresh)");
  }
  {
    char text[160];
    std::snprintf(text, sizeof text, "%u vertices, %zu edges, alpha %.1f, %u components (largest %.1f %%)",
                  graph.vertex_count(), graph.neighbors.size() / 2, graph.alpha, graph.components,
                  100.0 * graph.largest_share());
    say(budget, "graph", text);
  }

  // 6. Denoiser: the rest of the time (cut short when the run is behind its plan).
  learn::FloatNet denoiser;
  const std::string denoiser_path = run + "/denoiser.xdfn";
  if (!done(mp::Stage::kDenoiser)) {
    uint32_t total = static_cast<uint32_t>(state.denoiser_steps);
    const std::string ckpt = run + "/denoiser.ckpt";
    error = train_in_pieces(
        "denoiser", budget, 0, &total, den_rate, reserve_after_denoiser_s(opt),
        static_cast<uint32_t>(opt.max_denoiser_steps), true,
        [&] { return budget.left_s() - reserve_after_denoiser_s(opt); },
        [&](uint32_t steps, uint32_t stop) {
          learn::DenoiserTrainOptions o = denoiser_options(trainers, steps);
          o.common.stop_at_step = stop;
          return learn::train_denoiser(data, o, &denoiser);
        },
        [&](uint32_t now_total) {
          state.denoiser_steps = now_total;  // a resumed run continues on this schedule
          return write_state(run, state, budget);
        });
    if (error.empty() && denoiser.layers.empty()) {
      // Resumed after the last piece, or cut before the first one: the checkpoint's weights (a
      // run cut before any step trains one piece: a pack needs a denoiser).
      total = std::max<uint32_t>(total, 1);
      error = learn::train_denoiser(data, denoiser_options(trainers, total), &denoiser);
    }
    state.denoiser_steps = total;
    if (error.empty()) error = save_replacing(denoiser_path, denoiser, learn::save_float_net);
    if (!error.empty()) return fail("denoiser", error);
    error = finish(mp::Stage::kDenoiser);
    if (!error.empty()) return fail("", error);
  } else {
    error = learn::load_float_net(denoiser_path, &denoiser);
    if (!error.empty()) return fail("denoiser", error + " (--restart starts afresh)");
  }
  say(budget, "denoiser", std::to_string(denoiser.train_steps) + " steps");

  // 7. Export: int8 at the default percentile, else the per-tensor search, else min/max; a pack
  // is kept only when both networks pass the parity bound on their golden rows.
  const std::string pack_path = run + "/pack.xdp";
  if (!done(mp::Stage::kPack)) {
    learn::ExportSettings settings;
    settings.env = env;
    settings.segments_k = segments_for(map.walls);
    const float tdr_bound = learn::parity_bound(phi), den_bound = learn::parity_bound(denoiser);
    std::vector<uint8_t> bytes;
    bool passed = false;
    for (int attempt = 0; attempt < 3 && !passed; ++attempt) {
      settings.calibration_search = attempt == 1;
      settings.activation_percentile = attempt == 2 ? 100.0 : 99.999;
      learn::PackReport rep;
      error = learn::export_pack(data, phi, denoiser, graph, settings, &bytes, &rep);
      if (!error.empty()) return fail("export", error);
      passed = rep.tdr_max_abs_error <= tdr_bound && rep.denoiser_max_abs_error <= den_bound;
      char text[200];
      std::snprintf(text, sizeof text,
                    "%s: %zu bytes, int8 max |error| TDR %.4f (bound %.4f), denoiser %.4f (bound %.4f): %s",
                    attempt == 0   ? "percentile 99.999"
                    : attempt == 1 ? "per-tensor search"
                                   : "min/max",
                    rep.total_bytes, rep.tdr_max_abs_error, tdr_bound, rep.denoiser_max_abs_error, den_bound,
                    passed ? "parity passed" : "parity missed");
      say(budget, "export", text);
    }
    if (!passed) {
      return fail("export",
                  "the int8 networks miss the parity bound at every calibration; nothing written "
                  "(float weights in " +
                      run + ")");
    }
    error = host::write_file_atomically(pack_path, bytes.data(), bytes.size());
    if (!error.empty()) return fail("export", error);
    error = finish(mp::Stage::kPack);
    if (!error.empty()) return fail("", error);
  }

  // 8. The closed-loop check on random problems of the map, then --out.
  const std::string problems_path = run + "/problems.json", check_path = run + "/check.txt";
  std::string check_text;
  if (!done(mp::Stage::kCheck)) {
    eval::MapProblemOptions po;
    po.count = static_cast<uint32_t>(opt.check_problems);
    po.seed = opt.seed;
    po.clearance_m = sim::kAgentRadius_m;
    sim::ProblemFile problems;
    if (eval::sample_map_problems(map.walls, optimum, po, &problems.problems, &error) != Status::kOk) {
      return fail("check", error);
    }
    error = host::write_file_atomically(problems_path, sim::write_problems_json(problems));
    if (!error.empty()) return fail("check", error);
    hal::PosixClock clock;
    planners::PlannerConfig config;
    config.max_candidates = 1;
    config.batch_segments = true;
    eval::LoadedPlanner loaded;
    error = eval::load_planner(pack_path, config, &clock, &loaded, false);
    if (!error.empty()) return fail("check", error);
    const CheckResult xd = closed_loop_check(loaded.planner, map.walls, optimum, problems.problems,
                                             planners::Method::kXDiffuser, clock);
    say(budget, "check", describe_check("xdiffuser", xd));
    const CheckResult graph_only = closed_loop_check(loaded.planner, map.walls, optimum, problems.problems,
                                                     planners::Method::kGraphOnly, clock);
    say(budget, "check", describe_check("graph-only", graph_only));
    check_text = describe_check("xdiffuser", xd) + "\n" + describe_check("graph-only", graph_only) + "\n";
    error = host::write_file_atomically(check_path, check_text);
    if (!error.empty()) return fail("check", error);
    error = finish(mp::Stage::kCheck);
    if (!error.empty()) return fail("", error);
  } else {
    std::vector<uint8_t> text;
    if (host::read_whole_file(check_path, 65536, &text).empty()) check_text.assign(text.begin(), text.end());
    std::printf("make-pack: the run in %s is complete; its check:\n%s", run.c_str(), check_text.c_str());
  }
  std::vector<uint8_t> bytes;
  error = host::read_whole_file(pack_path, host::kMaxPackFileBytes, &bytes);
  if (error.empty()) error = host::write_file_atomically(opt.out, bytes.data(), bytes.size());
  if (!error.empty()) return fail("--out", error);
  say(budget, "done",
      "wrote " + opt.out + " (" + std::to_string(bytes.size()) +
          " bytes); problems of the check: " + problems_path);
  return 0;
}

}  // namespace xd::tool
