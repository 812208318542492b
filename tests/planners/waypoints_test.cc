#include "xd/planners/waypoints.h"

#include <gtest/gtest.h>

#include <cmath>

namespace xd::planners {
namespace {

// An L-shaped route (0,0) -> (10,0) -> (10,10) with cost = length.
const float kStates[] = {0, 0, 10, 0, 10, 10};
const float kCosts[] = {0, 10, 20};

TEST(Waypoints, SampleTheRouteEveryIntervalAndEndAtTheGoal) {
  FixedVector<Waypoint, 16> out;
  WaypointParams p;
  p.interval_tdr = 6.0f;
  p.segments = 3;
  WaypointPlan plan;
  ASSERT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &out, &plan), Status::kOk);
  ASSERT_EQ(out.size(), 5u);  // t = 0, 6, 12, 18, 20
  EXPECT_FLOAT_EQ(out[1].state[0], 6.0f);
  EXPECT_FLOAT_EQ(out[1].state[1], 0.0f);
  EXPECT_FLOAT_EQ(out[2].state[0], 10.0f);
  EXPECT_FLOAT_EQ(out[2].state[1], 2.0f);
  EXPECT_FLOAT_EQ(out[4].state[1], 10.0f);
  EXPECT_FLOAT_EQ(out[4].time_tdr, 20.0f);
  // Fixed K = 3: the goal is due at the last knot of segment 3: 2 * 104 + 156 = 364 env steps.
  EXPECT_EQ(plan.segments, 3u);
  EXPECT_FLOAT_EQ(out[4].time_env_steps, 364.0f);
  EXPECT_FLOAT_EQ(out[2].time_env_steps, 12.0f * 364.0f / 20.0f);
}

TEST(Waypoints, AdaptiveHorizonPicksTheFewestSegmentsThatCover) {
  FixedVector<Waypoint, 16> out;
  WaypointParams p;
  p.mode = HorizonMode::kAdaptive;
  p.steps_per_tdr_unit = 15.0f;  // 20 units -> 300 env steps -> K = 3 (260 < 300 <= 364)
  WaypointPlan plan;
  ASSERT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &out, &plan), Status::kOk);
  EXPECT_EQ(plan.segments, 3u);
  // The waypoints fill the 3 segments (the denoiser's own pace) and the plan is executed faster
  // so that the goal is reached after the 300 steps the TDR asks for.
  EXPECT_FLOAT_EQ(plan.horizon_env_steps, 364.0f);
  ASSERT_EQ(out.size(), 3u);  // t = 0, 12, 20 (interval 12)
  EXPECT_FLOAT_EQ(out[2].time_env_steps, 364.0f);
  EXPECT_FLOAT_EQ(plan.execution_scale, 300.0f / 364.0f);
  EXPECT_FLOAT_EQ(plan.horizon_env_steps * plan.execution_scale, 300.0f);
  p.steps_per_tdr_unit = 1000.0f;  // beyond max_segments: squeezed into the cap, never slowed
  p.max_segments = 4;
  ASSERT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &out, &plan), Status::kOk);
  EXPECT_EQ(plan.segments, 4u);
  EXPECT_FLOAT_EQ(plan.horizon_env_steps, horizon_env_steps(p, 4));
  EXPECT_FLOAT_EQ(plan.execution_scale, 1.0f);
  // Two paces: K from the denoiser's segment pace (20 units x 20 steps = 400 -> K = 4, 468), the
  // execution at the direct pace (20 units x 15 steps = 300 env steps).
  p.max_segments = 16;
  p.steps_per_tdr_unit = 15.0f;
  p.segment_steps_per_tdr_unit = 20.0f;
  ASSERT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &out, &plan), Status::kOk);
  EXPECT_EQ(plan.segments, 4u);
  EXPECT_FLOAT_EQ(plan.horizon_env_steps, 468.0f);
  EXPECT_FLOAT_EQ(plan.horizon_env_steps * plan.execution_scale, 300.0f);
  p.mode = HorizonMode::kFixedSegments;  // the paper's dilation executes at the plan's own pace
  ASSERT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &out, &plan), Status::kOk);
  EXPECT_FLOAT_EQ(plan.execution_scale, 1.0f);
}

TEST(Waypoints, RejectsBadInputAndOverflow) {
  FixedVector<Waypoint, 2> small;
  WaypointParams p;
  WaypointPlan plan;
  EXPECT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &small, &plan),
            Status::kCapacityExceeded);
  EXPECT_EQ(small.size(), 0u);
  FixedVector<Waypoint, 16> out;
  const float bad_costs[] = {0, 10, 5};
  EXPECT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(bad_costs), 2, p, &out, &plan),
            Status::kInvalidArgument);
  const float nan_costs[] = {0, std::nanf(""), 20};
  EXPECT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(nan_costs), 2, p, &out, &plan),
            Status::kInvalidArgument);
  p.interval_tdr = 0;
  EXPECT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(kCosts), 2, p, &out, &plan),
            Status::kInvalidArgument);
  // Routes of huge or infinite cost (edge costs near the float maximum in a corrupt but sealed
  // pack, found by the pack fuzzer): refused before the waypoint count is cast to an integer
  // (2.3e31 intervals was undefined behaviour).
  p = WaypointParams();
  const float huge_costs[] = {0, 1.0e32f, 3.0e38f};
  const float infinite_costs[] = {0, 3.0e38f, INFINITY};
  for (const float* costs : {huge_costs, infinite_costs}) {
    EXPECT_EQ(make_waypoints(Span<const float>(kStates), Span<const float>(costs, 3), 2, p, &out, &plan),
              Status::kCapacityExceeded);
    EXPECT_EQ(out.size(), 0u);
  }
}

TEST(Waypoints, SingleStateRouteIsOneWaypoint) {
  FixedVector<Waypoint, 4> out;
  const float s[] = {3, 4};
  const float c[] = {0};
  WaypointPlan plan;
  ASSERT_EQ(make_waypoints(Span<const float>(s), Span<const float>(c), 2, WaypointParams{}, &out, &plan), Status::kOk);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].state[0], 3.0f);
}

}  // namespace
}  // namespace xd::planners
