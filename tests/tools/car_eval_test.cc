// The car evaluation's pieces (tools/eval/car_closed_loop.h, path_metrics.h, sim/car_rs_join.h):
// the graph-rs joiner against closed-form Reeds-Shepp lengths, the knot curvature metric on
// arcs of known radius, the baselines' plan shapes, the car closed loop on a synthetic plan and
// the per-episode JSON of a car.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <vector>

#include "alloc_counter.h"
#include "car_closed_loop.h"
#include "eval_summary.h"
#include "path_metrics.h"
#include "xd/planners/plan_follower.h"
#include "xd/sim/car_rs_join.h"
#include "xd/sim/car_world.h"
#include "xd/sim/tasks.h"

namespace xd::eval {
namespace {

using planners::kCarStateDim;
constexpr double kPi = 3.14159265358979323846;

sim::CarPose end_of(const sim::CarPath& path) {
  sim::CarPose p = path.pieces.front().start;
  for (const sim::CarPathPiece& piece : path.pieces)
    p = sim::advance_on_arc(piece.start, piece.curvature_per_m, piece.length_m);
  return p;
}

// GIVEN pose pairs whose shortest Reeds-Shepp curve is known in closed form WHEN joined THEN
// the length, the reversed metres and the end pose match.
TEST(CarRsJoin, LegsMatchClosedFormLengths) {
  const double r = 2.0;
  struct Case {
    sim::CarPose a, b;
    double length_m, reverse_m;
  } cases[] = {
      {{0, 0, 0}, {5, 0, 0}, 5.0, 0.0},                          // straight ahead
      {{0, 0, 0}, {-3, 0, 0}, 3.0, 3.0},                         // straight back
      {{0, 0, 0}, {r, r, kPi / 2}, r * kPi / 2, 0.0},            // quarter circle left
      {{0, 0, 0}, {r, -r, -kPi / 2}, r * kPi / 2, 0.0},          // quarter circle right
      {{0, 0, 0}, {-r, r, -kPi / 2}, r * kPi / 2, r * kPi / 2},  // quarter circle left, reversing
      {{1, 2, 0.5}, {1 + 4 * std::cos(0.5), 2 + 4 * std::sin(0.5), 0.5}, 4.0, 0.0},  // straight, any heading
  };
  for (const Case& c : cases) {
    const sim::CarPath path = sim::reeds_shepp_leg(c.a, c.b, r);
    ASSERT_FALSE(path.pieces.empty());
    EXPECT_NEAR(path.length_m, c.length_m, 1e-6);
    EXPECT_NEAR(path.reverse_m, c.reverse_m, 1e-6);
    const sim::CarPose e = end_of(path);
    EXPECT_NEAR(e.x_m, c.b.x_m, 1e-6);
    EXPECT_NEAR(e.y_m, c.b.y_m, 1e-6);
    EXPECT_NEAR(std::remainder(e.heading_rad - c.b.heading_rad, 2 * kPi), 0.0, 1e-6);
  }
  // A heading reversal in place is no closed-form primitive, but it must end where asked and
  // be no shorter than the straight-line distance.
  const sim::CarPath turn = sim::reeds_shepp_leg({0, 0, 0}, {0, 0, kPi}, r);
  EXPECT_GT(turn.cusps, 0u);
  EXPECT_NEAR(end_of(turn).x_m, 0.0, 1e-6);
  EXPECT_TRUE(sim::reeds_shepp_leg({0, 0, 0}, {1, 1, 0}, 0.0).pieces.empty());
  EXPECT_TRUE(sim::reeds_shepp_leg({0, 0, NAN}, {1, 1, 0}, r).pieces.empty());
}

// GIVEN two legs timed 20 and 10 env steps WHEN sampled THEN one state per step, each leg at
// its constant speed (reverse negative), the last state the final pose at rest.
// The graph builder's offline edge check (medium maze: cells (1,1) and (1,2) at (0, 0) and (4, 0)
// are free, (1,3) at (8, 0) and (3,1) at (0, 8) are walls, (5,1) at (0, 16) is free).
TEST(CarRsJoin, LegClearanceAgainstTheWalls) {
  const sim::MazeLayout& medium = sim::MazeLayout::get(sim::MazeKind::kMedium);
  const planners::CarModel model;
  const double r = 2.0, half_pi = kPi / 2;
  EXPECT_TRUE(sim::reeds_shepp_leg_clear(medium, model, {0, 0, 0}, {4, 0, 0}, r, 0.05, 0.05));
  EXPECT_TRUE(sim::reeds_shepp_leg_clear(medium, model, {4, 0, 0}, {0, 0, 0}, r, 0.05, 0.05));  // backing
  // Both ends free, the curve through the wall cell between them.
  EXPECT_FALSE(sim::reeds_shepp_leg_clear(medium, model, {0, 0, half_pi}, {0, 16, half_pi}, r, 0.05, 0.05));
  // The body at the far end overlaps the wall at x >= 6.
  EXPECT_FALSE(sim::reeds_shepp_leg_clear(medium, model, {0, 0, 0}, {5.2, 0, 0}, r, 0.05, 0.05));
  // A turn to face the other way needs more room than a cell's 4 m when done in place: the
  // curve leaves the corridor (y = 0 +- 2, walls beyond), unlike the straight legs above.
  EXPECT_FALSE(sim::reeds_shepp_leg_clear(medium, model, {4, -1.5, 0}, {4, -1.5, kPi}, r, 0.05, 0.05));
  EXPECT_FALSE(sim::reeds_shepp_leg_clear(medium, model, {0, 0, 0}, {4, 0, 0}, r, 0.05, 0.0));
  EXPECT_FALSE(sim::reeds_shepp_leg_clear(medium, model, {0, 0, NAN}, {4, 0, 0}, r, 0.05, 0.05));
}

// The goal state faces away from the start unless refused; then the nearest accepted heading.
TEST(CarGoalHeading, FacingAwayWhenAcceptedElseTheNearestAcceptedHeading) {
  const float step = static_cast<float>(kPi / 8);
  std::vector<float> asked;
  auto only = [&](float wanted) {
    return [&asked, wanted](float h) {
      asked.push_back(h);
      return std::fabs(std::remainder(h - wanted, 2 * kPi)) < 1e-4;
    };
  };
  EXPECT_NEAR(car_goal_heading(0.3f, only(0.3f)), 0.3f, 1e-6f);
  EXPECT_EQ(asked.size(), 1u);
  asked.clear();
  EXPECT_NEAR(car_goal_heading(0.3f, only(0.3f - 2 * step)), 0.3f - 2 * step, 1e-5f);
  ASSERT_EQ(asked.size(), 5u);  // away, +1, -1, +2, -2 steps
  EXPECT_NEAR(asked[1], 0.3f + step, 1e-5f);
  EXPECT_NEAR(asked[2], 0.3f - step, 1e-5f);
  asked.clear();
  EXPECT_NEAR(std::remainder(car_goal_heading(0.3f, only(0.3f + kPi)) - (0.3f + kPi), 2 * kPi), 0.0, 1e-5);
  EXPECT_EQ(asked.size(), 16u);  // facing the start is the last one asked
  asked.clear();
  EXPECT_EQ(car_goal_heading(0.7f, [&](float h) { return asked.push_back(h), false; }), 0.7f);  // none
  EXPECT_EQ(asked.size(), 16u);
}

TEST(CarRsJoin, TimedStatesKeepTheRoutesPace) {
  const sim::CarPose poses[] = {{0, 0, 0}, {4, 0, 0}, {2, 0, 0}};
  const float times[] = {0.0f, 20.0f, 30.0f};
  std::vector<float> states;
  const uint32_t n = sim::reeds_shepp_timed_states(poses, times, 3, 2.0, &states);
  ASSERT_EQ(n, 31u);
  ASSERT_EQ(states.size(), size_t{n} * kCarStateDim);
  EXPECT_NEAR(states[10 * kCarStateDim + 0], 2.0, 1e-5);
  EXPECT_NEAR(states[10 * kCarStateDim + 4], 4.0 / 2.0, 1e-5);  // 4 m in 2 s
  EXPECT_NEAR(states[25 * kCarStateDim + 0], 3.0, 1e-5);
  EXPECT_NEAR(states[25 * kCarStateDim + 4], -2.0 / 1.0, 1e-5);  // 2 m back in 1 s
  EXPECT_NEAR(states[30 * kCarStateDim + 0], 2.0, 1e-6);
  EXPECT_EQ(states[30 * kCarStateDim + 4], 0.0f);
  const float unordered[] = {0.0f, 20.0f, 10.0f};
  EXPECT_EQ(sim::reeds_shepp_timed_states(poses, unordered, 3, 2.0, &states), 0u);
}

std::vector<float> arc_states(double radius_m, double step_m, int count) {
  std::vector<float> s;
  for (int i = 0; i < count; ++i) {
    const double a = i * step_m / radius_m;
    s.insert(s.end(),
             {static_cast<float>(radius_m * std::sin(a)), static_cast<float>(radius_m * (1 - std::cos(a))),
              static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 1.0f});
  }
  return s;
}

// GIVEN knots on arcs of known radius WHEN measured THEN the curvature is 1/radius and only
// arcs tighter than 2 m count as sharp; straight lines and knots at rest do not.
TEST(KnotCurvature, ArcsOfKnownRadius) {
  EXPECT_NEAR(menger_curvature_per_m({1, 0}, {0, 1}, {-1, 0}), 1.0, 1e-6);
  EXPECT_EQ(menger_curvature_per_m({0, 0}, {1, 0}, {2, 0}), 0.0);
  EXPECT_EQ(menger_curvature_per_m({0, 0}, {1, 0}, {0, 0}), 0.0);  // a straight reversal
  const std::vector<float> tight = arc_states(1.5, 0.15, 20), wide = arc_states(2.5, 0.15, 20);
  KnotCurvature k = sharp_knots(tight.data(), 20, kCarStateDim, 0.5);
  EXPECT_EQ(k.knots, 18u);
  EXPECT_EQ(k.sharp, 18u);
  k = sharp_knots(wide.data(), 20, kCarStateDim, 0.5);
  EXPECT_EQ(k.knots, 18u);
  EXPECT_EQ(k.sharp, 0u);
  std::vector<float> rest(5 * kCarStateDim, 0.0f);  // five states on one spot
  k = sharp_knots(rest.data(), 5, kCarStateDim, 0.5);
  EXPECT_EQ(k.knots, 0u);
  // A cusp (forward to (1, 0.1), then back): a reversal of travel, not a curvature.
  const float cusp[] = {0, 0, 1, 0, 1, 1, 0.1f, 1, 0, 0, 0.2f, 0, 1, 0, -1};
  k = sharp_knots(cusp, 3, kCarStateDim, 0.5);
  EXPECT_EQ(k.knots, 0u);
  EXPECT_EQ(k.cusps, 1u);
  // A 60 degree kink 0.2 m apart: sharp.
  const float kink[] = {0, 0, 1, 0, 1, 0.2f, 0, 1, 0, 1, 0.3f, 0.1732f, 1, 0, 1};
  k = sharp_knots(kink, 3, kCarStateDim, 0.5);
  EXPECT_EQ(k.knots, 1u);
  EXPECT_EQ(k.sharp, 1u);
}

// A graph-only plan's view: its states, and a route of the waypoints' states at their times
// (route cost in plan env steps, dilation 1). route_storage keeps the route's floats.
planners::Plan plan_view(const std::vector<float>& states, const std::vector<planners::Waypoint>& waypoints,
                         std::vector<float>* route_storage) {
  route_storage->clear();
  for (const planners::Waypoint& w : waypoints)
    route_storage->insert(route_storage->end(), w.state, w.state + kCarStateDim);
  for (const planners::Waypoint& w : waypoints) route_storage->push_back(w.time_env_steps);
  const size_t n = waypoints.size();
  planners::Plan p;
  p.route_states = Span<const float>(route_storage->data(), n * kCarStateDim);
  p.route_cost_tdr = Span<const float>(route_storage->data() + n * kCarStateDim, n);
  p.stats.dilation = 1.0f;
  p.outcome = planners::PlanOutcome::kExact;
  p.source = planners::PlanSource::kRouteInterpolation;
  p.state_dim = kCarStateDim;
  p.steps = static_cast<uint32_t>(states.size() / kCarStateDim);
  p.states = Span<const float>(states.data(), states.size());
  p.waypoints = Span<const planners::Waypoint>(waypoints.data(), waypoints.size());
  p.stats.execution_scale = 1.0f;
  return p;
}

planners::Waypoint waypoint(float x, float y, float heading, float t) {
  planners::Waypoint w{};
  w.state[0] = x;
  w.state[1] = y;
  w.state[2] = std::cos(heading);
  w.state[3] = std::sin(heading);
  w.time_env_steps = t;
  return w;
}

// GIVEN a graph-only plan whose route states face backwards (v < 0 interpolated) WHEN shaped
// as `graph` THEN the heading is the direction of travel and the speed forward; as `graph-rs`
// THEN it ends at the last route state at rest with no knot tighter than the turning radius.
TEST(CarPlanShape, GraphHeadingAndReedsShepp) {
  const std::vector<planners::Waypoint> wps = {waypoint(0, 0, 0, 0), waypoint(3, 0, 0, 15),
                                               waypoint(6, 2, 0.6f, 30)};
  std::vector<float> linear;
  for (int i = 0; i <= 30; ++i) {
    const float u = i <= 15 ? i / 15.0f : (i - 15) / 15.0f;
    const float x = i <= 15 ? 3 * u : 3 + 3 * u, y = i <= 15 ? 0 : 2 * u;
    linear.insert(linear.end(), {x, y, -1.0f, 0.0f, -0.5f});  // what the route states might carry
  }
  std::vector<float> route;
  const planners::Plan in = plan_view(linear, wps, &route);
  ShapedCarPlan graph;
  ASSERT_TRUE(shape_car_plan(in, CarPlanShape::kGraphHeading, &graph));
  ASSERT_EQ(graph.plan.steps, 31u);
  EXPECT_NEAR(graph.plan.state(3)[2], 1.0f, 1e-6);  // heading +x on the first leg
  EXPECT_NEAR(graph.plan.state(20)[2], 3 / std::hypot(3.0f, 2.0f), 1e-5);
  EXPECT_NEAR(graph.plan.state(3)[4], 0.2f / 0.1f, 1e-4);  // 0.2 m per step, forward
  EXPECT_NEAR(graph.plan.times_s[30], 3.0f, 1e-6);

  ShapedCarPlan rs;
  ASSERT_TRUE(shape_car_plan(in, CarPlanShape::kReedsShepp, &rs));
  ASSERT_EQ(rs.plan.steps, 31u);
  const float* last = rs.plan.state(30);
  EXPECT_NEAR(last[0], 6.0f, 1e-5);
  EXPECT_NEAR(last[1], 2.0f, 1e-5);
  EXPECT_EQ(last[4], 0.0f);
  // The plan starts facing -x (the car's state), so the first leg has cusps: those knots are
  // reversals, not counted. Arcs of exactly 2 m measure at the threshold, never far above.
  const KnotCurvature k = sharp_knots(rs.plan.states.data(), rs.plan.steps, kCarStateDim, kSharpCurvature_per_m);
  EXPECT_GT(k.knots, 20u);
  EXPECT_EQ(k.sharp, 0u);
  // No route: graph-rs cannot be made.
  std::vector<float> no_route;
  EXPECT_FALSE(shape_car_plan(plan_view(linear, {}, &no_route), CarPlanShape::kReedsShepp, &rs));
}

// GIVEN a graph-rs plan along the medium maze's free bottom corridor WHEN the shared follower
// drives the car world with car_command THEN it reaches the goal with no wall contact and the
// follower allocates nothing.
TEST(CarClosedLoop, FollowsAReedsSheppPlanToTheGoal) {
  const sim::MazeLayout& medium = sim::MazeLayout::get(sim::MazeKind::kMedium);
  const std::vector<planners::Waypoint> wps = {waypoint(0, 0, 0.3f, 0), waypoint(2, 0.3f, 0, 20),
                                               waypoint(4.5f, 0, 0, 40)};
  std::vector<float> dummy(41 * kCarStateDim, 0.0f);
  for (int d = 0; d < 5; ++d) dummy[d] = d == 2 ? std::cos(0.3f) : d == 3 ? std::sin(0.3f) : 0.0f;
  ShapedCarPlan rs;
  std::vector<float> route;
  ASSERT_TRUE(shape_car_plan(plan_view(dummy, wps, &route), CarPlanShape::kReedsShepp, &rs));
  sim::CarWorld world(medium);
  ASSERT_EQ(world.set_state(0, {0.0f, 0.0f, 0.3f, 0.0f}), Status::kOk);
  planners::FollowerParams params;
  params.distance_dims = 2;
  planners::PlanFollower follower(params);
  const float goal[kCarStateDim] = {4.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  follower.begin_mission(goal, kCarStateDim);
  follower.follow(rs.plan, 0);
  bool reached = false;
  uint64_t allocations = 0;
  for (int k = 0; k < 200 && !reached; ++k) {
    float s[kCarStateDim];
    sim::car_plan_state(world.state(0), s);
    planners::CarCommand cmd;
    {
      test::AllocCounter counter;
      (void)follower.check(s, uint64_t(k) * 100000u);
      cmd = follower.car_command(s, uint64_t(k) * 100000u);
      allocations += counter.allocations();
    }
    ASSERT_EQ(world.step(cmd.control), Status::kOk);
    reached = sim::is_success({world.state(0).x_m, world.state(0).y_m}, {4.0f, 0.0f});
  }
  EXPECT_TRUE(reached);
  EXPECT_EQ(world.contact_steps(0), 0u);
  EXPECT_EQ(allocations, 0u);
}

// GIVEN a plan with one state inside the medium maze's border wall and two steps longer than
// 2 m/s x 0.1 s WHEN its feasibility is measured THEN it counts exactly those; a step of exactly
// the top speed is not too fast.
TEST(CarPlanFeasibility, CountsStatesInWallsAndStepsFasterThanTheCar) {
  const sim::MazeLayout& medium = sim::MazeLayout::get(sim::MazeKind::kMedium);
  const std::vector<float> states = {0, 0, 1,    0, 0, 0.2f, 0, 1,     0, 2, 0.6f, 0, 1,
                                     0, 2, 0.7f, 0, 1, 0,    1, -4.0f, 0, 1, 0,    0};
  std::vector<float> route;
  const planners::Plan plan = plan_view(states, {}, &route);
  ASSERT_LE(medium.distance_to_walls_m({-4.0f, 0.0f}), 0.0f);  // inside the border wall
  const PlanFeasibility f = plan_feasibility(medium, plan, 2.0f);
  EXPECT_EQ(f.states, 5u);
  EXPECT_EQ(f.in_wall, 1u);
  EXPECT_EQ(f.too_fast, 2u);  // 0.4 m and 4.7 m; 0.2 m is the top speed itself
}

// GIVEN a car episode WHEN written as JSON THEN it parses and carries the car's keys; a
// point's episode has none of them.
TEST(CarEpisodeJson, CarKeys) {
  sim::Problem problem;
  problem.start = {0, 0};
  problem.goal = {4, 0};
  problem.has_start_heading = true;
  problem.start_heading_rad = 0.25f;
  EpisodeResult result;
  result.success = true;
  result.steps_to_goal = 30;
  result.contact_steps = 2;
  result.reversing_steps = 7;
  result.plan_knots = 40;
  result.sharp_plan_knots = 3;
  result.plan_states = 41;
  result.plan_states_in_wall = 4;
  result.plan_steps_too_fast = 5;
  const nlohmann::json j = episode_json(1, problem, result);
  EXPECT_EQ(j.at("steps").get<int>(), 30);
  EXPECT_NEAR(j.at("start_heading_rad").get<double>(), 0.25, 1e-4);
  EXPECT_EQ(j.at("contact_steps").get<int>(), 2);
  EXPECT_EQ(j.at("reversing_steps").get<int>(), 7);
  EXPECT_EQ(j.at("plan_knots").get<int>(), 40);
  EXPECT_EQ(j.at("sharp_plan_knots").get<int>(), 3);
  EXPECT_EQ(j.at("plan_states").get<int>(), 41);
  EXPECT_EQ(j.at("plan_states_in_wall").get<int>(), 4);
  EXPECT_EQ(j.at("plan_steps_too_fast").get<int>(), 5);
  problem.has_start_heading = false;
  const nlohmann::json point = episode_json(1, problem, result);
  EXPECT_FALSE(point.contains("contact_steps"));
}

// GIVEN starts whose body overlaps a wall or that lack a heading WHEN checked THEN refused with why.
TEST(CarProblem, BodyMustFitAtTheStart) {
  const sim::MazeLayout& medium = sim::MazeLayout::get(sim::MazeKind::kMedium);
  sim::Problem p;
  p.start = {0, 0};
  p.goal = {4, 0};
  EXPECT_NE(car_problem_error(medium, p), "");  // no heading
  p.has_start_heading = true;
  EXPECT_EQ(car_problem_error(medium, p), "");
  ASSERT_FALSE(medium.is_free({1, 0}));  // the border wall west of the corridor, x < -2
  p.start = {-1.5f, 0.0f};               // facing -x: the nose 1.1 m ahead reaches x = -2.6, in the wall
  p.start_heading_rad = static_cast<float>(kPi);
  EXPECT_NE(car_problem_error(medium, p).find("overlaps a wall"), std::string::npos);
}

}  // namespace
}  // namespace xd::eval
