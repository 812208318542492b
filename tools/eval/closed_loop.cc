#include "closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>

#include "alloc_counter.h"
#include "xd/planners/pd_tracker.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/tasks.h"

namespace xd::eval {

bool maze_of_env(const char* env, sim::MazeKind* kind) {
  for (const char* name : {"medium", "large", "giant"}) {
    if (std::strstr(env, name) != nullptr) return sim::parse_maze_kind(name, kind);
  }
  return false;
}

double percentile(std::vector<uint64_t> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * values.size()));
  return static_cast<double>(values[rank == 0 ? 0 : std::min(rank, values.size()) - 1]);
}

std::string read_file(const std::string& path, std::vector<uint8_t>* bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return "cannot open " + path;
  bytes->clear();
  uint8_t chunk[1 << 16];
  size_t n;
  while ((n = std::fread(chunk, 1, sizeof(chunk), f)) > 0) bytes->insert(bytes->end(), chunk, chunk + n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  return failed ? "cannot read " + path : "";
}

namespace {

planners::Plan plan_once(planners::Planner& planner, const planners::PlanRequest& request,
                         const EpisodeConfig& config, const Clock& clock, EpisodeResult* result) {
  Budget budget;
  if (config.enforce_deadline && config.deadline_us > 0) {
    budget.clock = &clock;
    budget.deadline = Deadline::after(clock, config.deadline_us);
  }
  planners::Plan plan;
  const uint64_t t0 = clock.now_us();
  Status status;
  {
    test::AllocCounter counter;
    status = planner.plan(request, budget, &plan);
    result->heap_allocations += counter.allocations();
  }
  const uint64_t elapsed = clock.now_us() - t0;
  result->plan_latency_us.push_back(elapsed);
  result->plan_stats.push_back(plan.stats);
  if (config.deadline_us > 0 && elapsed > config.deadline_us) ++result->deadline_misses;
  if (status != Status::kOk) {
    result->error = std::string("plan() failed: ") + status_name(status);
    plan.steps = 0;
  }
  return plan;
}

}  // namespace

EpisodeResult run_episode(planners::Planner& planner, const sim::MazeLayout& layout, const sim::Problem& problem,
                          const EpisodeConfig& config, const Clock& clock) {
  EpisodeResult result;
  sim::MazeWorld world(layout);
  if (world.set_position(0, problem.start) != Status::kOk) {
    result.error = "start is not in free space";
    return result;
  }
  planners::PlanRequest request = config.request;
  request.start[0] = problem.start.x;
  request.start[1] = problem.start.y;
  request.goal[0] = problem.goal.x;
  request.goal[1] = problem.goal.y;

  planners::Plan plan = plan_once(planner, request, config, clock, &result);
  result.first_outcome = plan.outcome;
  for (uint32_t i = 0; i < plan.steps; ++i) result.planned.push_back({plan.state(i)[0], plan.state(i)[1]});
  for (const planners::Waypoint& w : plan.waypoints) result.waypoints.push_back({w.state[0], w.state[1]});
  // Replans keep the first plan's pace: env steps per TDR unit of route (the paper's constant
  // dilation), so the remaining route gets a proportionally shorter horizon and fewer segments.
  const float first_dilation =
      plan.stats.route_cost_tdr > 0.0f && plan.steps > 1 ? (plan.steps - 1) / plan.stats.route_cost_tdr : 0.0f;

  planners::TrackerParams tracker_params;
  tracker_params.replan_distance_m = config.replan_distance_m;
  planners::PdTracker tracker(tracker_params);
  tracker.reset(plan);
  sim::Vec2 xy = problem.start;
  result.executed.push_back(xy);
  for (uint32_t step = 0; step < config.max_steps; ++step) {
    float state[2] = {xy.x, xy.y}, action[2] = {0.0f, 0.0f};
    if (!tracker.act(state, action)) {
      action[0] = action[1] = 0.0f;  // no plan: hold still
    }
    if (tracker.wants_replan() && result.replans < config.max_replans) {
      // Replan from here, at the first plan's pace (cd has no route: it keeps its K).
      ++result.replans;
      request.start[0] = xy.x;
      request.start[1] = xy.y;
      request.seed = config.request.seed + result.replans;
      if (first_dilation > 0.0f) {
        request.horizon = planners::HorizonMode::kAdaptive;
        request.steps_per_tdr_unit = first_dilation;
      }
      planners::Plan next = plan_once(planner, request, config, clock, &result);
      if (next.steps > 0) {
        plan = next;
        tracker.reset(plan);
        (void)tracker.act(state, action);
      }
    }
    (void)world.step(sim::Vec2{action[0], action[1]});
    xy = world.position(0);
    result.executed.push_back(xy);
    if (sim::is_success(xy, problem.goal)) {
      result.success = true;
      result.steps_to_goal = static_cast<int>(step + 1);
      break;
    }
  }
  return result;
}

}  // namespace xd::eval
