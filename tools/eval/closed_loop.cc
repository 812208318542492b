#include "closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>

#include "alloc_counter.h"
#include "xd/planners/plan_follower.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/maze_vehicle.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/tasks.h"

namespace xd::eval {

bool maze_of_env(const char* env, sim::MazeKind* kind) {
  for (const char* name : {"medium", "large", "giant"}) {
    if (std::strstr(env, name) != nullptr) return sim::parse_maze_kind(name, kind);
  }
  return false;
}

std::string problem_error(const sim::WallMap& layout, const sim::Problem& problem) {
  const std::pair<const char*, sim::Vec2> points[] = {{"start", problem.start}, {"goal", problem.goal}};
  for (const auto& [name, p] : points) {
    char where[96];
    std::snprintf(where, sizeof(where), "%s (%.2f, %.2f)", name, static_cast<double>(p.x), static_cast<double>(p.y));
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return std::string(name) + " is not finite";
    const sim::Vec2 lo = layout.min_corner(), hi = layout.max_corner();
    if (p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y)
      return std::string(where) + " is outside the map";
    if (layout.distance_to_walls_m(p) < sim::kAgentRadius_m) {
      return std::string(where) + " is in a wall (the point's 0.7 m disk overlaps one)";
    }
  }
  return "";
}

double percentile(std::vector<uint64_t> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * values.size()));
  return static_cast<double>(values[rank == 0 ? 0 : std::min(rank, values.size()) - 1]);
}

void send_due_setpoint(const planners::PlanFollower& follower, hal::Vehicle& vehicle, uint64_t now_us) {
  if (!follower.following()) return;
  const planners::FollowSetpoint due = follower.setpoint(now_us);
  hal::can::Setpoint sp;
  sp.x_m = due.position[0];
  sp.y_m = due.position[1];
  sp.vx_mps = due.velocity_per_s[0];
  sp.vy_mps = due.velocity_per_s[1];
  // A plan's states are finite (the planner checks them): the maze vehicle cannot refuse it.
  (void)vehicle.write_setpoint(sp, now_us);
}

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

EpisodeResult run_episode(planners::Planner& planner, const sim::WallMap& layout, const sim::Problem& problem,
                          const EpisodeConfig& config, const Clock& clock) {
  EpisodeResult result;
  sim::MazeWorld world(layout);
  if (world.set_position(0, problem.start) != Status::kOk) {
    result.error = "start is not in free space";
    return result;
  }
  // The vehicle: the maze point behind hal::Vehicle, in simulated time (one env step per
  // env_step_us), driven by the same follower as xdiffuserd.
  const uint64_t step_us = config.follower.env_step_us;
  sim::MazeVehicle vehicle;
  sim::MazeVehicleConfig vehicle_config;
  vehicle_config.env_step_us = step_us;
  if (vehicle.configure(&world, vehicle_config, 0) != Status::kOk) {
    result.error = "vehicle configure failed";
    return result;
  }
  planners::PlanFollower follower(config.follower);
  const float goal[2] = {problem.goal.x, problem.goal.y};
  follower.begin_mission(goal, 2);
  planners::PlanRequest request = config.request;
  const float start[2] = {problem.start.x, problem.start.y};
  follower.next_request(start, &request);

  planners::Plan plan = plan_once(planner, request, config, clock, &result);
  result.first_outcome = plan.outcome;
  result.first_plan_hash = plan.steps > 0 ? fnv1a64(plan.states.data(), plan.states.size_bytes()) : 0;
  for (uint32_t i = 0; i < plan.steps; ++i) result.planned.push_back({plan.state(i)[0], plan.state(i)[1]});
  for (const planners::Waypoint& w : plan.waypoints) result.waypoints.push_back({w.state[0], w.state[1]});
  if (plan.steps > 0) follower.follow(plan, 0);

  result.executed.push_back(problem.start);
  for (uint32_t step = 0; step < config.max_steps; ++step) {
    const uint64_t now_us = uint64_t{step} * step_us;
    hal::VehicleStateSample sample;
    (void)vehicle.latest_state(&sample);
    const float state[2] = {sample.state.x_m, sample.state.y_m};
    const planners::FollowDecision decision = follower.check(state, now_us);
    // kGiveUp: past max_replans the evaluator keeps the last plan (the OGBench protocol).
    if (decision == planners::FollowDecision::kReplanDrift ||
        decision == planners::FollowDecision::kReplanStuck ||
        decision == planners::FollowDecision::kReplanExhausted) {
      follower.count_replan();
      ++result.replans;
      follower.next_request(state, &request);
      request.seed = config.request.seed + result.replans;
      planners::Plan next = plan_once(planner, request, config, clock, &result);
      if (next.steps > 0) {
        plan = next;
        follower.follow(plan, now_us);
      }
    }
    send_due_setpoint(follower, vehicle, now_us);  // no plan: no setpoint, the point holds still
    (void)vehicle.read(now_us + step_us);
    const sim::Vec2 xy = vehicle.position();
    result.executed.push_back(xy);
    if (sim::is_success(xy, problem.goal)) {
      result.success = true;
      result.steps_to_goal = static_cast<int>(step + 1);
      break;
    }
  }
  result.resyncs = follower.resyncs();
  return result;
}

}  // namespace xd::eval
