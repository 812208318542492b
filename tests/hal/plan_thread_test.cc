// ThreadPlanWorker: xdiffuserd's planner thread. No wall-clock assertions: the tests wait for
// results with a generous cap and check what came back, and that submit/collect allocate nothing.
#include "plan_thread.h"

#include <gtest/gtest.h>

#include <memory>
#include <thread>
#include <vector>

#include "alloc_counter.h"
#include "synthetic_pack.h"
#include "xd/hal/posix_clock.h"

namespace xd::targets {
namespace {

struct Fixture {
  Fixture() {
    EXPECT_EQ(test::build_open_square_pack(&pack), "");
    size_t bytes = 0;
    EXPECT_EQ(planners::Planner::arena_bytes(ByteSpan(pack.data(), pack.size()), planners::PlannerConfig(), &bytes),
              Status::kOk);
    memory.resize(bytes / 8 + 1);
    arena = std::make_unique<Arena>(memory.data(), memory.size() * 8);
    EXPECT_EQ(planner.configure(ByteSpan(pack.data(), pack.size()), *arena, planners::PlannerConfig(), &clock),
              Status::kOk);
  }
  static planners::PlanRequest request() {
    planners::PlanRequest r;
    r.method = planners::Method::kXDiffuser;
    r.start[0] = r.start[1] = 1.0f;
    r.goal[0] = 9.0f;
    r.goal[1] = 8.0f;
    r.link_k = 12;
    return r;
  }
  // Polls until the result is back (at most ~10 s, far beyond a plan of this pack).
  static bool wait(PlanWorker& w, PlanResult* out) {
    for (int i = 0; i < 10000; ++i) {
      if (w.collect(out)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  hal::PosixClock clock;
  std::vector<uint8_t> pack;
  std::vector<uint64_t> memory;
  std::unique_ptr<Arena> arena;
  planners::Planner planner;
};

TEST(ThreadPlanWorker, PlansOnItsThreadWithTheSameBitsAsInline) {
  Fixture f;
  InlinePlanWorker inline_worker(&f.planner, &f.clock);
  PlanResult expected;
  ASSERT_TRUE(inline_worker.submit(Fixture::request(), 10000000));
  ASSERT_TRUE(inline_worker.collect(&expected));
  ASSERT_EQ(expected.status, Status::kOk);
  const std::vector<float> expected_states(expected.plan.states.begin(), expected.plan.states.end());

  ThreadPlanWorker worker;
  ASSERT_EQ(worker.start(&f.planner, &f.clock), Status::kOk);
  PlanResult result;
  // One round first: the thread's own start-up (not real-time, and under ASan timing dependent)
  // is over before the heap is counted.
  ASSERT_TRUE(worker.submit(Fixture::request(), 10000000));
  ASSERT_TRUE(Fixture::wait(worker, &result));
  uint64_t heap = 0;
  {
    test::AllocCounter counter;
    ASSERT_TRUE(worker.submit(Fixture::request(), 10000000));
    EXPECT_FALSE(worker.submit(Fixture::request(), 10000000));  // one at a time
    EXPECT_TRUE(worker.busy());
    ASSERT_TRUE(Fixture::wait(worker, &result));
    heap = counter.allocations();
  }
  EXPECT_EQ(heap, 0u);
  EXPECT_FALSE(worker.busy());
  ASSERT_EQ(result.status, Status::kOk);
  EXPECT_FALSE(result.plan.cut_short);
  EXPECT_EQ(std::vector<float>(result.plan.states.begin(), result.plan.states.end()), expected_states);
  worker.stop();
  EXPECT_FALSE(worker.submit(Fixture::request(), 1000));
}

TEST(ThreadPlanWorker, ACancelledPlanComesBackCutShort) {
  Fixture f;
  ThreadPlanWorker worker;
  ASSERT_EQ(worker.start(&f.planner, &f.clock), Status::kOk);
  worker.cancel();  // before submit: submit clears it
  ASSERT_TRUE(worker.submit(Fixture::request(), 10000000));
  PlanResult result;
  ASSERT_TRUE(Fixture::wait(worker, &result));
  EXPECT_FALSE(result.plan.cut_short);
  // A deadline of 0: the planner stops at its first check, whatever the thread's timing.
  ASSERT_TRUE(worker.submit(Fixture::request(), 0));
  ASSERT_TRUE(Fixture::wait(worker, &result));
  EXPECT_TRUE(result.plan.cut_short);
  EXPECT_EQ(result.plan.outcome, planners::PlanOutcome::kTimeout);
  EXPECT_EQ(result.plan.stats.network_calls, 0u);
}

}  // namespace
}  // namespace xd::targets
