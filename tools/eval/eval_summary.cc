#include "eval_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "path_metrics.h"

namespace xd::eval {
namespace {

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}

double std_of(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / v.size());
}

double ratio(double sum, uint64_t count) { return count ? sum / count : 0.0; }

}  // namespace

std::string json_text(const nlohmann::ordered_json& document) {
  return document.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

double rounded(double x, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(x * scale) / scale;
}

EvalSummary aggregate(const std::vector<Episode>& episodes, uint64_t seeds, uint64_t per_seed,
                      const OptimalStepsOf& optimal_steps) {
  EvalSummary s;
  s.seeds = seeds;
  s.episodes = episodes.size();
  s.seed_success.assign(seeds, 0.0);
  std::vector<uint64_t> latency;
  double route_cost_sum = 0, segments_sum = 0, ratio_sum = 0, optimal_sum = 0, jerk_sum = 0;
  uint64_t first_plans = 0, successes = 0, steps_sum = 0, ratio_count = 0;
  std::map<int, std::vector<double>> task_seed_success;
  // Time to goal against the map's optimum (the evaluator knows the walls, the planner does
  // not), and the smoothness of what the vehicle really ran, over successful episodes.
  uint64_t reversing_steps = 0, driven_steps = 0, sharp_knots = 0, plan_states = 0, in_wall = 0, too_fast = 0;
  for (const Episode& e : episodes) {
    const EpisodeResult& r = e.result;
    latency.insert(latency.end(), r.plan_latency_us.begin(), r.plan_latency_us.end());
    s.heap_allocations += r.heap_allocations;
    for (const planners::PlanStats& st : r.plan_stats) s.route_blocks_added += st.block_added ? 1 : 0;
    if (!r.plan_stats.empty()) {
      route_cost_sum += r.plan_stats.front().route_cost_tdr;
      segments_sum += r.plan_stats.front().segments;
      ++first_plans;
    }
    s.deadline_misses += r.deadline_misses;
    s.replans += r.replans;
    s.resyncs += r.resyncs;
    ++s.first_outcomes[r.error.empty() ? planners::plan_outcome_name(r.first_outcome) : "error"];
    if (!r.error.empty()) ++s.errors_by_reason[r.error];
    ++s.per_task[e.task].episodes;
    s.contact_episodes += r.contact_steps > 0 ? 1 : 0;
    s.contact_successful_episodes += r.contact_steps > 0 && r.success ? 1 : 0;
    reversing_steps += r.reversing_steps;
    driven_steps += r.driven_steps;
    s.plan_knots += r.plan_knots;
    sharp_knots += r.sharp_plan_knots;
    plan_states += r.plan_states;
    in_wall += r.plan_states_in_wall;
    too_fast += r.plan_steps_too_fast;
    task_seed_success[e.task].resize(seeds, 0.0);
    if (!r.success) continue;
    ++successes;
    steps_sum += static_cast<uint64_t>(r.steps_to_goal);
    if (static_cast<uint64_t>(e.seed) < seeds) s.seed_success[e.seed] += 1.0 / per_seed;
    const size_t executed = std::min(r.executed.size(), static_cast<size_t>(r.steps_to_goal) + 1);
    jerk_sum +=
        mean_squared_jerk(std::vector<sim::Vec2>(r.executed.begin(), r.executed.begin() + executed), 0.1);
    const int best = optimal_steps(e.problem);
    if (best > 0) {
      ratio_sum += static_cast<double>(r.steps_to_goal) / best;
      optimal_sum += best;
      ++ratio_count;
    }
  }
  for (auto& [task, t] : s.per_task) {
    std::vector<double>& rates = task_seed_success[task];
    const double per = static_cast<double>(t.episodes) / seeds;
    for (const Episode& e : episodes) {
      if (e.task == task && e.result.success && static_cast<uint64_t>(e.seed) < seeds)
        rates[e.seed] += 1.0 / per;
    }
    t.success_mean = mean_of(rates);
    t.success_std = std_of(rates);
  }
  s.success_rate = episodes.empty() ? 0 : static_cast<double>(successes) / episodes.size();
  s.success_mean_over_seeds = mean_of(s.seed_success);
  s.success_std_over_seeds = std_of(s.seed_success);
  s.steps_to_goal_mean = ratio(static_cast<double>(steps_sum), successes);
  s.optimal_steps_mean = ratio(optimal_sum, ratio_count);
  s.steps_over_optimal_mean = ratio(ratio_sum, ratio_count);
  s.mean_squared_jerk = ratio(jerk_sum, successes);
  s.latency_p50_ms = percentile(latency, 50) / 1000.0;
  s.latency_p99_ms = percentile(latency, 99) / 1000.0;
  s.latency_max_ms = percentile(latency, 100) / 1000.0;
  s.plan_calls = latency.size();
  s.first_route_cost_mean = ratio(route_cost_sum, first_plans);
  s.first_segments_mean = ratio(segments_sum, first_plans);
  s.reversing_share = ratio(static_cast<double>(reversing_steps), driven_steps);
  s.sharp_plan_knot_share = ratio(static_cast<double>(sharp_knots), s.plan_knots);
  s.plan_in_wall_share = ratio(static_cast<double>(in_wall), plan_states);
  s.plan_too_fast_share = ratio(static_cast<double>(too_fast), plan_states);
  return s;
}

nlohmann::ordered_json episode_json(int seed, const sim::Problem& problem, const EpisodeResult& result) {
  char hash[17];
  std::snprintf(hash, sizeof(hash), "%016llx", static_cast<unsigned long long>(result.first_plan_hash));
  const bool failed = !result.error.empty();
  nlohmann::ordered_json j;
  j["seed"] = seed;
  j["task"] = problem.task;
  j["start"] = {rounded(problem.start.x, 4), rounded(problem.start.y, 4)};
  j["goal"] = {rounded(problem.goal.x, 4), rounded(problem.goal.y, 4)};
  j["success"] = result.success;
  j["steps"] = result.success ? result.steps_to_goal : -1;
  j["replans"] = result.replans;
  j["first_outcome"] = failed ? "error" : planners::plan_outcome_name(result.first_outcome);
  j["first_reason"] = failed ? result.error : planners::plan_outcome_name(result.first_outcome);
  j["plan_hash"] = hash;
  if (problem.has_start_heading) {  // a car: its heading and its own figures
    j["start_heading_rad"] = rounded(problem.start_heading_rad, 4);
    j["contact_steps"] = result.contact_steps;
    j["reversing_steps"] = result.reversing_steps;
    j["plan_knots"] = result.plan_knots;
    j["sharp_plan_knots"] = result.sharp_plan_knots;
    j["plan_states"] = result.plan_states;
    j["plan_states_in_wall"] = result.plan_states_in_wall;
    j["plan_steps_too_fast"] = result.plan_steps_too_fast;
  }
  return j;
}

nlohmann::ordered_json ms_percentiles_json(const std::vector<uint64_t>& samples_us) {
  nlohmann::ordered_json j;
  j["p50"] = rounded(percentile(samples_us, 50) / 1000.0, 3);
  j["p90"] = rounded(percentile(samples_us, 90) / 1000.0, 3);
  j["p99"] = rounded(percentile(samples_us, 99) / 1000.0, 3);
  j["max"] = rounded(percentile(samples_us, 100) / 1000.0, 3);
  return j;
}

}  // namespace xd::eval
