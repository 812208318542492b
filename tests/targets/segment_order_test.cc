// Batched segments on a shipped pack: all K segments in one network call per DDIM step give
// the very plans of K calls of 2N rows (the default order conditions every segment on its
// neighbours' x_t from before the step, so the segments are independent within a step).
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

std::vector<uint8_t> read_pack(const std::string& name) {
  std::ifstream in(std::string(XD_PACK_DIR) + "/" + name, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

uint64_t hash_of(const Plan& plan) { return fnv1a64(plan.states.data(), plan.states.size_bytes()); }

TEST(BatchedSegments, OneCallPerStepAndBitIdenticalPlans) {
  const std::vector<uint8_t> bytes = read_pack("pointmaze-giant-stitch.xdp");
  PlannerConfig config;
  config.max_candidates = 1;
  config.batch_segments = true;
  size_t need = 0;
  ASSERT_EQ(Planner::arena_bytes(ByteSpan(bytes.data(), bytes.size()), config, &need), Status::kOk);
  std::vector<uint8_t> buf(need);
  Arena arena(buf.data(), buf.size());
  Planner planner, unbatched;
  ASSERT_EQ(planner.configure(ByteSpan(bytes.data(), bytes.size()), arena, config), Status::kOk);
  PlannerConfig plain = config;
  plain.batch_segments = false;
  size_t plain_need = 0;
  ASSERT_EQ(Planner::arena_bytes(ByteSpan(bytes.data(), bytes.size()), plain, &plain_need), Status::kOk);
  std::vector<uint8_t> plain_buf(plain_need);
  Arena plain_arena(plain_buf.data(), plain_buf.size());
  ASSERT_EQ(unbatched.configure(ByteSpan(bytes.data(), bytes.size()), plain_arena, plain), Status::kOk);
  PlanRequest r;
  r.start[0] = 0.0f;  // OGBench giant task 1: cell (1, 1) -> (10, 14)
  r.start[1] = 0.0f;
  r.goal[0] = 52.0f;
  r.goal[1] = 36.0f;
  r.seed = 3;
  r.link_k = planner.pack().meta().graph_k;
  Plan gs, batched;
  ASSERT_EQ(unbatched.plan(r, Budget{}, &gs), Status::kOk);
  const uint64_t gs_hash = hash_of(gs);
  const PlanStats gs_stats = gs.stats;
  uint64_t allocations = 0;
  {
    test::AllocCounter counter;
    ASSERT_EQ(planner.plan(r, Budget{}, &batched), Status::kOk);
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(gs.outcome, PlanOutcome::kExact);
  EXPECT_EQ(batched.outcome, PlanOutcome::kExact);
  EXPECT_EQ(gs_stats.network_calls, gs_stats.segments * gs_stats.ddim_steps_done);
  EXPECT_EQ(batched.stats.network_calls, batched.stats.ddim_steps_done);
  EXPECT_GT(gs_stats.segments, 1u);
  EXPECT_EQ(gs_hash, hash_of(batched));  // the same plan, bit for bit
  EXPECT_LE(arena.high_water_bytes(), need);
}

// Without batch room (the onboard default) the planner takes K calls; CompDiffuser's true
// Gauss-Seidel order (prev_chunk_updated) is never batched, even with room.
TEST(BatchedSegments, FallsBackToKCallsWhenNotConfiguredOrWithUpdatedChunks) {
  const std::vector<uint8_t> bytes = read_pack("pointmaze-medium-stitch.xdp");
  for (const bool room : {false, true}) {
    PlannerConfig config;
    config.max_candidates = 1;
    config.batch_segments = room;
    size_t need = 0;
    ASSERT_EQ(Planner::arena_bytes(ByteSpan(bytes.data(), bytes.size()), config, &need), Status::kOk);
    std::vector<uint8_t> buf(need);
    Arena arena(buf.data(), buf.size());
    Planner planner;
    ASSERT_EQ(planner.configure(ByteSpan(bytes.data(), bytes.size()), arena, config), Status::kOk);
    PlanRequest r;
    r.goal[0] = 20.0f;
    r.goal[1] = 20.0f;
    r.link_k = planner.pack().meta().graph_k;
    for (const bool updated : {false, true}) {
      r.prev_chunk_updated = updated;
      Plan plan;
      ASSERT_EQ(planner.plan(r, Budget{}, &plan), Status::kOk);
      EXPECT_EQ(plan.outcome, PlanOutcome::kExact);
      const uint32_t calls_per_step = room && !updated ? 1 : plan.stats.segments;
      EXPECT_EQ(plan.stats.network_calls, calls_per_step * plan.stats.ddim_steps_done) << room << updated;
    }
  }
}

}  // namespace
}  // namespace xd::planners
