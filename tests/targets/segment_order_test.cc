// Batched segments on a shipped pack: all K segments in one network call per DDIM step give
// the very plans of K calls of 2N rows (the default order conditions every segment on its
// neighbours' x_t from before the step, so the segments are independent within a step).
#include <gtest/gtest.h>

#include "alloc_counter.h"
#include "shipped_planner.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

uint64_t hash_of(const Plan& plan) { return fnv1a64(plan.states.data(), plan.states.size_bytes()); }

TEST(BatchedSegments, OneCallPerStepAndBitIdenticalPlans) {
  PlannerConfig config;
  config.max_candidates = 1;
  test::ShippedPlanner unbatched, batched;
  ASSERT_EQ(unbatched.open("pointmaze-giant-stitch.xdp", config), Status::kOk);
  config.batch_segments = true;
  ASSERT_EQ(batched.open("pointmaze-giant-stitch.xdp", config), Status::kOk);
  PlanRequest r = batched.request(0.0f, 0.0f, 52.0f, 36.0f);  // OGBench giant task 1: (1, 1) -> (10, 14)
  r.seed = 3;
  Plan a, b;
  ASSERT_EQ(unbatched.planner.plan(r, Budget{}, &a), Status::kOk);
  const uint64_t unbatched_hash = hash_of(a);
  uint64_t allocations = 0;
  {
    test::AllocCounter counter;
    ASSERT_EQ(batched.planner.plan(r, Budget{}, &b), Status::kOk);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(a.outcome, PlanOutcome::kExact);
  EXPECT_EQ(b.outcome, PlanOutcome::kExact);
  EXPECT_GT(a.stats.segments, 1u);
  EXPECT_EQ(a.stats.network_calls, a.stats.segments * a.stats.ddim_steps_done);
  EXPECT_EQ(b.stats.network_calls, b.stats.ddim_steps_done);
  EXPECT_EQ(unbatched_hash, hash_of(b));  // the same plan, bit for bit
  EXPECT_LE(batched.arena->high_water_bytes(), batched.arena_bytes);
}

// Without batch room (the onboard default) the planner takes K calls; CompDiffuser's true
// Gauss-Seidel order (prev_chunk_updated) is never batched, even with room.
TEST(BatchedSegments, FallsBackToKCallsWhenNotConfiguredOrWithUpdatedChunks) {
  for (const bool room : {false, true}) {
    PlannerConfig config;
    config.max_candidates = 1;
    config.batch_segments = room;
    test::ShippedPlanner p;
    ASSERT_EQ(p.open("pointmaze-medium-stitch.xdp", config), Status::kOk);
    PlanRequest r = p.request(0.0f, 0.0f, 20.0f, 20.0f);
    for (const bool updated : {false, true}) {
      r.prev_chunk_updated = updated;
      Plan plan;
      ASSERT_EQ(p.planner.plan(r, Budget{}, &plan), Status::kOk);
      EXPECT_EQ(plan.outcome, PlanOutcome::kExact);
      const uint32_t calls_per_step = room && !updated ? 1 : plan.stats.segments;
      EXPECT_EQ(plan.stats.network_calls, calls_per_step * plan.stats.ddim_steps_done) << room << updated;
    }
  }
}

}  // namespace
}  // namespace xd::planners
