// The C API (xd/c/xdiffuser.h) on the shipped medium pack: sizing and errors, no heap inside
// plan, determinism across buffers of any alignment, the cancel flag, and the C task table.
#include "xd/c/xdiffuser.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "alloc_counter.h"
#include "ogbench_tasks.h"
#include "pack_rewrite.h"
#include "shipped_planner.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/tasks.h"

namespace {

class CApi : public ::testing::Test {
 protected:
  void SetUp() override {
    pack_ = xd::test::read_shipped_pack("pointmaze-medium-stitch.xdp");
    ASSERT_GT(pack_.size(), 1000u);
    xd_planner_config_default(&config_);
    config_.max_candidates = 1;
    ASSERT_EQ(xd_planner_arena_bytes(pack_.data(), pack_.size(), &config_, &bytes_), XD_STATUS_OK);
  }
  // A planner in `buffer` starting `offset` bytes in (any alignment must work).
  xd_planner* create(std::vector<uint8_t>& buffer, size_t offset) {
    buffer.assign(bytes_ + offset, 0xa5);
    xd_planner* p = nullptr;
    EXPECT_EQ(xd_planner_create(buffer.data() + offset, bytes_, pack_.data(), pack_.size(), &config_, nullptr,
                                nullptr, &p),
              XD_STATUS_OK);
    return p;
  }
  static xd_plan_request task_request(int task) {
    const xd_ogbench_task& t = xd_ogbench_tasks_for_env("pointmaze-medium-stitch")[task - 1];
    xd_plan_request r;
    xd_plan_request_default(&r);
    xd_ogbench_cell_center(t.init_i, t.init_j, &r.start[0], &r.start[1]);
    xd_ogbench_cell_center(t.goal_i, t.goal_j, &r.goal[0], &r.goal[1]);
    r.seed = static_cast<uint64_t>(task);
    return r;
  }

  std::vector<uint8_t> pack_;
  xd_planner_config config_;
  size_t bytes_ = 0;
};

TEST_F(CApi, StatusAndOutcomeNamesMirrorTheCppEnums) {
  EXPECT_STREQ(xd_status_name(XD_STATUS_ARENA_FULL), "kArenaFull");
  EXPECT_STREQ(xd_status_name(XD_STATUS_UNSUPPORTED), "kUnsupported");
  EXPECT_STREQ(xd_plan_outcome_name(XD_OUTCOME_INVALID_GOAL), "invalid_goal");
}

TEST_F(CApi, RefusesBadArgumentsSmallBuffersAndCorruptPacks) {
  size_t bytes = 0;
  EXPECT_EQ(xd_planner_arena_bytes(nullptr, 10, &config_, &bytes), XD_STATUS_INVALID_ARGUMENT);
  EXPECT_EQ(xd_planner_arena_bytes(pack_.data() + 1, pack_.size() - 1, &config_, &bytes),
            XD_STATUS_INVALID_ARGUMENT);  // misaligned
  EXPECT_EQ(xd_planner_arena_bytes(pack_.data(), pack_.size(), nullptr, &bytes), XD_STATUS_INVALID_ARGUMENT);
  std::vector<uint8_t> buffer(bytes_ / 2);
  xd_planner* p = nullptr;
  EXPECT_EQ(xd_planner_create(buffer.data(), buffer.size(), pack_.data(), pack_.size(), &config_, nullptr,
                              nullptr, &p),
            XD_STATUS_ARENA_FULL);
  EXPECT_EQ(p, nullptr);
  std::vector<uint8_t> corrupt = pack_;
  corrupt[corrupt.size() / 2] ^= 0x40;
  EXPECT_EQ(xd_planner_arena_bytes(corrupt.data(), corrupt.size(), &config_, &bytes), XD_STATUS_CORRUPT);
  xd_planner_config bad = config_;
  bad.max_segments = 0;
  buffer.assign(bytes_, 0);
  EXPECT_EQ(
      xd_planner_create(buffer.data(), buffer.size(), pack_.data(), pack_.size(), &bad, nullptr, nullptr, &p),
      XD_STATUS_INVALID_ARGUMENT);
}

TEST_F(CApi, PlansWithoutHeapAndTheSameBitsFromAnyBuffer) {
  std::vector<uint8_t> a, b;
  xd_planner* pa = create(a, 0);
  xd_planner* pb = create(b, 3);
  ASSERT_NE(pa, nullptr);
  ASSERT_NE(pb, nullptr);
  EXPECT_STREQ(xd_planner_env(pa), "pointmaze-medium-stitch");
  EXPECT_EQ(xd_planner_state_dim(pa), 2u);
  const xd_budget budget = {0, 0};
  for (int task = 1; task <= XD_OGBENCH_TASKS; ++task) {
    const xd_plan_request r = task_request(task);
    xd_plan_result ra, rb;
    uint64_t allocations = 0;
    {
      xd::test::AllocCounter counter;
      ASSERT_EQ(xd_planner_plan(pa, &r, &budget, &ra), XD_STATUS_OK);
      allocations = counter.allocations();
    }
    EXPECT_EQ(allocations, 0u) << "task " << task;
    ASSERT_EQ(xd_planner_plan(pb, &r, &budget, &rb), XD_STATUS_OK);
    EXPECT_EQ(ra.outcome, XD_OUTCOME_EXACT) << "task " << task;
    ASSERT_GT(ra.steps, 1u);
    ASSERT_NE(ra.states, nullptr);
    EXPECT_EQ(ra.state_dim, 2u);
    EXPECT_EQ(xd_plan_hash(&ra), xd_plan_hash(&rb)) << "task " << task;
    // The trajectory starts at the start and ends at the goal (inpainted), 0.1 s per state.
    EXPECT_NEAR(ra.states[0], r.start[0], 1e-3);
    EXPECT_NEAR(ra.states[(ra.steps - 1) * 2 + 1], r.goal[1], 1e-3);
    EXPECT_FLOAT_EQ(ra.times_s[1], 0.1f);
  }
  EXPECT_LE(xd_planner_arena_high_water(pa), bytes_);
  EXPECT_GT(xd_planner_arena_high_water(pa), bytes_ / 2);
}

TEST_F(CApi, BatchedSegmentsGiveTheSamePlansInFewerCalls) {
  std::vector<uint8_t> a, b;
  xd_planner* plain = create(a, 0);
  config_.batch_segments = 1;
  ASSERT_EQ(xd_planner_arena_bytes(pack_.data(), pack_.size(), &config_, &bytes_), XD_STATUS_OK);
  xd_planner* batched = create(b, 0);
  ASSERT_NE(plain, nullptr);
  ASSERT_NE(batched, nullptr);
  const xd_budget budget = {0, 0};
  for (int task = 1; task <= XD_OGBENCH_TASKS; ++task) {
    const xd_plan_request r = task_request(task);
    xd_plan_result rp, rb;
    ASSERT_EQ(xd_planner_plan(plain, &r, &budget, &rp), XD_STATUS_OK);
    ASSERT_EQ(xd_planner_plan(batched, &r, &budget, &rb), XD_STATUS_OK);
    EXPECT_EQ(xd_plan_hash(&rp), xd_plan_hash(&rb)) << "task " << task;
    EXPECT_EQ(rb.stats.network_calls, rb.stats.ddim_steps_done);
    EXPECT_EQ(rp.stats.network_calls, rp.stats.segments * rp.stats.ddim_steps_done);
  }
}

// Packed weights are taken only where a kernel runs from them (the Cortex-M DSP path, checked
// under QEMU by firmware_plan_hashes); elsewhere the cap costs no arena and changes no bit.
TEST_F(CApi, PackedWeightCapIsFreeWhereNoKernelUsesIt) {
  std::vector<uint8_t> a, b;
  const size_t plain_bytes = bytes_;
  xd_planner* plain = create(a, 0);
  config_.packed_weight_bytes_max = size_t{4} << 20;
  ASSERT_EQ(xd_planner_arena_bytes(pack_.data(), pack_.size(), &config_, &bytes_), XD_STATUS_OK);
  if (xd::nn::fc_packed_weights_bytes(256, 256) == 0) {
    EXPECT_EQ(bytes_, plain_bytes);
  } else {
    EXPECT_GT(bytes_, plain_bytes);
  }
  xd_planner* packed = create(b, 0);
  ASSERT_NE(plain, nullptr);
  ASSERT_NE(packed, nullptr);
  const xd_budget budget = {0, 0};
  const xd_plan_request r = task_request(2);
  xd_plan_result rp, rq;
  ASSERT_EQ(xd_planner_plan(plain, &r, &budget, &rp), XD_STATUS_OK);
  ASSERT_EQ(xd_planner_plan(packed, &r, &budget, &rq), XD_STATUS_OK);
  EXPECT_EQ(xd_plan_hash(&rp), xd_plan_hash(&rq));
}

TEST_F(CApi, TheSeedChangesThePlanAndTheHashSeesIt) {
  std::vector<uint8_t> a;
  xd_planner* p = create(a, 0);
  ASSERT_NE(p, nullptr);
  const xd_budget budget = {0, 0};
  xd_plan_request r = task_request(1);
  xd_plan_result r1, r2;
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &r1), XD_STATUS_OK);
  const uint64_t h1 = xd_plan_hash(&r1);
  r.seed = 99;
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &r2), XD_STATUS_OK);
  EXPECT_NE(h1, xd_plan_hash(&r2));
}

// Route feedback through the C API: a vehicle stuck at the start blocks the route's first edge
// out of reach, the replan differs, and a new mission plans as before. (Task 2: on this pack
// the block at task 1's start corner cuts that corner off the rest of the graph, so its replan
// is kUnreachable, as documented for a goal the graph no longer connects.)
TEST_F(CApi, RouteFeedbackBlocksTheStuckEdgeUntilANewMission) {
  std::vector<uint8_t> a;
  xd_planner* p = create(a, 0);
  ASSERT_NE(p, nullptr);
  const xd_budget budget = {0, 0};
  xd_plan_request r = task_request(2);
  r.route_feedback = XD_ROUTE_FEEDBACK_NEW_MISSION;
  xd_plan_result result;
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_OK);
  ASSERT_EQ(result.outcome, XD_OUTCOME_EXACT);
  const uint64_t first = xd_plan_hash(&result);
  r.route_feedback = XD_ROUTE_FEEDBACK_BLOCKED_AHEAD;
  {
    xd::test::AllocCounter counter;
    ASSERT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_OK);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(result.outcome, XD_OUTCOME_EXACT);
  EXPECT_NE(xd_plan_hash(&result), first);
  r.route_feedback = XD_ROUTE_FEEDBACK_NEW_MISSION;
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_OK);
  EXPECT_EQ(xd_plan_hash(&result), first);
  r.route_feedback = static_cast<xd_route_feedback>(3);
  EXPECT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
  r.route_feedback = XD_ROUTE_FEEDBACK_NONE;
  r.block_radius = 0.0f;
  EXPECT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
}

TEST_F(CApi, CancelStopsOnePlanThenClears) {
  std::vector<uint8_t> a;
  xd_planner* p = create(a, 0);
  ASSERT_NE(p, nullptr);
  const xd_budget budget = {0, 0};
  const xd_plan_request r = task_request(1);
  xd_plan_result result;
  xd_planner_cancel(p);
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_OK);
  EXPECT_NE(result.outcome, XD_OUTCOME_EXACT);
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_OK);
  EXPECT_EQ(result.outcome, XD_OUTCOME_EXACT);
}

// xd_planner_arena_bytes sizes only what xd_planner_create can build: every configuration create
// refuses before taking memory is refused by both with the same status.
TEST_F(CApi, ArenaBytesRefusesWhatCreateRefuses) {
  std::vector<uint8_t> buffer(bytes_);
  const char* wrong_env = "antmaze";
  for (int k = 0; k < 5; ++k) {
    xd_planner_config bad = config_;
    if (k == 0) bad.max_segments = 0;
    if (k == 1) bad.max_segments = 1000;
    if (k == 2) bad.max_candidates = 0;
    if (k == 3) bad.max_waypoints = 1;
    if (k == 4) bad.required_env_prefix = wrong_env;
    size_t bytes = 7;
    xd_planner* p = nullptr;
    EXPECT_EQ(xd_planner_arena_bytes(pack_.data(), pack_.size(), &bad, &bytes), XD_STATUS_INVALID_ARGUMENT)
        << k;
    EXPECT_EQ(bytes, 7u) << k;
    EXPECT_EQ(xd_planner_create(buffer.data(), buffer.size(), pack_.data(), pack_.size(), &bad, nullptr,
                                nullptr, &p),
              XD_STATUS_INVALID_ARGUMENT)
        << k;
  }
}

// A C caller can store any int in an enum field: negative and too-large values are refused (they
// passed an "above the maximum" check on the enum type and aliased to other methods), and the
// fields are read as integers, so UBSan's enum check stays quiet.
TEST_F(CApi, EnumFieldsOutOfRangeOnEitherSideAreRefused) {
  std::vector<uint8_t> a;
  xd_planner* p = create(a, 0);
  ASSERT_NE(p, nullptr);
  const xd_budget budget = {0, 0};
  xd_plan_result result;
  for (const int32_t bad : {-1, -2147483647 - 1, 3, 1000}) {
    for (int field = 0; field < 3; ++field) {
      xd_plan_request r = task_request(2);
      void* target = field == 0 ? static_cast<void*>(&r.method)
                                : (field == 1 ? static_cast<void*>(&r.precision)
                                              : static_cast<void*>(&r.route_feedback));
      memcpy(target, &bad, sizeof(bad));
      EXPECT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT)
          << field << " = " << bad;
    }
  }
  xd_plan_request ok = task_request(2);
  ok.method = XD_METHOD_GRAPH_ONLY;  // the largest legal method still plans
  EXPECT_EQ(xd_planner_plan(p, &ok, &budget, &result), XD_STATUS_OK);
}

TEST_F(CApi, MisuseIsAnErrorNotACrash) {
  std::vector<uint8_t> a;
  xd_planner* p = create(a, 0);
  ASSERT_NE(p, nullptr);
  xd_plan_request r = task_request(2);
  xd_plan_result result;
  const xd_budget timed = {1000, 0};
  EXPECT_EQ(xd_planner_plan(p, &r, &timed, &result), XD_STATUS_INVALID_ARGUMENT);  // no clock
  const xd_budget budget = {0, 0};
  EXPECT_EQ(xd_planner_plan(nullptr, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
  EXPECT_EQ(xd_planner_plan(p, nullptr, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
  r.candidates = 2;  // above max_candidates
  EXPECT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
  r = task_request(2);
  r.goal[0] = 1e6f;
  ASSERT_EQ(xd_planner_plan(p, &r, &budget, &result), XD_STATUS_OK);
  EXPECT_EQ(result.outcome, XD_OUTCOME_INVALID_GOAL);
  EXPECT_EQ(result.steps, 0u);
}

// The sampler the pack carries: a shipped (version 1) pack reads as a teacher; the same pack
// rewritten with a fixed, folded 4-step schedule reads as a student and plans only that.
TEST_F(CApi, ThePacksSamplerIsReadAndAStudentRunsOnlyItsSchedule) {
  std::vector<uint8_t> a;
  xd_planner* p = create(a, 0);
  ASSERT_NE(p, nullptr);
  xd_sampler_info info;
  ASSERT_EQ(xd_planner_sampler(p, &info), XD_STATUS_OK);
  EXPECT_EQ(info.pack_version, 1u);
  EXPECT_EQ(info.ddim_steps, 20u);
  EXPECT_EQ(info.fixed_schedule, 0u);
  EXPECT_EQ(info.guidance_folded, 0u);
  EXPECT_EQ(info.rows_per_step, 2u);
  EXPECT_EQ(info.guidance_scale, 0.8f) << "a teacher's eta";
  EXPECT_EQ(xd_planner_sampler(nullptr, &info), XD_STATUS_INVALID_ARGUMENT);
  EXPECT_EQ(xd_planner_sampler(p, nullptr), XD_STATUS_INVALID_ARGUMENT);

  std::vector<uint8_t> student;
  ASSERT_EQ(xd::test::with_sampler(pack_, 2, {475, 325, 175, 25}, true, &student, 0.95f), "");
  size_t bytes = 0;
  ASSERT_EQ(xd_planner_arena_bytes(student.data(), student.size(), &config_, &bytes), XD_STATUS_OK);
  std::vector<uint8_t> buffer(bytes);
  xd_planner* s = nullptr;
  ASSERT_EQ(
      xd_planner_create(buffer.data(), bytes, student.data(), student.size(), &config_, nullptr, nullptr, &s),
      XD_STATUS_OK);
  ASSERT_EQ(xd_planner_sampler(s, &info), XD_STATUS_OK);
  EXPECT_EQ(info.pack_version, 2u);
  EXPECT_EQ(info.ddim_steps, 4u);
  EXPECT_EQ(info.fixed_schedule, 1u);
  EXPECT_EQ(info.guidance_folded, 1u);
  EXPECT_EQ(info.rows_per_step, 1u);
  EXPECT_EQ(info.timesteps[0], 475u);
  EXPECT_EQ(info.timesteps[3], 25u);
  EXPECT_EQ(info.timesteps[4], 0u);
  EXPECT_EQ(info.guidance_scale, 0.95f) << "the student's tuned eta";
  xd_plan_request r = task_request(2);
  xd_plan_result result;
  const xd_budget budget = {0, 0};
  ASSERT_EQ(xd_planner_plan(s, &r, &budget, &result), XD_STATUS_OK);
  EXPECT_EQ(result.stats.ddim_steps_done, 4u);
  r.ddim_steps = 20;  // the teacher's default is not the student's
  EXPECT_EQ(xd_planner_plan(s, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
  r = task_request(2);
  EXPECT_EQ(r.guidance_scale, XD_PACK_GUIDANCE) << "the default takes the pack's eta";
  r.guidance_scale = -0.5f;
  EXPECT_EQ(xd_planner_plan(s, &r, &budget, &result), XD_STATUS_INVALID_ARGUMENT);
}

TEST(OgbenchTaskTable, TheCTableEqualsTheSimulatorsTasks) {
  const struct {
    const char* env;
    xd::sim::MazeKind kind;
  } mazes[] = {{"pointmaze-medium-navigate", xd::sim::MazeKind::kMedium},
               {"pointmaze-large-stitch", xd::sim::MazeKind::kLarge},
               {"pointmaze-giant-explore", xd::sim::MazeKind::kGiant}};
  for (const auto& m : mazes) {
    const xd_ogbench_task* c = xd_ogbench_tasks_for_env(m.env);
    ASSERT_NE(c, nullptr) << m.env;
    const auto& sim = xd::sim::ogbench_tasks(m.kind);
    for (int t = 0; t < XD_OGBENCH_TASKS; ++t) {
      EXPECT_EQ(c[t].init_i, sim[t].init.i);
      EXPECT_EQ(c[t].init_j, sim[t].init.j);
      EXPECT_EQ(c[t].goal_i, sim[t].goal.i);
      EXPECT_EQ(c[t].goal_j, sim[t].goal.j);
      float x = 0, y = 0;
      xd_ogbench_cell_center(c[t].goal_i, c[t].goal_j, &x, &y);
      const xd::sim::Vec2 centre = xd::sim::MazeLayout::cell_center(sim[t].goal);
      EXPECT_EQ(x, centre.x);
      EXPECT_EQ(y, centre.y);
    }
  }
  EXPECT_EQ(xd_ogbench_tasks_for_env("antmaze-medium"), nullptr);
}

}  // namespace
