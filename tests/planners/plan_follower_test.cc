// PlanFollower: the one tracking and replanning policy (daemon, eval, HIL), on hand-made plans.
#include "xd/planners/plan_follower.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "alloc_counter.h"

namespace xd::planners {
namespace {

constexpr uint64_t kStep_us = 100000;

// A straight plan along x: state i at (0.1 i, 0), steps states.
struct StraightPlan {
  explicit StraightPlan(uint32_t steps) : states(2 * steps) {
    for (uint32_t i = 0; i < steps; ++i) states[2 * i] = 0.1f * static_cast<float>(i);
    plan.steps = steps;
    plan.state_dim = 2;
    plan.states = Span<const float>(states.data(), states.size());
    plan.stats.route_cost_tdr = 10.0f;
    plan.outcome = PlanOutcome::kExact;
  }
  std::vector<float> states;
  Plan plan;
};

TEST(PlanFollower, TheSetpointIsTheStateDueNextWithThePlansVelocity) {
  StraightPlan p(50);
  const float goal[2] = {4.9f, 0.0f};
  PlanFollower f;
  f.begin_mission(goal, 2);
  EXPECT_EQ(f.check(goal, 0), FollowDecision::kNoPlan);
  f.follow(p.plan, 1000000);
  EXPECT_EQ(f.due_index(1000000), 1u);
  EXPECT_EQ(f.due_index(1000000 + 3 * kStep_us + 99999), 4u);
  const FollowSetpoint sp = f.setpoint(1000000 + 3 * kStep_us);
  EXPECT_EQ(sp.index, 4u);
  EXPECT_FLOAT_EQ(sp.position[0], 0.4f);
  EXPECT_NEAR(sp.velocity_per_s[0], 1.0f, 1e-5);  // 0.1 m per 0.1 s
  EXPECT_EQ(f.due_index(1000000 + 1000 * kStep_us), 49u);  // held at the last state
  EXPECT_EQ(f.setpoint(1000000 + 1000 * kStep_us).velocity_per_s[0], 0.0f);
}

TEST(PlanFollower, ReplansOnDriftFromTheStateDueAndWhenThePlanIsLongOver) {
  StraightPlan p(20);
  const float goal[2] = {10.0f, 0.0f};  // beyond the plan's end
  FollowerParams params;
  params.replan_distance_m = 1.0f;
  params.exhausted_steps = 5;
  PlanFollower f(params);
  f.begin_mission(goal, 2);
  f.follow(p.plan, 0);
  const float on[2] = {0.5f, 0.9f};  // 0.9 m off state 5
  EXPECT_EQ(f.check(on, 5 * kStep_us), FollowDecision::kFollow);
  const float off[2] = {0.5f, 1.1f};
  EXPECT_EQ(f.check(off, 5 * kStep_us), FollowDecision::kReplanDrift);
  EXPECT_NEAR(f.last_drift_m(), 1.1f, 1e-5);
  const float at_end[2] = {1.9f, 0.0f};
  EXPECT_EQ(f.check(at_end, (19 + 5) * kStep_us), FollowDecision::kFollow);
  EXPECT_EQ(f.check(at_end, (19 + 6) * kStep_us), FollowDecision::kReplanExhausted);
}

// A vehicle behind a plan timed faster than it flies, but on its path: the plan's clock is
// re-timed to the latest state within resync_distance_m, no replan; a vehicle stuck there gets
// no second re-time at the same spot.
TEST(PlanFollower, AVehicleBehindOnThePathIsReTimedNotReplanned) {
  StraightPlan p(50);
  const float goal[2] = {10.0f, 0.0f};
  PlanFollower f;  // defaults: replan beyond 1 m, re-time within 0.5 m
  f.begin_mission(goal, 2);
  f.follow(p.plan, 0);
  const float behind[2] = {0.8f, 0.1f};  // state 20 (x = 2.0) is due: 1.2 m behind
  EXPECT_EQ(f.check(behind, 20 * kStep_us), FollowDecision::kFollow);
  EXPECT_EQ(f.resyncs(), 1u);
  EXPECT_EQ(f.due_index(20 * kStep_us), 13u);  // state 12 (x = 1.2, 0.41 m away) due now
  EXPECT_LT(f.last_drift_m(), 0.5f);
  // Still there 12 steps later: state 24 due, 1.6 m away, nothing past state 12 within 0.5 m.
  EXPECT_EQ(f.check(behind, 32 * kStep_us), FollowDecision::kReplanDrift);
  EXPECT_EQ(f.resyncs(), 1u);
  // Off the path (1 m to the side of it): a replan, not a re-time.
  PlanFollower g;
  g.begin_mission(goal, 2);
  g.follow(p.plan, 0);
  const float aside[2] = {0.8f, 1.0f};
  EXPECT_EQ(g.check(aside, 20 * kStep_us), FollowDecision::kReplanDrift);
  EXPECT_EQ(g.resyncs(), 0u);
  // Disabled: the old policy.
  FollowerParams params;
  params.resync_distance_m = 0.0f;
  PlanFollower h(params);
  h.begin_mission(goal, 2);
  h.follow(p.plan, 0);
  EXPECT_EQ(h.check(behind, 20 * kStep_us), FollowDecision::kReplanDrift);
}

TEST(PlanFollower, ReachedWithinTheToleranceAndGivesUpAfterMaxReplans) {
  StraightPlan p(20);
  const float goal[2] = {1.9f, 0.0f};
  FollowerParams params;
  params.max_replans = 2;
  PlanFollower f(params);
  f.begin_mission(goal, 2);
  f.follow(p.plan, 0);
  const float near_goal[2] = {1.0f, 0.0f};  // 0.9 m from the goal
  EXPECT_EQ(f.check(near_goal, 0), FollowDecision::kReached);
  const float off[2] = {0.0f, -2.0f};
  EXPECT_EQ(f.check(off, 0), FollowDecision::kReplanDrift);
  f.count_replan();
  f.count_replan();
  EXPECT_EQ(f.check(off, 0), FollowDecision::kGiveUp);
  f.begin_mission(goal, 2);  // a new mission starts the count again
  f.follow(p.plan, 0);
  EXPECT_EQ(f.check(off, 0), FollowDecision::kReplanDrift);
}

// Replans keep the mission's first pace: env steps per TDR unit of route.
TEST(PlanFollower, TheNextRequestKeepsTheFirstPlansPace) {
  StraightPlan first(51);  // 50 steps over 10 TDR units: 5 steps per unit
  StraightPlan second(11);
  second.plan.stats.route_cost_tdr = 1.0f;
  const float goal[2] = {9.0f, 1.0f};
  PlanFollower f;
  f.begin_mission(goal, 2);
  PlanRequest r;
  r.horizon = HorizonMode::kFixedSegments;
  const float here[2] = {0.5f, 0.25f};
  f.next_request(here, &r);
  EXPECT_EQ(r.horizon, HorizonMode::kFixedSegments);  // no plan yet: the request's own horizon
  EXPECT_EQ(r.start[1], 0.25f);
  EXPECT_EQ(r.goal[0], 9.0f);
  StraightPlan cut(51);
  cut.plan.cut_short = true;  // a cut-short (or approximate) plan sets no pace
  cut.plan.stats.route_cost_tdr = 1.0f;
  f.follow(cut.plan, 0);
  f.next_request(here, &r);
  EXPECT_EQ(r.horizon, HorizonMode::kFixedSegments);
  f.follow(first.plan, 0);
  f.follow(second.plan, 0);  // a replan does not change the pace
  f.next_request(here, &r);
  EXPECT_EQ(r.horizon, HorizonMode::kAdaptive);
  EXPECT_FLOAT_EQ(r.steps_per_tdr_unit, 5.0f);
}

// A vehicle that cannot get away from the plan's start is stuck, not drifting: the next request
// asks the planner to block the route edge it is stuck on. Route feedback over a mission.
TEST(PlanFollower, AVehicleThatCannotLeaveThePlansStartIsStuckAndTheRequestSaysSo) {
  StraightPlan p(40);
  const float goal[2] = {3.9f, 0.0f};
  FollowerParams params;
  params.block_radius_m = 1.5f;
  PlanFollower f(params);
  f.begin_mission(goal, 2);
  PlanRequest r;
  const float start[2] = {0.0f, 0.0f};
  f.next_request(start, &r);
  EXPECT_EQ(r.feedback, RouteFeedback::kNewMission);  // the first plan forgets the last mission's blocks
  f.follow(p.plan, 0);
  f.next_request(start, &r);
  EXPECT_EQ(r.feedback, RouteFeedback::kNone);
  const float pressed[2] = {-0.35f, 0.3f};  // 0.46 m from state 0, 0.54 m from state 1: no re-time
  EXPECT_EQ(f.check(pressed, 15 * kStep_us), FollowDecision::kReplanStuck);
  f.next_request(pressed, &r);
  EXPECT_EQ(r.feedback, RouteFeedback::kBlockedAhead);
  EXPECT_FLOAT_EQ(r.block_radius, 1.5f);
  EXPECT_EQ(r.start[1], 0.3f);
  f.count_replan();
  f.follow(p.plan, 15 * kStep_us);  // the replan: feedback is spent
  f.next_request(pressed, &r);
  EXPECT_EQ(r.feedback, RouteFeedback::kNone);
  // Farther than stuck_distance_m from the start: an ordinary drift, no block.
  const float away[2] = {1.0f, 1.2f};
  EXPECT_EQ(f.check(away, 30 * kStep_us), FollowDecision::kReplanDrift);
  f.next_request(away, &r);
  EXPECT_EQ(r.feedback, RouteFeedback::kNone);
  // stuck_distance_m = 0 turns the detection off.
  params.stuck_distance_m = 0.0f;
  PlanFollower off(params);
  off.begin_mission(goal, 2);
  off.follow(p.plan, 0);
  EXPECT_EQ(off.check(pressed, 15 * kStep_us), FollowDecision::kReplanDrift);
  EXPECT_STREQ(follow_decision_name(FollowDecision::kReplanStuck), "stuck");
}

TEST(PlanFollower, FollowingAllocatesNothing) {
  StraightPlan p(100);
  const float goal[2] = {9.9f, 0.0f};
  PlanFollower f;
  test::AllocCounter counter;
  f.begin_mission(goal, 2);
  f.follow(p.plan, 0);
  float s[2] = {0.0f, 0.0f};
  for (uint64_t t = 0; t < 200 * kStep_us; t += kStep_us) {
    (void)f.check(s, t);
    s[0] = f.setpoint(t).position[0];
  }
  EXPECT_EQ(counter.allocations(), 0u);
}

// A car plan along x: `forward` states driving +x at 1 m/s from x = 0, then `reverse` states
// backing up at 0.5 m/s (the heading stays +x), as the car state layout (car_model.h).
struct CarLinePlan {
  CarLinePlan(uint32_t forward, uint32_t reverse) {
    float x = 0.0f;
    for (uint32_t i = 0; i < forward + reverse; ++i) {
      const float v = i == 0 ? 0.0f : (i < forward ? 1.0f : -0.5f);
      x += 0.1f * v;
      const float s[kCarStateDim] = {x, 0.0f, 1.0f, 0.0f, v};
      states.insert(states.end(), s, s + kCarStateDim);
    }
    plan.steps = forward + reverse;
    plan.state_dim = kCarStateDim;
    plan.states = Span<const float>(states.data(), states.size());
    plan.outcome = PlanOutcome::kExact;
  }
  std::vector<float> states;
  Plan plan;
};

TEST(PlanFollower, ACarsDistancesArePositionsAndItsGoalHasAnyHeading) {
  CarLinePlan p(30, 0);
  FollowerParams params;
  params.distance_dims = 2;
  PlanFollower f(params);
  const float goal[kCarStateDim] = {2.9f, 0.0f, 1.0f, 0.0f, 0.0f};
  f.begin_mission(goal, kCarStateDim);
  f.follow(p.plan, 0);
  const float facing_back[kCarStateDim] = {2.5f, 0.3f, -1.0f, 0.0f, 1.5f};  // heading and speed differ
  EXPECT_EQ(f.check(facing_back, 29 * kStep_us), FollowDecision::kReached);
  // With every dim counted, the heading (2 apart) and speed would put it 2.6 m off.
  PlanFollower all;
  all.begin_mission(goal, kCarStateDim);
  all.follow(p.plan, 0);
  EXPECT_NE(all.check(facing_back, 29 * kStep_us), FollowDecision::kReached);
}

TEST(PlanFollower, TheCarCommandBrakesWithoutAPlanAndFollowsTheGear) {
  FollowerParams params;
  params.distance_dims = 2;
  PlanFollower f(params);
  const float goal[kCarStateDim] = {5.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  f.begin_mission(goal, kCarStateDim);
  const float rolling[kCarStateDim] = {0.0f, 0.0f, 1.0f, 0.0f, 1.0f};
  const CarCommand stop = f.car_command(rolling, 0);
  EXPECT_LT(stop.control.accel_mps2, 0.0f);
  EXPECT_EQ(stop.control.steer_rad, 0.0f);

  CarLinePlan p(20, 20);  // forward to x = 1.9, then back to 0.9
  f.follow(p.plan, 0);
  const float at_rest[kCarStateDim] = {0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  const CarCommand go = f.car_command(at_rest, kStep_us);
  EXPECT_EQ(go.gear, 1);
  EXPECT_GT(go.control.accel_mps2, 0.0f);
  EXPECT_NEAR(go.control.steer_rad, 0.0f, 1e-6);
  // Left of the line: steer right (negative) toward it.
  const float left[kCarStateDim] = {0.5f, 0.4f, 1.0f, 0.0f, 1.0f};
  EXPECT_LT(f.car_command(left, 5 * kStep_us).control.steer_rad, 0.0f);

  // Time says reverse (state 25), but the car is still 1 m short of the cusp: it finishes the
  // forward segment first.
  const float short_of_cusp[kCarStateDim] = {0.9f, 0.0f, 1.0f, 0.0f, 0.5f};
  const CarCommand before = f.car_command(short_of_cusp, 25 * kStep_us);
  EXPECT_EQ(before.gear, 1);
  EXPECT_EQ(before.reference_index, 18u);  // state 19 (x = 1.9) steps back: the cusp
  EXPECT_GT(before.target_speed_mps, 0.0f);
  // At the cusp it enters the reverse segment...
  const float at_cusp[kCarStateDim] = {1.85f, 0.0f, 1.0f, 0.0f, 0.0f};
  const CarCommand back = f.car_command(at_cusp, 26 * kStep_us);
  EXPECT_EQ(back.gear, -1);
  EXPECT_LT(back.target_speed_mps, 0.0f);
  // ...and stays in it while backing away, though the cusp then lies ahead of the car again.
  const float backing[kCarStateDim] = {1.3f, 0.0f, 1.0f, 0.0f, -0.5f};
  EXPECT_EQ(f.car_command(backing, 30 * kStep_us).gear, -1);
  // A new plan starts over at its first segment.
  f.follow(p.plan, 0);
  EXPECT_EQ(f.car_command(short_of_cusp, 25 * kStep_us).gear, 1);
}

// A learned plan's v channel need not agree with its positions: the gear and the speed come
// from the motion along the heading.
TEST(PlanFollower, TheCarsGearAndSpeedComeFromThePlansMotionNotItsVChannel) {
  CarLinePlan p(40, 0);  // forward at 1 m/s...
  for (uint32_t i = 0; i < p.plan.steps; ++i)
    p.states[i * kCarStateDim + kCarSpeed] = -0.8f;  // ...labelled reverse
  FollowerParams params;
  params.distance_dims = 2;
  PlanFollower f(params);
  const float goal[kCarStateDim] = {3.9f, 0.0f, 1.0f, 0.0f, 0.0f};
  f.begin_mission(goal, kCarStateDim);
  f.follow(p.plan, 0);
  const float on_plan[kCarStateDim] = {1.0f, 0.0f, 1.0f, 0.0f, 1.0f};
  const CarCommand c = f.car_command(on_plan, 10 * kStep_us);
  EXPECT_EQ(c.gear, 1);
  EXPECT_NEAR(c.target_speed_mps, 1.0f, 1e-3f);  // the plan's 0.1 m per state, no lag
  EXPECT_NEAR(plan_motion_m(p.plan, 10), 0.1f, 1e-6f);
  EXPECT_NEAR(plan_motion_m(p.plan, 39), 0.1f, 1e-6f);  // the last state: the step into it

  // The same line driven backwards (heading +x, x falling) but labelled forward: reverse.
  std::vector<float> back(p.states.rbegin(), p.states.rend());
  for (uint32_t i = 0; i < p.plan.steps; ++i) {
    float* s = &back[i * kCarStateDim];
    const float x = p.states[(p.plan.steps - 1 - i) * kCarStateDim];
    s[kCarX] = x, s[kCarY] = 0.0f, s[kCarCos] = 1.0f, s[kCarSin] = 0.0f, s[kCarSpeed] = 0.7f;
  }
  Plan reverse_plan = p.plan;
  reverse_plan.states = Span<const float>(back.data(), back.size());
  EXPECT_EQ(plan_gear(reverse_plan, 5, 30), -1);
  f.follow(reverse_plan, 0);
  const float on_reverse[kCarStateDim] = {3.4f, 0.0f, 1.0f, 0.0f, -1.0f};
  const CarCommand r = f.car_command(on_reverse, 5 * kStep_us);
  EXPECT_EQ(r.gear, -1);
  EXPECT_LT(r.target_speed_mps, 0.0f);
  // A plan at rest throughout sets off forward, and a single state has no motion.
  for (uint32_t i = 0; i < p.plan.steps; ++i) back[i * kCarStateDim + kCarX] = 2.0f;
  EXPECT_EQ(plan_gear(reverse_plan, 5, 30), 1);
  EXPECT_FLOAT_EQ(plan_motion_m(reverse_plan, 5), 0.0f);
  Plan one = p.plan;
  one.steps = 1;
  EXPECT_FLOAT_EQ(plan_motion_m(one, 0), 0.0f);
}

TEST(PlanFollower, TheCarCommandAllocatesNothingAndKeepsToTheModel) {
  CarLinePlan p(50, 10);
  FollowerParams params;
  params.distance_dims = 2;
  PlanFollower f(params);
  const float goal[kCarStateDim] = {4.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  f.begin_mission(goal, kCarStateDim);
  f.follow(p.plan, 0);
  test::AllocCounter counter;
  for (uint32_t k = 0; k < 80; ++k) {
    const float far_off[kCarStateDim] = {0.1f * k, 3.0f - 0.07f * k, 0.0f, 1.0f, 2.0f};
    const CarCommand c = f.car_command(far_off, k * kStep_us);
    EXPECT_LE(std::fabs(c.control.steer_rad), params.car.model.max_steer_rad);
    EXPECT_LE(std::fabs(c.control.accel_mps2), params.car.model.max_accel_mps2);
    EXPECT_LE(c.target_speed_mps, params.car.model.max_speed_mps);
    EXPECT_GE(c.target_speed_mps, params.car.model.min_speed_mps);
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_TRUE(check_car_tracker_params(params.car));
  CarTrackerParams bad;
  bad.model.min_speed_mps = 0.5f;
  EXPECT_FALSE(check_car_tracker_params(bad));
  bad = CarTrackerParams();
  bad.lookahead_min_m = NAN;
  EXPECT_FALSE(check_car_tracker_params(bad));
  bad = CarTrackerParams();
  bad.plan_step_s = 0.0f;
  EXPECT_FALSE(check_car_tracker_params(bad));
}

}  // namespace
}  // namespace xd::planners
