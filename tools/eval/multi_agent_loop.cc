#include "multi_agent_loop.h"

#include <algorithm>
#include <cmath>

#include "alloc_counter.h"
#include "closed_loop.h"
#include "xd/planners/plan_follower.h"
#include "xd/sim/maze_vehicle.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/tasks.h"

namespace xd::eval {
namespace {

void shuffle(std::vector<int>* v, Pcg32& rng) {
  for (size_t i = v->size(); i > 1; --i) std::swap((*v)[i - 1], (*v)[rng.bounded(static_cast<uint32_t>(i))]);
}

bool contains(const std::vector<sim::Cell>& cells, sim::Cell c) {
  return std::find(cells.begin(), cells.end(), c) != cells.end();
}

}  // namespace

Status sample_multi_agent_problems(sim::MazeKind maze, uint32_t agents, Pcg32& rng, std::vector<sim::Problem>* out) {
  out->clear();
  const auto& tasks = sim::ogbench_tasks(maze);
  std::vector<sim::Cell> inits, goals, extra_starts, extra_goals;
  for (const sim::TaskSpec& t : tasks) {
    inits.push_back(t.init);
    goals.push_back(t.goal);
  }
  for (const sim::Cell& g : goals) {
    if (!contains(inits, g) && !contains(extra_starts, g)) extra_starts.push_back(g);
  }
  for (const sim::Cell& s : inits) {
    if (!contains(goals, s) && !contains(extra_goals, s)) extra_goals.push_back(s);
  }
  const size_t extra = std::min(extra_starts.size(), extra_goals.size());
  if (agents == 0 || agents > tasks.size() + extra) return Status::kOutOfRange;
  std::vector<int> task_order(tasks.size()), start_order(extra_starts.size()), goal_order(extra_goals.size());
  for (size_t i = 0; i < task_order.size(); ++i) task_order[i] = static_cast<int>(i);
  for (size_t i = 0; i < start_order.size(); ++i) start_order[i] = static_cast<int>(i);
  for (size_t i = 0; i < goal_order.size(); ++i) goal_order[i] = static_cast<int>(i);
  shuffle(&task_order, rng);
  shuffle(&start_order, rng);
  shuffle(&goal_order, rng);
  for (uint32_t a = 0; a < agents; ++a) {
    sim::Problem p;
    sim::Cell s, g;
    if (a < tasks.size()) {
      p.task = task_order[a] + 1;
      s = tasks[task_order[a]].init;
      g = tasks[task_order[a]].goal;
    } else {
      p.task = 0;  // not one of the five tasks
      s = extra_starts[start_order[a - tasks.size()]];
      g = extra_goals[goal_order[a - tasks.size()]];
    }
    p.start = sim::noisy_cell_point(s, rng);
    p.goal = sim::noisy_cell_point(g, rng);
    out->push_back(p);
  }
  return Status::kOk;
}

MultiAgentEpisodeResult run_multi_agent_episode(planners::MultiAgentPlanner& planner, const sim::MazeLayout& layout,
                                                const std::vector<sim::Problem>& problems,
                                                const MultiAgentEpisodeConfig& config, uint64_t seed,
                                                const Clock& clock) {
  MultiAgentEpisodeResult result;
  const int n = static_cast<int>(problems.size());
  sim::MazeWorldDef def;
  def.agent_count = n;
  def.agent_contacts = true;
  if (n < 1 || n > sim::kMaxAgents) {
    result.error = "agent count out of range";
    return result;
  }
  sim::MazeWorld world(layout, def);
  std::vector<float> starts, goals;
  for (int a = 0; a < n; ++a) {
    if (world.set_position(a, problems[a].start) != Status::kOk) {
      result.error = "a start is not in free space";
      return result;
    }
    starts.insert(starts.end(), {problems[a].start.x, problems[a].start.y});
    goals.insert(goals.end(), {problems[a].goal.x, problems[a].goal.y});
  }
  planners::MultiAgentRequest request = config.request;
  request.agents = static_cast<uint32_t>(n);
  request.starts = Span<const float>(starts.data(), starts.size());
  request.goals = Span<const float>(goals.data(), goals.size());
  request.seed = seed;
  Status status;
  const uint64_t t0 = clock.now_us();
  {
    test::AllocCounter counter;
    status = planner.plan(request, Budget(), &result.stats);
    result.heap_allocations = counter.allocations();
  }
  result.plan_latency_us = clock.now_us() - t0;
  if (status != Status::kOk) {
    result.error = std::string("plan() failed: ") + status_name(status);
    return result;
  }

  // Each agent: its plan as a Plan view, followed by the daemon's PlanFollower (one set of
  // defaults; no replanning: a joint replan would re-plan every agent), which drives the agent's
  // maze vehicle through hal::Vehicle, as the single-agent closed loop does.
  const uint64_t step_us = config.follower.env_step_us;
  std::vector<planners::Plan> plans(n);
  std::vector<planners::PlanFollower> followers(n, planners::PlanFollower(config.follower));
  std::vector<sim::MazeVehicle> vehicles(n);
  result.executed.resize(n);
  result.planned.resize(n);
  result.first_arrival.assign(n, -1);
  for (int a = 0; a < n; ++a) {
    const planners::AgentPlan& ap = planner.agent(static_cast<uint32_t>(a));
    plans[a].outcome = ap.outcome;
    plans[a].steps = ap.steps;
    plans[a].state_dim = planner.pack().meta().state_dim;
    plans[a].states = ap.states;
    sim::MazeVehicleConfig vehicle_config;
    vehicle_config.env_step_us = step_us;
    vehicle_config.agent = a;
    if (vehicles[a].configure(&world, vehicle_config, 0) != Status::kOk) {
      result.error = "vehicle configure failed";
      return result;
    }
    const float goal[2] = {problems[a].goal.x, problems[a].goal.y};
    followers[a].begin_mission(goal, 2);
    if (plans[a].steps > 0) followers[a].follow(plans[a], 0);
    result.outcomes.push_back(ap.outcome);
    for (uint32_t i = 0; i < ap.steps; ++i) result.planned[a].push_back({ap.states[2 * i], ap.states[2 * i + 1]});
    result.executed[a].push_back(problems[a].start);
  }
  for (uint32_t step = 0; step < config.max_steps; ++step) {
    const uint64_t now_us = uint64_t{step} * step_us;
    for (int a = 0; a < n; ++a) {
      hal::VehicleStateSample sample;
      (void)vehicles[a].latest_state(&sample);  // configured above: always a sample
      const float state[2] = {sample.state.x_m, sample.state.y_m};
      (void)followers[a].check(state, now_us);               // decisions only matter for replanning, off here
      send_due_setpoint(followers[a], vehicles[a], now_us);  // no plan: no setpoint, the agent holds
    }
    if (sim::step_together(&world, vehicles.data(), n, now_us + step_us) != Status::kOk) {
      result.error = "the maze world refused a step";
      return result;
    }
    bool all = true, touching = false, violating = false;
    for (int a = 0; a < n; ++a) {
      const sim::Vec2 xy = world.position(a);
      result.executed[a].push_back(xy);
      const bool reached = sim::is_success(xy, problems[a].goal);
      if (reached && result.first_arrival[a] < 0) result.first_arrival[a] = static_cast<int>(step + 1);
      all = all && reached;
      for (int b = 0; b < a; ++b) {
        const sim::Vec2 other = world.position(b);
        const float d = std::hypot(xy.x - other.x, xy.y - other.y);
        if (d < result.min_distance_m) {
          result.min_distance_m = d;
          result.min_distance_step = static_cast<int>(step + 1);
          result.min_pair[0] = b;
          result.min_pair[1] = a;
        }
        touching = touching || d <= config.contact_m;
        violating = violating || d < config.delta_m;
      }
    }
    result.contact_steps += touching;
    result.delta_violation_steps += violating;
    if (all) {
      result.all_reached = true;
      result.steps_to_all = static_cast<int>(step + 1);
      break;
    }
  }
  result.success = result.all_reached && result.delta_violation_steps == 0;
  return result;
}

}  // namespace xd::eval
