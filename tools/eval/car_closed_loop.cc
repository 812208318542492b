#include "car_closed_loop.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdio>

#include "path_metrics.h"
#include "xd/planners/car_model.h"
#include "xd/planners/plan_follower.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/car_footprint.h"
#include "xd/sim/car_rs_join.h"
#include "xd/sim/car_world.h"
#include "xd/sim/tasks.h"

namespace xd::eval {
namespace {

using planners::kCarStateDim;

constexpr float kReversing_mps = -0.05f;
constexpr float kEnvStep_s = 0.1f;

void finish(ShapedCarPlan* out, const planners::Plan& in) {
  out->plan = in;
  out->plan.state_dim = kCarStateDim;
  out->plan.steps = static_cast<uint32_t>(out->states.size() / kCarStateDim);
  out->times_s.resize(out->plan.steps);
  for (uint32_t i = 0; i < out->plan.steps; ++i) out->times_s[i] = static_cast<float>(i) * kEnvStep_s;
  out->plan.states = Span<const float>(out->states.data(), out->states.size());
  out->plan.times_s = Span<const float>(out->times_s.data(), out->times_s.size());
}

}  // namespace

bool shape_car_plan(const planners::Plan& in, CarPlanShape shape, ShapedCarPlan* out, double rs_radius_m) {
  out->states.clear();
  out->plan = planners::Plan{};
  if (in.steps == 0 || in.state_dim != kCarStateDim) return false;
  if (shape == CarPlanShape::kAsPlanned) {
    out->states.assign(in.states.begin(), in.states.end());
    finish(out, in);
    return true;
  }
  if (shape == CarPlanShape::kGraphHeading) {
    // Heading of the segment to the next state (the last keeps the previous one), forward speed
    // of that segment; at a repeated position the heading carries over.
    float cos_h = in.state(0)[2], sin_h = in.state(0)[3];
    for (uint32_t i = 0; i < in.steps; ++i) {
      const float* s = in.state(i);
      float v = 0.0f;
      if (i + 1 < in.steps) {
        const float dx = in.state(i + 1)[0] - s[0], dy = in.state(i + 1)[1] - s[1];
        const float d = std::hypot(dx, dy);
        if (d > 1e-4f) {
          cos_h = dx / d;
          sin_h = dy / d;
        }
        v = d / kEnvStep_s;
      }
      out->states.insert(out->states.end(), {s[0], s[1], cos_h, sin_h, v});
    }
    finish(out, in);
    return true;
  }
  // kReedsShepp: the route's states in order, each at the time the graph-only plan passes it
  // (its cumulative TDR cost on the plan's axis, executed at the plan's scale). Joining the
  // waypoints instead (states interpolated linearly between two vertices, heading and speed
  // included) made curves between poses no data state has, and their map check did not carry over.
  const size_t count = in.route_cost_tdr.size();
  if (count == 0 || in.route_states.size() != count * kCarStateDim) return false;
  const float scale =
      in.stats.execution_scale > 0.0f && in.stats.execution_scale <= 1.0f ? in.stats.execution_scale : 1.0f;
  std::vector<sim::CarPose> poses;
  std::vector<float> times;
  for (size_t i = 0; i < count; ++i) {
    const float* s = in.route_states.data() + i * kCarStateDim;
    poses.push_back(sim::CarPose{s[0], s[1], std::atan2(s[3], s[2])});
    times.push_back(in.route_cost_tdr[i] * in.stats.dilation * scale);
  }
  // The route's first state is the start state; the plan's own first state is the car's.
  poses.front() = sim::CarPose{in.state(0)[0], in.state(0)[1], std::atan2(in.state(0)[3], in.state(0)[2])};
  times.front() = 0.0f;
  if (sim::reeds_shepp_timed_states(poses.data(), times.data(), static_cast<uint32_t>(poses.size()),
                                    rs_radius_m, &out->states) == 0) {
    out->states.clear();
    return false;
  }
  finish(out, in);
  return true;
}

PlanFeasibility plan_feasibility(const sim::MazeLayout& layout, const planners::Plan& plan,
                                 float max_speed_mps) {
  PlanFeasibility f;
  const double step_limit_m = 1.01 * max_speed_mps * kEnvStep_s;
  for (uint32_t i = 0; i < plan.steps; ++i) {
    const float* s = plan.state(i);
    ++f.states;
    if (layout.distance_to_walls_m({s[0], s[1]}) <= 0.0f) ++f.in_wall;
    if (i + 1 < plan.steps &&
        std::hypot(plan.state(i + 1)[0] - s[0], plan.state(i + 1)[1] - s[1]) > step_limit_m)
      ++f.too_fast;
  }
  return f;
}

std::string car_problem_error(const sim::MazeLayout& layout, const sim::Problem& problem) {
  const sim::Vec2 points[] = {problem.start, problem.goal};
  for (int k = 0; k < 2; ++k) {
    const char* name = k == 0 ? "start" : "goal";
    const sim::Vec2 p = points[k];
    char where[96];
    std::snprintf(where, sizeof(where), "%s (%.2f, %.2f)", name, static_cast<double>(p.x),
                  static_cast<double>(p.y));
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return std::string(name) + " is not finite";
    const sim::Vec2 lo = layout.min_corner(), hi = layout.max_corner();
    if (p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y)
      return std::string(where) + " is outside the maze";
  }
  if (!problem.has_start_heading || !std::isfinite(problem.start_heading_rad))
    return "the start has no heading";
  const planners::CarModel model;
  const sim::CarPose pose{problem.start.x, problem.start.y, problem.start_heading_rad};
  if (sim::car_hits_walls(layout, model, pose, 0.0)) {
    char why[128];
    std::snprintf(why, sizeof(why), "start (%.2f, %.2f, %.2f rad): the car's body overlaps a wall",
                  static_cast<double>(problem.start.x), static_cast<double>(problem.start.y),
                  static_cast<double>(problem.start_heading_rad));
    return why;
  }
  if (layout.distance_to_walls_m(problem.goal) <= 0.0f) return "the goal is in a wall";
  return "";
}

float car_goal_heading(float away_rad, const std::function<bool(float heading_rad)>& accepted) {
  constexpr int kSteps = 8;  // 22.5 degrees each side, up to facing the start
  for (int k = 0; k < 2 * kSteps; ++k) {  // away, +22.5, -22.5, +45, ..., +180 (nearest to away first)
    const int step = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);
    const float heading =
        away_rad + static_cast<float>(3.141592653589793 * (k == 2 * kSteps - 1 ? kSteps : step) / kSteps);
    if (accepted(heading)) return heading;
  }
  return away_rad;
}

EpisodeResult run_car_episode(planners::Planner& planner, const sim::MazeLayout& layout,
                              const sim::Problem& problem, const EpisodeConfig& config, CarPlanShape shape,
                              const Clock& clock) {
  EpisodeResult result;
  result.error = car_problem_error(layout, problem);
  if (!result.error.empty()) return result;
  sim::CarWorld world(layout);
  const sim::CarState start{problem.start.x, problem.start.y, problem.start_heading_rad, 0.0f};
  if (world.set_state(0, start) != Status::kOk) {
    result.error = "the car cannot stand at the start";
    return result;
  }
  const uint64_t step_us = config.follower.env_step_us;
  planners::FollowerParams params = config.follower;
  params.distance_dims = 2;  // a car's goal is a place, any heading
  planners::PlanFollower follower(params);
  // The goal state the planner embeds: the goal position at rest, facing away from the start or,
  // when the planner refuses that goal, the heading nearest to it that it accepts (a heading is
  // needed to embed a state; the success test ignores it). Facing away alone often faced a wall
  // where no data state did (invalid_goal). The probes are graph-only plans outside the
  // measured calls.
  float start_state[kCarStateDim];
  sim::car_plan_state(world.state(0), start_state);
  const float goal_heading = car_goal_heading(
      std::atan2(problem.goal.y - problem.start.y, problem.goal.x - problem.start.x), [&](float heading) {
        planners::PlanRequest probe = config.request;
        probe.method = planners::Method::kGraphOnly;
        std::copy(start_state, start_state + kCarStateDim, probe.start);
        const float g[kCarStateDim] = {problem.goal.x, problem.goal.y, std::cos(heading), std::sin(heading),
                                       0.0f};
        std::copy(g, g + kCarStateDim, probe.goal);
        planners::Plan plan;
        (void)planner.plan(probe, Budget(), &plan);
        return plan.outcome != planners::PlanOutcome::kInvalidGoal;
      });
  const float goal[kCarStateDim] = {problem.goal.x, problem.goal.y, std::cos(goal_heading),
                                    std::sin(goal_heading), 0.0f};
  follower.begin_mission(goal, kCarStateDim);
  planners::PlanRequest request = config.request;
  if (shape != CarPlanShape::kAsPlanned) request.method = planners::Method::kGraphOnly;
  float state[kCarStateDim];
  sim::car_plan_state(world.state(0), state);
  follower.next_request(state, &request);

  // Two buffers: the one followed stays valid while the next is shaped.
  ShapedCarPlan shaped[2];
  int current = 0;
  auto take = [&](const planners::Plan& raw, uint64_t now_us, bool first) {
    ShapedCarPlan& slot = shaped[first ? 0 : 1 - current];
    if (!shape_car_plan(raw, shape, &slot, config.car_rs_radius_m)) return false;
    current = static_cast<int>(&slot - shaped);
    const KnotCurvature k =
        sharp_knots(slot.plan.states.data(), slot.plan.steps, kCarStateDim, kSharpCurvature_per_m);
    result.plan_knots += k.knots;
    result.sharp_plan_knots += k.sharp;
    const PlanFeasibility f = plan_feasibility(layout, slot.plan, planners::CarModel{}.max_speed_mps);
    result.plan_states += f.states;
    result.plan_states_in_wall += f.in_wall;
    result.plan_steps_too_fast += f.too_fast;
    follower.follow(slot.plan, now_us);
    return true;
  };

  const planners::Plan first = plan_once(planner, request, config, clock, &result);
  result.first_outcome = first.outcome;
  if (first.steps > 0 && take(first, 0, true)) {
    const planners::Plan& p = shaped[current].plan;
    result.first_plan_hash = fnv1a64(p.states.data(), p.states.size_bytes());
    for (uint32_t i = 0; i < p.steps; ++i) result.planned.push_back({p.state(i)[0], p.state(i)[1]});
  }
  for (const planners::Waypoint& w : first.waypoints) result.waypoints.push_back({w.state[0], w.state[1]});

  auto record = [&](const sim::CarState& s) {
    result.executed.push_back({s.x_m, s.y_m});
    result.executed_car.insert(result.executed_car.end(), {s.x_m, s.y_m, s.heading_rad, s.speed_mps});
  };
  record(world.state(0));
  for (uint32_t step = 0; step < config.max_steps; ++step) {
    const uint64_t now_us = uint64_t{step} * step_us;
    sim::car_plan_state(world.state(0), state);
    const planners::FollowDecision decision = follower.check(state, now_us);
    // kGiveUp: past max_replans the last plan is kept (the point maze's rule).
    if (decision == planners::FollowDecision::kReplanDrift ||
        decision == planners::FollowDecision::kReplanStuck ||
        decision == planners::FollowDecision::kReplanExhausted) {
      follower.count_replan();
      ++result.replans;
      follower.next_request(state, &request);
      request.seed = config.request.seed + result.replans;
      const planners::Plan next = plan_once(planner, request, config, clock, &result);
      if (next.steps > 0) (void)take(next, now_us, false);
    }
    // No plan: car_command brakes.
    const planners::CarCommand cmd = follower.car_command(state, now_us);
    if (world.step(cmd.control) != Status::kOk) {
      result.error = "the car world refused a control";
      break;
    }
    const sim::CarState s = world.state(0);
    record(s);
    ++result.driven_steps;
    if (s.speed_mps < kReversing_mps) ++result.reversing_steps;
    if (sim::is_success({s.x_m, s.y_m}, problem.goal)) {
      result.success = true;
      result.steps_to_goal = static_cast<int>(step + 1);
      break;
    }
  }
  result.contact_steps = world.contact_steps(0);
  result.resyncs = follower.resyncs();
  return result;
}

}  // namespace xd::eval
