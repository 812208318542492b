// xdtool eval --agents N: the multi-agent evaluation. PP-XDiffuser against the naive
// independent baselines on the same pack, all agents in one Box2D world. Reached from
// cmd_eval.cc when --agents is given.
#include "multi_agent_eval.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_args.h"
#include "closed_loop.h"
#include "eval_summary.h"
#include "eval_options.h"
#include "xd/host/cli.h"
#include "multi_agent_loop.h"
#include "xd/host/arena_sizing.h"
#include "xd/host/atomic_file.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/svg_plot.h"
#include "xd/sim/tasks.h"

namespace xd::tool {
namespace {

struct MultiAgentOptions {
  std::string pack, method = "pp-xdiffuser", json, svg, repair = "redenoise";
  eval::SamplerOptions sampler;
  bool tasks = false, quiet = false;
  uint64_t agents = 0, episodes = 20, seeds = 3;
  float quantum_tdr = 2.0f, steps_per_tdr = 2.5f, search_delta_m = 2.0f, check_delta_m = 1.8f;
};

void add_options(CLI::App& app, MultiAgentOptions* o) {
  app.description(
      "Plans N agents at once and runs them together in one Box2D maze with agent-agent contacts\n"
      "(each agent: the daemon's plan follower driving its maze vehicle, as the single-agent eval;\n"
      "success: every agent within 1 m of its goal in 1000 steps and no pair closer than 1.4 m at\n"
      "any step). Start/goal pairs come from the 5 OGBench tasks' cells, all distinct.");
  app.add_option("--pack", o->pack, "planner pack (.xdp)")->required();
  app.add_flag("--tasks", o->tasks, "the OGBench tasks' cells (required)")->required();
  app.add_option("--agents", o->agents, "agents (medium: at most 8)")
      ->transform(cli::integer(1, static_cast<uint64_t>(sim::kMaxAgents)))
      ->required();
  app.add_option("--method", o->method,
                 "pp-xdiffuser (prioritized planning + guided denoising) | xdiffuser | cd (independent "
                 "single-agent plans, collisions ignored)")
      ->check(CLI::IsMember({"pp-xdiffuser", "xdiffuser", "cd"}))
      ->capture_default_str();
  app.add_option("--episodes", o->episodes, "episodes per seed")
      ->transform(cli::integer(1, 100000))
      ->capture_default_str();
  app.add_option("--seeds", o->seeds, "seeds 0..S-1")
      ->transform(cli::integer(1, 1000))
      ->capture_default_str();
  app.add_option("--json", o->json, "write the results as JSON");
  app.add_option("--svg", o->svg,
                 "pictures of seed 0's first episodes: paths (SVG + PNG) and an animated SVG");
  eval::add_sampler_options(app, &o->sampler);
  app.add_option("--quantum-tdr", o->quantum_tdr, "pp: TDR units per time quantum")
      ->check(cli::real(0.01, 100.0))
      ->capture_default_str();
  app.add_option("--steps-per-tdr", o->steps_per_tdr, "pp: env steps per TDR unit, the common pace")
      ->check(cli::real(0.01, 100.0))
      ->capture_default_str();
  app.add_option("--search-delta", o->search_delta_m,
                 "pp: separation the search keeps, metres (1.4 + margin)")
      ->check(cli::real(0.01, 20.0))
      ->capture_default_str();
  app.add_option("--check-delta", o->check_delta_m,
                 "pp: separation checked after denoising, repaired below, metres (<= --search-delta)")
      ->check(cli::real(0.01, 20.0))
      ->capture_default_str();
  app.add_option("--repair", o->repair,
                 "pp: redenoise (a conflicting agent is first re-denoised with guidance 1, then replaced by "
                 "its search path) | search-path (at once)")
      ->check(CLI::IsMember({"redenoise", "search-path"}))
      ->capture_default_str();
  app.add_flag("--quiet", o->quiet, "no progress bar");
}

struct Run {
  int seed = 0;
  std::vector<sim::Problem> problems;
  eval::MultiAgentEpisodeResult result;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

// Pixel coordinates as sim::render_svg draws them (its margin, title band and scale).
struct Frame {
  sim::Vec2 lo, hi;
  float s = 12.0f, margin = 10.0f, title_h = 22.0f;
  float x(float m) const { return margin + (m - lo.x) * s; }
  float y(float m) const { return title_h + margin + (hi.y - m) * s; }
};

const char* agent_colour(size_t k) {  // render_svg's executed-path colours, in the same order
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#e377c2", "#8c564b"};
  return kColours[k % 8];
}

// The still and the animated picture of one run (+ a PNG of the still when rsvg-convert is
// there); "" or the failed write's reason.
std::string write_pictures(const std::string& dir, const std::string& stem, const std::string& title,
                           const sim::MazeLayout& layout, const Run& run) {
  const eval::MultiAgentEpisodeResult& r = run.result;
  sim::PlotScene scene;
  scene.title = title;
  for (size_t a = 0; a < r.executed.size(); ++a) {
    scene.paths.push_back({r.executed[a], sim::PathStyle::kExecuted, std::to_string(a)});
    scene.start_goal.push_back({run.problems[a].start, run.problems[a].goal});
  }
  scene.pixels_per_m = 16.0f;
  Frame f;
  f.lo = layout.min_corner();
  f.hi = layout.max_corner();
  f.s = scene.pixels_per_m;
  char buf[512];
  // Closest approach: both agents' disks at that step, joined, with the distance and time.
  std::string marks;
  if (r.min_distance_step >= 0 && r.min_pair[0] >= 0) {
    const sim::Vec2 a = r.executed[r.min_pair[0]][r.min_distance_step];
    const sim::Vec2 b = r.executed[r.min_pair[1]][r.min_distance_step];
    std::snprintf(buf, sizeof(buf),
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#000\" stroke-width=\"2\"/>\n"
                  "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" stroke=\"#000\" stroke-dasharray=\"2,2\"/>\n"
                  "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"none\" stroke=\"#000\" stroke-dasharray=\"2,2\"/>\n",
                  f.x(a.x), f.y(a.y), f.x(b.x), f.y(b.y), f.x(a.x), f.y(a.y), 0.7f * f.s, f.x(b.x), f.y(b.y), 0.7f * f.s);
    marks = buf;
    std::snprintf(buf, sizeof(buf), ", closest %.2f m at %.1f s (%d, %d dashed)", r.min_distance_m,
                  0.1f * r.min_distance_step, r.min_pair[0], r.min_pair[1]);
    scene.title += buf;
  }
  std::string svg = sim::render_svg(layout, scene);
  const std::string still = svg.substr(0, svg.rfind("</svg>")) + marks + "</svg>\n";
  // Animated: one disk per agent moving along its executed path (SMIL, every 5th step).
  std::string anim;
  size_t longest = 0;
  for (const auto& p : r.executed) longest = std::max(longest, p.size());
  const double seconds = std::max(1.0, 0.1 * longest / 4.0);  // 4x real time
  for (size_t a = 0; a < r.executed.size(); ++a) {
    std::string xs, ys;
    for (size_t i = 0; i < longest; i += 5) {
      const sim::Vec2 p = r.executed[a][std::min(i, r.executed[a].size() - 1)];
      std::snprintf(buf, sizeof(buf), "%.1f;", f.x(p.x));
      xs += buf;
      std::snprintf(buf, sizeof(buf), "%.1f;", f.y(p.y));
      ys += buf;
    }
    xs.pop_back();
    ys.pop_back();
    std::snprintf(buf, sizeof(buf), "<circle r=\"%.1f\" fill=\"%s\" fill-opacity=\"0.85\">\n", 0.7f * f.s,
                  agent_colour(a));
    anim += buf;
    std::snprintf(buf, sizeof(buf), "%.1fs", seconds);
    anim += "<animate attributeName=\"cx\" dur=\"" + std::string(buf) + "\" repeatCount=\"indefinite\" values=\"" + xs +
            "\"/>\n<animate attributeName=\"cy\" dur=\"" + buf + "\" repeatCount=\"indefinite\" values=\"" + ys +
            "\"/>\n</circle>\n";
  }
  const std::string animated = svg.substr(0, svg.rfind("</svg>")) + anim + "</svg>\n";
  const std::string still_path = dir + "/" + stem + ".svg", anim_path = dir + "/" + stem + "-animated.svg";
  std::string why = host::write_file_atomically(still_path, still);
  if (why.empty()) why = host::write_file_atomically(anim_path, animated);
  if (!why.empty()) return why;
  const bool png = sim::svg_to_png(still_path, dir + "/" + stem + ".png", &why);
  std::printf("  picture          %s%s, %s\n", still_path.c_str(), png ? " (+ .png)" : "", anim_path.c_str());
  return "";
}

}  // namespace

int run_multi_agent_eval(int argc, char** argv) {
  MultiAgentOptions opt;
  const int parsed = cli::parse_command(
      "eval --agents", [&](CLI::App& app) { add_options(app, &opt); }, argc, argv);
  if (parsed != cli::kParsed) return parsed;
  const char* pack_path = opt.pack.c_str();
  const std::string method_name = opt.method;
  planners::MultiAgentMethod method = planners::MultiAgentMethod::kPrioritized;
  if (method_name == "xdiffuser") method = planners::MultiAgentMethod::kIndependentXDiffuser;
  if (method_name == "cd") method = planners::MultiAgentMethod::kIndependentCd;
  const bool cd = method == planners::MultiAgentMethod::kIndependentCd;
  const uint64_t agents = opt.agents, episodes = opt.episodes, seeds = opt.seeds,
                 ddim_steps = opt.sampler.ddim_steps;
  const uint64_t candidates = opt.sampler.candidates_or_default(cd);
  const char* precision = opt.sampler.precision.c_str();

  hal::PosixClock clock;
  std::vector<uint8_t> pack_bytes;
  std::string err = host::read_whole_file(pack_path, host::kMaxPackFileBytes, &pack_bytes);
  planners::MultiAgentConfig config;
  config.planner.max_candidates = static_cast<uint32_t>(candidates);
  config.prioritized.max_agents = static_cast<uint32_t>(agents);
  const ByteSpan pack(pack_bytes.data(), pack_bytes.size());
  size_t bytes = 0;
  if (err.empty()) {
    // The arena's size from a measuring dry run of configure (hal/arena_sizing.h), not a formula.
    auto dry_run = std::make_unique<planners::MultiAgentPlanner>();
    const Status dry = host::dry_run_arena_bytes(
        [&](Arena& arena) { return dry_run->configure(pack, arena, config, &clock); }, &bytes);
    if (dry != Status::kOk)
      err = std::string(pack_path) + ": not a usable planner pack (" + status_name(dry) + ")";
  }
  if (!err.empty()) {
    std::fprintf(stderr, "eval --agents: %s\n", err.c_str());
    return 1;
  }
  std::vector<std::max_align_t> arena_buffer(bytes / sizeof(std::max_align_t) +
                                             1);  // aligned as the dry run's
  Arena arena(arena_buffer.data(), bytes);
  planners::MultiAgentPlanner planner;
  const Status s = planner.configure(pack, arena, config, &clock);
  if (s != Status::kOk) {
    std::fprintf(stderr, "eval --agents: %s: configure failed (%s)\n", pack_path, status_name(s));
    return 1;
  }
  sim::MazeKind maze;
  if (!eval::maze_of_env(planner.pack().meta().env, &maze)) {
    std::fprintf(stderr, "eval --agents: %s: the pack's env \"%s\" names no maze\n", pack_path,
                 planner.pack().meta().env);
    return 1;
  }
  const sim::MazeLayout& layout = sim::MazeLayout::get(maze);

  eval::MultiAgentEpisodeConfig ec;
  planners::MultiAgentRequest& req = ec.request;
  req.method = method;
  req.single.precision = opt.sampler.precision_value();
  req.single.candidates = static_cast<uint32_t>(candidates);
  req.single.ddim_steps = static_cast<uint32_t>(ddim_steps);
  req.single.guidance_scale = opt.sampler.guidance;
  req.single.link_k = planner.pack().meta().graph_k;
  req.search.link_k = planner.pack().meta().graph_k;
  req.search.link_max_cost = planner.pack().meta().graph_alpha;
  req.search.quantum_tdr = opt.quantum_tdr;
  req.search.delta_m = opt.search_delta_m;
  req.steps_per_tdr = opt.steps_per_tdr;
  req.check_delta_m = opt.check_delta_m;
  if (req.check_delta_m > req.search.delta_m) {
    std::fprintf(stderr, "eval --agents: --check-delta %.2f is above --search-delta %.2f (see --help)\n",
                 static_cast<double>(req.check_delta_m), static_cast<double>(req.search.delta_m));
    return 2;
  }
  req.redenoise_repairs = opt.repair == "redenoise";

  std::vector<Run> runs;
  ProgressBar bar("episodes");
  const bool quiet = opt.quiet;
  for (uint64_t seed = 0; seed < seeds; ++seed) {
    for (uint64_t e = 0; e < episodes; ++e) {
      Run run;
      run.seed = static_cast<int>(seed);
      Pcg32 rng(seed * 1000003ull + e, 0x3a9e);
      if (eval::sample_multi_agent_problems(maze, static_cast<uint32_t>(agents), rng, &run.problems) != Status::kOk) {
        std::fprintf(stderr, "eval --agents: the %s maze's task cells give fewer than %llu distinct start/goal pairs\n",
                     sim::maze_kind_name(maze), static_cast<unsigned long long>(agents));
        return 2;
      }
      run.result = eval::run_multi_agent_episode(planner, layout, run.problems, ec, seed * 7919ull + e, clock);
      if (!run.result.error.empty()) {
        std::fprintf(stderr, "eval --agents: %s\n", run.result.error.c_str());
        return 1;
      }
      runs.push_back(std::move(run));
      if (!quiet) bar.update(runs.size(), seeds * episodes);
    }
  }

  std::vector<uint64_t> latency, search, denoise;
  std::vector<double> makespan, sum_of_costs, seed_rate(seeds, 0.0);
  uint64_t successes = 0, contact_episodes = 0, contact_any = 0, heap = 0, first_conflicts = 0, redenoised = 0,
           fallbacks = 0, left = 0;
  float closest = 1e30f;
  uint32_t peak_nodes = 0;
  for (const Run& r : runs) {
    const auto& x = r.result;
    peak_nodes = std::max(peak_nodes, x.stats.search.peak_nodes);
    latency.push_back(x.plan_latency_us);
    search.push_back(x.stats.search_us);
    denoise.push_back(x.stats.denoise_us);
    heap += x.heap_allocations;
    first_conflicts += x.stats.conflicting_pairs_first;
    redenoised += x.stats.redenoised;
    fallbacks += x.stats.search_path_fallbacks;
    left += x.stats.conflicting_pairs_left;
    closest = std::min(closest, x.min_distance_m);
    contact_any += x.contact_steps > 0;
    if (x.success) {
      ++successes;
      seed_rate[r.seed] += 1.0 / episodes;
      contact_episodes += x.contact_steps > 0 || x.delta_violation_steps > 0;
      makespan.push_back(x.steps_to_all);
      double soc = 0;
      for (int t : x.first_arrival) soc += t;
      sum_of_costs.push_back(soc);
    }
  }
  const double rate = static_cast<double>(successes) / runs.size();
  double seed_std = 0;
  for (double v : seed_rate) seed_std += (v - mean(seed_rate)) * (v - mean(seed_rate));
  seed_std = seeds > 1 ? std::sqrt(seed_std / seeds) : 0.0;
  std::printf("eval %s  --agents %llu  method=%s  seeds=%llu episodes=%zu\n", pack_path,
              static_cast<unsigned long long>(agents), method_name.c_str(), static_cast<unsigned long long>(seeds),
              runs.size());
  std::printf("  success          %.1f%% +- %.1f (over seeds)\n", 100 * rate, 100 * seed_std);
  std::printf("  contacts         %llu successful episodes with a contact or a delta violation, %llu episodes with contact\n",
              static_cast<unsigned long long>(contact_episodes), static_cast<unsigned long long>(contact_any));
  std::printf("  closest approach %.2f m (over all episodes)\n", closest);
  std::printf("  makespan         %.1f env steps, sum of costs %.1f (means over successes)\n", mean(makespan),
              mean(sum_of_costs));
  std::printf("  plan latency     p50 %.2f ms  p99 %.2f ms  max %.2f ms (whole multi-agent call)\n",
              eval::percentile(latency, 50) / 1000.0, eval::percentile(latency, 99) / 1000.0,
              eval::percentile(latency, 100) / 1000.0);
  std::printf("  search / denoise p50 %.2f / %.2f ms  p99 %.2f / %.2f ms\n", eval::percentile(search, 50) / 1000.0,
              eval::percentile(denoise, 50) / 1000.0, eval::percentile(search, 99) / 1000.0,
              eval::percentile(denoise, 99) / 1000.0);
  std::printf("  repairs          %llu conflicting pairs after denoising -> %llu re-denoised, %llu search-path "
              "fallbacks, %llu pairs left\n",
              static_cast<unsigned long long>(first_conflicts), static_cast<unsigned long long>(redenoised),
              static_cast<unsigned long long>(fallbacks), static_cast<unsigned long long>(left));
  std::printf("  heap allocations inside plan(): %llu\n", static_cast<unsigned long long>(heap));
  if (method == planners::MultiAgentMethod::kPrioritized) {
    std::printf("  search states    peak %u of %u per A* (PrioritizedConfig::max_nodes)\n", peak_nodes,
                config.prioritized.max_nodes);
  }

  int status = 0;
  if (!opt.json.empty()) {
    nlohmann::ordered_json j;
    j["pack"] = opt.pack;
    j["env"] = planner.pack().meta().env;
    j["method"] = method_name;
    j["agents"] = agents;
    j["precision"] = precision;
    j["seeds"] = seeds;
    j["episodes"] = runs.size();
    j["success_rate"] = rate;
    j["success_rate_std_over_seeds"] = seed_std;
    j["latency_ms"] = eval::ms_percentiles_json(latency);
    j["search_ms"] = eval::ms_percentiles_json(search);
    j["denoise_ms"] = eval::ms_percentiles_json(denoise);
    j["heap_allocations_after_configure"] = heap;
    j["contact_episodes"] = contact_episodes;
    j["episodes_with_contact"] = contact_any;
    j["closest_approach_m"] = eval::rounded(closest, 4);
    j["makespan_mean"] = mean(makespan);
    j["sum_of_costs_mean"] = mean(sum_of_costs);
    j["conflicting_pairs_after_denoise"] = first_conflicts;
    j["redenoised"] = redenoised;
    j["search_path_fallbacks"] = fallbacks;
    j["search_peak_nodes"] = peak_nodes;
    j["arena_bytes"] = arena.capacity_bytes();
    const std::filesystem::path parent = std::filesystem::path(opt.json).parent_path();
    std::error_code dir_error;
    if (!parent.empty()) std::filesystem::create_directories(parent, dir_error);
    const std::string why = host::write_file_atomically(opt.json, eval::json_text(j));
    if (!why.empty()) {
      std::fprintf(stderr, "eval --agents: %s\n", why.c_str());
      status = 1;
    }
  }
  if (!opt.svg.empty()) {
    const std::string svg_dir = opt.svg;
    std::error_code dir_error;
    std::filesystem::create_directories(svg_dir, dir_error);  // a failure shows as the writes' errors
    for (size_t i = 0; i < runs.size() && i < 3; ++i) {
      if (runs[i].seed != 0) break;
      const std::string stem = method_name + "-" + std::to_string(agents) + "agents-ep" + std::to_string(i);
      const std::string title = method_name + ", " + std::to_string(agents) + " agents: " +
                                (runs[i].result.success ? "success" : "failure");
      const std::string why = write_pictures(svg_dir, stem, title, layout, runs[i]);
      if (!why.empty()) {
        std::fprintf(stderr, "eval --agents: %s\n", why.c_str());
        status = 1;
        break;
      }
    }
  }
  return status;
}

}  // namespace xd::tool
