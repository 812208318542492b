// `xdtool eval`'s middle step: the episodes of a run reduced to the figures the report prints and
// writes (run -> aggregate -> report). Host only; pure (no I/O), so the sums are tested alone.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "closed_loop.h"
#include "xd/sim/problem.h"

namespace xd::eval {

// One closed-loop episode of a run: seed s, problem n of that seed.
struct Episode {
  int seed = 0;
  int task = 0;
  sim::Problem problem;
  EpisodeResult result;
};

struct EvalSummary {
  uint64_t seeds = 0;
  uint64_t episodes = 0;
  double success_rate = 0;           // over all episodes
  std::vector<double> seed_success;  // per seed
  double success_mean_over_seeds = 0, success_std_over_seeds = 0;
  struct Task {
    uint64_t episodes = 0;
    double success_mean = 0, success_std = 0;  // over seeds
  };
  std::map<int, Task> per_task;
  double steps_to_goal_mean = 0;  // over successes
  double optimal_steps_mean = 0;  // the map's optimum, over successes with one
  double steps_over_optimal_mean = 0;
  double mean_squared_jerk = 0;  // m^2/s^6, executed paths of successes
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  uint64_t plan_calls = 0, replans = 0, resyncs = 0, route_blocks_added = 0;
  uint64_t deadline_misses = 0, heap_allocations = 0;
  double first_route_cost_mean = 0, first_segments_mean = 0;  // over first plans
  std::map<std::string, uint64_t> first_outcomes;             // outcome name (or "error") -> episodes
  std::map<std::string, uint64_t> errors_by_reason;
  // A car's own figures (0 for a point): wall contact, reversing, plans tighter than it turns.
  uint64_t contact_episodes = 0, contact_successful_episodes = 0, plan_knots = 0;
  double reversing_share = 0, sharp_plan_knot_share = 0;
  // Of the followed plans' states: the rear axle in a wall; of their steps: faster than the car.
  double plan_in_wall_share = 0, plan_too_fast_share = 0;
};

// The fewest env steps from a problem's start to its goal that the world allows (a point's
// grid optimum or a car's map-aware Reeds-Shepp reference); <= 0 when there is none.
using OptimalStepsOf = std::function<int(const sim::Problem&)>;

// Episodes in run order: seed 0's per_seed problems, then seed 1's ... (per_seed >= 1).
EvalSummary aggregate(const std::vector<Episode>& episodes, uint64_t seeds, uint64_t per_seed,
                      const OptimalStepsOf& optimal_steps);

// One episode as a JSON object: seed, task, start, goal (4 decimals), success, steps, replans,
// the first outcome with its reason (the error, or the outcome's name), the first plan's hash;
// a car's (a problem with a start heading) also its heading and its own figures.
nlohmann::ordered_json episode_json(int seed, const sim::Problem& problem, const EpisodeResult& result);

// {"p50": .., "p90": .., "p99": .., "max": ..} in ms (3 decimals) of microsecond samples.
nlohmann::ordered_json ms_percentiles_json(const std::vector<uint64_t>& samples_us);

// The document as text (2-space indent, a final newline); bytes that are not UTF-8 (a path's)
// become U+FFFD instead of an exception.
std::string json_text(const nlohmann::ordered_json& document);

// x rounded to `decimals` places (JSON numbers as the text report shows them).
double rounded(double x, int decimals);

}  // namespace xd::eval
