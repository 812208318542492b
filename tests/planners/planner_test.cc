// The XDiffuser plan call end to end on a synthetic pack (see synthetic_pack.h).
#include "xd/planners/xdiffuser_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "synthetic_pack.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

class PlannerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pack_ = new std::vector<uint8_t>();
    const std::string err = test::build_open_square_pack(pack_);
    ASSERT_EQ(err, "");
  }
  static void TearDownTestSuite() { delete pack_; }

  void SetUp() override {
    size_t bytes = 0;
    ASSERT_EQ(Planner::arena_bytes(ByteSpan(pack_->data(), pack_->size()), config_, &bytes), Status::kOk);
    buffer_.assign(bytes, 0);
    arena_ = std::make_unique<Arena>(buffer_.data(), buffer_.size());
    ASSERT_EQ(planner_.configure(ByteSpan(pack_->data(), pack_->size()), *arena_, config_), Status::kOk)
        << "arena short by " << arena_->last_shortfall().missing_bytes();
  }

  static PlanRequest request(float sx, float sy, float gx, float gy, Method method = Method::kXDiffuser) {
    PlanRequest r;
    r.method = method;
    r.start[0] = sx;
    r.start[1] = sy;
    r.goal[0] = gx;
    r.goal[1] = gy;
    r.seed = 7;
    r.link_k = 12;
    r.guidance_scale = 0.2f;
    return r;
  }

  static uint64_t plan_hash(const Plan& plan) {
    uint64_t h = fnv1a64(plan.states.data(), plan.states.size_bytes());
    return fnv1a64(&plan.steps, sizeof(plan.steps), h);
  }

  static std::vector<uint8_t>* pack_;
  PlannerConfig config_;
  std::vector<uint8_t> buffer_;
  std::unique_ptr<Arena> arena_;
  Planner planner_;
};
std::vector<uint8_t>* PlannerTest::pack_ = nullptr;

TEST_F(PlannerTest, ConfigureSealsTheArenaAndNeedsWhatArenaBytesSays) {
  EXPECT_TRUE(arena_->sealed());
  EXPECT_LE(arena_->high_water_bytes(), buffer_.size());
  EXPECT_GT(planner_.coverage_radius(), 0.0f);
  EXPECT_LT(planner_.coverage_radius(), 3.0f);  // 400 vertices in 100 m^2: spacing well under 1.5 m
  std::vector<uint8_t> small(buffer_.size() / 2);
  Arena half(small.data(), small.size());
  Planner p;
  EXPECT_EQ(p.configure(ByteSpan(pack_->data(), pack_->size()), half, config_), Status::kArenaFull);
}

TEST_F(PlannerTest, XDiffuserPlanStartsAndEndsRightAndFollowsTheWaypoints) {
  Plan plan;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8), Budget{}, &plan), Status::kOk);
  ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
  EXPECT_EQ(plan.stats.segments, 3u);
  EXPECT_EQ(plan.steps, (CompositionalSampler::plan_knots(planner_.pack().meta(), 3) - 1) * 4 + 1);
  EXPECT_NEAR(plan.state(0)[0], 1.0f, 1e-4);
  EXPECT_NEAR(plan.state(0)[1], 1.0f, 1e-4);
  EXPECT_NEAR(plan.state(plan.steps - 1)[0], 9.0f, 1e-4);
  EXPECT_NEAR(plan.state(plan.steps - 1)[1], 8.0f, 1e-4);
  ASSERT_GE(plan.waypoints.size(), 2u);
  // The denoiser alone would put every interior state at the centre (5, 5); the waypoint
  // guidance must pull the trajectory onto the route: each waypoint is passed near its time.
  for (const Waypoint& w : plan.waypoints) {
    const uint32_t i = std::min<uint32_t>(static_cast<uint32_t>(w.time_env_steps + 0.5f), plan.steps - 1);
    const float dx = plan.state(i)[0] - w.state[0], dy = plan.state(i)[1] - w.state[1];
    EXPECT_LT(std::sqrt(dx * dx + dy * dy), 1.5f) << "waypoint at t=" << w.time_env_steps;
  }
  EXPECT_EQ(plan.stats.network_calls, 10u * 3u);  // ddim steps x segments
  EXPECT_EQ(plan.stats.search, SearchOutcome::kExact);
}

TEST_F(PlannerTest, GraphOnlyInterpolatesTheRoute) {
  Plan plan;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8, Method::kGraphOnly), Budget{}, &plan), Status::kOk);
  ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
  EXPECT_NEAR(plan.state(0)[0], 1.0f, 1e-4);
  EXPECT_NEAR(plan.state(plan.steps - 1)[1], 8.0f, 1e-3);
  for (uint32_t i = 1; i < plan.steps; ++i) {
    const float dx = plan.state(i)[0] - plan.state(i - 1)[0], dy = plan.state(i)[1] - plan.state(i - 1)[1];
    EXPECT_LT(std::sqrt(dx * dx + dy * dy), 0.2f);  // spread over the horizon: no jumps
  }
  EXPECT_EQ(plan.stats.network_calls, 0u);
}

// GIVEN a graph-only plan WHEN its route is read THEN it runs from the start to the goal over
// graph vertices, its cost rises to the route's total, and cost x dilation is the plan time at
// which the waypoints pass it (the first and the last).
TEST_F(PlannerTest, ThePlanCarriesItsRouteAndTheRouteTimes) {
  Plan plan;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8, Method::kGraphOnly), Budget{}, &plan), Status::kOk);
  ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
  const uint32_t dim = plan.state_dim;
  const size_t n = plan.route_cost_tdr.size();
  ASSERT_EQ(n, plan.stats.route_vertices);
  ASSERT_GE(n, 3u);
  ASSERT_EQ(plan.route_states.size(), n * dim);
  EXPECT_EQ(plan.route_states[0], 1.0f);
  EXPECT_EQ(plan.route_states[1], 1.0f);
  EXPECT_EQ(plan.route_states[(n - 1) * dim], 9.0f);
  EXPECT_EQ(plan.route_states[(n - 1) * dim + 1], 8.0f);
  EXPECT_EQ(plan.route_cost_tdr[0], 0.0f);
  for (size_t i = 1; i < n; ++i) EXPECT_GE(plan.route_cost_tdr[i], plan.route_cost_tdr[i - 1]);
  EXPECT_FLOAT_EQ(plan.route_cost_tdr[n - 1], plan.stats.route_cost_tdr);
  EXPECT_GT(plan.stats.dilation, 0.0f);
  EXPECT_NEAR(plan.route_cost_tdr[n - 1] * plan.stats.dilation,
              plan.waypoints[plan.waypoints.size() - 1].time_env_steps, 1e-3f);
  // cd plans without a search: no route.
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8, Method::kCompositionalDiffusion), Budget{}, &plan),
            Status::kOk);
  EXPECT_EQ(plan.route_cost_tdr.size(), 0u);
  EXPECT_EQ(plan.route_states.size(), 0u);
}

TEST_F(PlannerTest, CompositionalDiffusionAloneGoesToTheDenoisersMean) {
  PlanRequest r = request(1, 1, 9, 8, Method::kCompositionalDiffusion);
  r.candidates = 4;
  Plan plan;
  ASSERT_EQ(planner_.plan(r, Budget{}, &plan), Status::kOk);
  ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
  EXPECT_EQ(plan.stats.network_calls, 10u * 3u);  // candidates are batched
  const float* mid = plan.state(plan.steps / 2);
  EXPECT_NEAR(mid[0], 5.0f, 0.5f);  // no guidance: the x0 = centre model decides
  EXPECT_NEAR(mid[1], 5.0f, 0.5f);
}

TEST_F(PlannerTest, SamePackInputsAndSeedGiveTheSameBitsAndNoHeap) {
  Plan plan;
  uint64_t hashes[3] = {};
  test::AllocCounter counter;
  for (uint64_t& h : hashes) {
    ASSERT_EQ(planner_.plan(request(2, 8, 8, 2), Budget{}, &plan), Status::kOk);
    h = plan_hash(plan);
  }
  PlanRequest cd = request(2, 8, 8, 2, Method::kCompositionalDiffusion);
  cd.candidates = 8;
  ASSERT_EQ(planner_.plan(cd, Budget{}, &plan), Status::kOk);
  ASSERT_EQ(planner_.plan(request(2, 8, 8, 2, Method::kGraphOnly), Budget{}, &plan), Status::kOk);
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(hashes[1], hashes[2]);
  // (The synthetic denoiser ignores its noisy input, so the seed cannot change this plan; the
  // seed's effect is checked on trained packs in tests/learn.)
}

// Route feedback (edge_blocks.h): a vehicle stuck at the start blocks the first edge of the
// route out of its reach; the replan goes another way, with no heap, deterministically, and a
// new mission forgets the block.
TEST_F(PlannerTest, AStuckReplanBlocksTheRouteEdgeAndANewMissionForgetsIt) {
  for (Method method : {Method::kXDiffuser, Method::kGraphOnly}) {
    PlanRequest first = request(1, 1, 9, 8, method);
    first.feedback = RouteFeedback::kNewMission;
    Plan plan;
    ASSERT_EQ(planner_.plan(first, Budget{}, &plan), Status::kOk);
    ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
    const uint64_t unblocked_hash = plan_hash(plan);
    EXPECT_EQ(plan.stats.blocks, 0u);

    PlanRequest stuck = request(1.1f, 1.1f, 9, 8, method);
    ASSERT_EQ(planner_.plan(stuck, Budget{}, &plan), Status::kOk);  // no blocks yet: the cost to beat
    const float unblocked_cost = plan.stats.route_cost_tdr;
    stuck.feedback = RouteFeedback::kBlockedAhead;
    stuck.block_radius = 1.0f;
    uint64_t blocked_hash[2] = {};
    for (uint64_t& h : blocked_hash) {
      ASSERT_EQ(planner_.plan(first, Budget{}, &plan), Status::kOk);  // the route to be stuck on
      test::AllocCounter counter;
      ASSERT_EQ(planner_.plan(stuck, Budget{}, &plan), Status::kOk);
      EXPECT_EQ(counter.allocations(), 0u);
      EXPECT_TRUE(plan.stats.block_added);
      EXPECT_EQ(plan.outcome, PlanOutcome::kExact);
      EXPECT_GE(plan.stats.route_cost_tdr, unblocked_cost - 1e-4f);
      h = plan_hash(plan);
    }
    EXPECT_EQ(planner_.route_blocks().count(), 1u);  // kNewMission cleared the first one again
    EXPECT_EQ(blocked_hash[0], blocked_hash[1]);
    EXPECT_NE(blocked_hash[0], unblocked_hash);
    // Without feedback the blocks stay; a new mission drops them and plans as before.
    PlanRequest replan = first;
    replan.feedback = RouteFeedback::kNone;
    ASSERT_EQ(planner_.plan(replan, Budget{}, &plan), Status::kOk);
    EXPECT_EQ(plan.stats.blocks, 1u);
    ASSERT_EQ(planner_.plan(first, Budget{}, &plan), Status::kOk);
    EXPECT_EQ(plan.stats.blocks, 0u);
    EXPECT_EQ(plan_hash(plan), unblocked_hash);
  }
  // No route to blame (cd searches none): nothing is blocked.
  PlanRequest cd = request(1, 1, 9, 8, Method::kCompositionalDiffusion);
  Plan plan;
  ASSERT_EQ(planner_.plan(cd, Budget{}, &plan), Status::kOk);
  PlanRequest stuck = request(1, 1, 9, 8);
  stuck.feedback = RouteFeedback::kBlockedAhead;
  ASSERT_EQ(planner_.plan(stuck, Budget{}, &plan), Status::kOk);
  EXPECT_FALSE(plan.stats.block_added);
  EXPECT_EQ(plan.stats.blocks, 0u);
  // A stuck report from a NaN state blocks nothing; the plan is the documented invalid start.
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8), Budget{}, &plan), Status::kOk);
  PlanRequest nan_stuck = request(std::nanf(""), 1, 9, 8);
  nan_stuck.feedback = RouteFeedback::kBlockedAhead;
  ASSERT_EQ(planner_.plan(nan_stuck, Budget{}, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kInvalidStart);
  EXPECT_FALSE(plan.stats.block_added);
  EXPECT_EQ(planner_.route_blocks().count(), 0u);
  // Out-of-range feedback parameters are refused before anything changes.
  PlanRequest bad = request(1, 1, 9, 8);
  bad.block_radius = 0.0f;
  EXPECT_EQ(planner_.check_request(bad), Status::kInvalidArgument);
  bad.block_radius = std::nanf("");
  EXPECT_EQ(planner_.plan(bad, Budget{}, &plan), Status::kInvalidArgument);
  bad = request(1, 1, 9, 8);
  bad.feedback = static_cast<RouteFeedback>(9);
  EXPECT_EQ(planner_.check_request(bad), Status::kInvalidArgument);
  EXPECT_STREQ(route_feedback_name(RouteFeedback::kBlockedAhead), "blocked_ahead");
  EXPECT_STREQ(route_feedback_name(bad.feedback), "unknown");
}

TEST_F(PlannerTest, BadInputsGiveTheDocumentedOutcome) {
  Plan plan;
  ASSERT_EQ(planner_.plan(request(std::nanf(""), 1, 9, 8), Budget{}, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kInvalidStart);
  EXPECT_EQ(plan.steps, 0u);
  ASSERT_EQ(planner_.plan(request(1, 1, 9, INFINITY), Budget{}, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kInvalidGoal);
  ASSERT_EQ(planner_.plan(request(1, 1, 40, 8), Budget{}, &plan), Status::kOk);  // far outside the data
  EXPECT_EQ(plan.outcome, PlanOutcome::kInvalidGoal);
  ASSERT_EQ(planner_.plan(request(-1.1f, 5, 9, 8), Budget{}, &plan), Status::kOk);  // in range, but off the data
  EXPECT_EQ(plan.outcome, PlanOutcome::kInvalidStart);
  Budget tiny;
  tiny.max_iterations = 0;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8), tiny, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kTimeout);
  tiny.max_iterations = 5;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8), tiny, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kApproximate);
  EXPECT_GT(plan.steps, 0u);
  PlanRequest bad = request(1, 1, 9, 8);
  bad.segments = 99;
  EXPECT_EQ(planner_.plan(bad, Budget{}, &plan), Status::kInvalidArgument);
  Planner unconfigured;
  EXPECT_EQ(unconfigured.plan(request(1, 1, 9, 8), Budget{}, &plan), Status::kNotConfigured);
}

// A clock whose time is the number of times it was read: deadlines land on exact polls.
struct ReadCountingClock final : Clock {
  mutable uint64_t reads = 0;
  uint64_t now_us() const override { return reads++; }
};

// GIVEN a deadline that fires during diffusion WHEN planning THEN the partial denoise is never
// handed out: the plan is the route's interpolation (bit-identical to the graph-only plan),
// marked cut short, with outcome approximate. (Before the fix: a plan cut short was flown as whole.)
TEST_F(PlannerTest, DeadlineDuringDiffusionFallsBackToTheRouteInterpolation) {
  ReadCountingClock clock;
  Budget budget;
  budget.clock = &clock;
  Plan plan;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8), budget, &plan), Status::kOk);
  ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
  ASSERT_EQ(plan.stats.ddim_steps_done, 10u);
  EXPECT_EQ(plan.source, PlanSource::kDenoiser);
  EXPECT_FALSE(plan.cut_short);
  const uint64_t reads = clock.reads;  // stage checks, the search's polls, one per DDIM step after the first

  Plan graph;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8, Method::kGraphOnly), Budget{}, &graph), Status::kOk);
  const uint64_t graph_hash = plan_hash(graph);

  clock.reads = 0;
  budget.deadline = Deadline{reads - 3};  // expires at the third-last DDIM poll
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8), budget, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kApproximate);
  EXPECT_TRUE(plan.cut_short);
  EXPECT_EQ(plan.source, PlanSource::kRouteInterpolation);
  EXPECT_EQ(plan.stats.search, SearchOutcome::kExact);
  EXPECT_EQ(plan.stats.ddim_steps_done, 7u);
  ASSERT_GT(plan.steps, 0u);
  EXPECT_EQ(plan_hash(plan), graph_hash);
  EXPECT_NEAR(plan.state(plan.steps - 1)[0], 9.0f, 1e-3);
}

// Compositional diffusion has no route to fall back on: cut short, it is no plan.
TEST_F(PlannerTest, CompositionalDiffusionCutShortIsNoPlan) {
  ReadCountingClock clock;
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline{4};
  Plan plan;
  ASSERT_EQ(planner_.plan(request(1, 1, 9, 8, Method::kCompositionalDiffusion), budget, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kTimeout);
  EXPECT_TRUE(plan.cut_short);
  EXPECT_EQ(plan.steps, 0u);
  EXPECT_EQ(plan.source, PlanSource::kNone);
}

// A deadline already past when plan() starts: nothing after validation runs (no embedding,
// no search expansion, no network call). (Before the fix: the embedding and the first DDIM step
// always ran, 47.9 ms with a 1 us deadline.)
TEST_F(PlannerTest, AnExpiredDeadlineRunsNoNetwork) {
  ManualClock clock(1000);
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline{999};
  for (Method method : {Method::kXDiffuser, Method::kCompositionalDiffusion, Method::kGraphOnly}) {
    Plan plan;
    ASSERT_EQ(planner_.plan(request(1, 1, 9, 8, method), budget, &plan), Status::kOk);
    EXPECT_EQ(plan.outcome, PlanOutcome::kTimeout) << method_name(method);
    EXPECT_EQ(plan.stats.network_calls, 0u);
    EXPECT_EQ(plan.stats.expansions, 0u);
    EXPECT_EQ(plan.steps, 0u);
    EXPECT_TRUE(plan.cut_short);
  }
}

// A clock that reads 0 once, then `later_us` for ever: configure()'s dry DDIM step "took"
// later_us, and nothing after it takes any time.
struct OneStepClock final : Clock {
  explicit OneStepClock(uint64_t later) : later_us(later) {}
  uint64_t now_us() const override { return reads++ == 0 ? 0 : later_us; }
  uint64_t later_us;
  mutable uint64_t reads = 0;
};

// The first DDIM step starts only if its predicted cost fits before the deadline.
TEST_F(PlannerTest, ADdimStepThatWouldOverrunTheDeadlineDoesNotStart) {
  OneStepClock configure_clock(8000);  // the dry step (K = 1, N = 40: 80 rows) took 8 ms
  std::vector<uint8_t> buffer(buffer_.size());
  Arena arena(buffer.data(), buffer.size());
  Planner planner;
  ASSERT_EQ(planner.configure(ByteSpan(pack_->data(), pack_->size()), arena, config_, &configure_clock),
            Status::kOk);
  const uint32_t segments = planner.pack().meta().default_segments_k;
  const uint64_t step_us = planner.ddim_step_estimate_us(segments, 1);
  EXPECT_EQ(step_us, 8000u * segments * 2 / (2 * config_.max_candidates));

  ManualClock clock(configure_clock.later_us);
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline{clock.now_us() + step_us / 2};
  Plan plan;
  ASSERT_EQ(planner.plan(request(1, 1, 9, 8), budget, &plan), Status::kOk);
  EXPECT_EQ(plan.stats.network_calls, 0u);
  EXPECT_TRUE(plan.cut_short);
  EXPECT_EQ(plan.source, PlanSource::kRouteInterpolation);
  EXPECT_GT(plan.steps, 0u);

  budget.deadline = Deadline{clock.now_us() + 2 * step_us};  // room for the steps (the clock stands still)
  ASSERT_EQ(planner.plan(request(1, 1, 9, 8), budget, &plan), Status::kOk);
  EXPECT_FALSE(plan.cut_short);
  EXPECT_EQ(plan.source, PlanSource::kDenoiser);
}

TEST_F(PlannerTest, CheckRequestRefusesWhatExceedsTheConfiguredCaps) {
  PlanRequest r = request(1, 1, 9, 8);
  EXPECT_EQ(planner_.check_request(r), Status::kOk);
  r.candidates = config_.max_candidates + 1;  // xdiffuserd accepted 64 with a cap of 40
  EXPECT_EQ(planner_.check_request(r), Status::kInvalidArgument);
  r = request(1, 1, 9, 8);
  r.guidance_scale = 2.0f;
  EXPECT_EQ(planner_.check_request(r), Status::kInvalidArgument);
  r.guidance_scale = std::nanf("");
  EXPECT_EQ(planner_.check_request(r), Status::kInvalidArgument);
  r = request(1, 1, 9, 8);
  r.candidates = 0;
  EXPECT_EQ(planner_.check_request(r), Status::kInvalidArgument);
  Planner unconfigured;
  EXPECT_EQ(unconfigured.check_request(request(1, 1, 9, 8)), Status::kNotConfigured);
}

// GIVEN a pack of 6-D states (a drone's (p, v) shape) WHEN the same Planner configures and plans
// THEN the plan has 6 dimensions, starts and ends on the request, follows the route's waypoints,
// is bit-identical on repeat, allocates nothing, and the denoiser saw 446-float rows.
TEST(PlannerStateDim, ASixDimensionalPackPlansWithTheSamePlanner) {
  std::vector<uint8_t> pack;
  ASSERT_EQ(test::build_open_box_pack(&pack, 600, 3, 6), "");
  const ByteSpan bytes(pack.data(), pack.size());
  PlannerConfig config;
  size_t arena_size = 0;
  ASSERT_EQ(Planner::arena_bytes(bytes, config, &arena_size), Status::kOk);
  std::vector<uint8_t> buffer(arena_size);
  Arena arena(buffer.data(), buffer.size());
  Planner planner;
  ASSERT_EQ(planner.configure(bytes, arena, config), Status::kOk);
  EXPECT_EQ(planner.pack().meta().state_dim, 6u);
  EXPECT_EQ(planner.pack().denoiser_info().input_dim, denoiser::layout_for(6).input_dim);
  PlanRequest r;
  r.method = Method::kXDiffuser;
  const float start[6] = {1, 1, 1, 0, 0, 0}, goal[6] = {9, 8, 7, 0, 0, 0};
  for (int d = 0; d < 6; ++d) r.start[d] = start[d], r.goal[d] = goal[d];
  r.seed = 7;
  r.link_k = 12;
  r.guidance_scale = 1.0f;  // the x0 = centre denoiser: full guidance puts knots on the waypoints
  Plan plan;
  uint64_t hashes[2] = {};
  test::AllocCounter counter;
  for (uint64_t& h : hashes) {
    ASSERT_EQ(planner.plan(r, Budget{}, &plan), Status::kOk);
    h = fnv1a64(plan.states.data(), plan.states.size_bytes());
  }
  r.method = Method::kCompositionalDiffusion;
  Plan cd;
  ASSERT_EQ(planner.plan(r, Budget{}, &cd), Status::kOk);
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_EQ(cd.outcome, PlanOutcome::kExact);
  r.method = Method::kXDiffuser;
  ASSERT_EQ(planner.plan(r, Budget{}, &plan), Status::kOk);
  ASSERT_EQ(plan.outcome, PlanOutcome::kExact);
  ASSERT_EQ(plan.state_dim, 6u);
  ASSERT_EQ(plan.states.size(), size_t{plan.steps} * 6);
  for (int d = 0; d < 6; ++d) {
    EXPECT_NEAR(plan.state(0)[d], start[d], 1e-3) << "dim " << d;
    EXPECT_NEAR(plan.state(plan.steps - 1)[d], goal[d], 1e-3) << "dim " << d;
  }
  ASSERT_GE(plan.waypoints.size(), 3u);  // 3-D spacing: the route has an interior vertex
  for (const Waypoint& w : plan.waypoints) {
    const uint32_t i = std::min<uint32_t>(static_cast<uint32_t>(w.time_env_steps + 0.5f), plan.steps - 1);
    float d2 = 0.0f;
    for (int d = 0; d < 3; ++d) d2 += (plan.state(i)[d] - w.state[d]) * (plan.state(i)[d] - w.state[d]);
    EXPECT_LT(std::sqrt(d2), 0.5f) << "waypoint at t=" << w.time_env_steps;
  }
}

TEST(PlannerPackErrors, PackForAnotherEnvironmentIsRefused) {
  std::vector<uint8_t> pack;
  ASSERT_EQ(test::build_open_square_pack(&pack), "");
  PlannerConfig config;
  size_t bytes = 0;
  ASSERT_EQ(Planner::arena_bytes(ByteSpan(pack.data(), pack.size()), config, &bytes), Status::kOk);
  std::vector<uint8_t> buffer(bytes);
  Arena arena(buffer.data(), buffer.size());
  Planner planner;
  config.required_env_prefix = "pointmaze-giant";
  EXPECT_EQ(planner.configure(ByteSpan(pack.data(), pack.size()), arena, config), Status::kInvalidArgument);
  EXPECT_FALSE(planner.configured());
  Arena fresh(buffer.data(), buffer.size());
  config.required_env_prefix = "test-open";
  EXPECT_EQ(planner.configure(ByteSpan(pack.data(), pack.size()), fresh, config), Status::kOk);
}

// Found by fuzz_planner_pack: a CRC-valid pack whose graph row offsets first jump past E (and
// fall back later) made the parser walk a row beyond the edge arrays (a bounds panic) before it
// saw the offsets out of order. The input is kept in the fuzzer's seed corpus.
TEST(PlannerPackErrors, RowOffsetsPastTheEdgeCountAreRefusedBeforeTheRowIsRead) {
  std::ifstream in(XD_FUZZ_PACK_CORPUS "/regression-grph-row-offset-beyond-e.bin", std::ios::binary);
  ASSERT_TRUE(in) << "regression input missing";
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 0u);
  std::vector<uint32_t> aligned((bytes.size() + 3) / 4);  // the pack reader wants 4-byte alignment
  std::memcpy(aligned.data(), bytes.data(), bytes.size());
  PlannerPack pack;
  EXPECT_EQ(pack.open(ByteSpan(reinterpret_cast<const uint8_t*>(aligned.data()), bytes.size())),
            Status::kCorrupt);
  EXPECT_NE(std::strstr(pack.error(), "GRPH: row offsets"), nullptr) << pack.error();
}

TEST(PlannerPackErrors, DamagedOrTruncatedPackIsRefused) {
  std::vector<uint8_t> pack;
  ASSERT_EQ(test::build_open_square_pack(&pack), "");
  std::vector<uint8_t> buffer(1 << 20);
  Arena arena(buffer.data(), buffer.size());
  Planner planner;
  PlannerConfig config;
  EXPECT_EQ(planner.configure(ByteSpan(pack.data(), pack.size() / 2), arena, config), Status::kTruncated);
  pack[pack.size() / 2] ^= 0x40;
  EXPECT_EQ(planner.configure(ByteSpan(pack.data(), pack.size()), arena, config), Status::kCorrupt);
  EXPECT_FALSE(planner.configured());
}

// ---- The pack's sampler (SMPL section): teacher packs of every version, distilled students.

// A planner over its own copy of a pack, with the fixture's caps.
struct OwnPlanner {
  explicit OwnPlanner(std::vector<uint8_t> bytes, const Clock* clock = nullptr) : pack(std::move(bytes)) {
    size_t need = 0;
    status = Planner::arena_bytes(ByteSpan(pack.data(), pack.size()), config, &need);
    if (status != Status::kOk) return;
    buffer.assign(need, 0);
    arena = std::make_unique<Arena>(buffer.data(), buffer.size());
    status = planner.configure(ByteSpan(pack.data(), pack.size()), *arena, config, clock);
  }
  std::vector<uint8_t> pack;
  PlannerConfig config;
  std::vector<uint8_t> buffer;
  std::unique_ptr<Arena> arena;
  Planner planner;
  Status status = Status::kOk;
};

PlanRequest square_request(Method method = Method::kXDiffuser) {
  PlanRequest r;
  r.method = method;
  r.start[0] = 1;
  r.start[1] = 1;
  r.goal[0] = 9;
  r.goal[1] = 8;
  r.seed = 7;
  r.link_k = 12;
  r.guidance_scale = 0.2f;
  return r;
}

uint64_t hash_of(const Plan& plan) {
  uint64_t h = fnv1a64(plan.states.data(), plan.states.size_bytes());
  return fnv1a64(&plan.steps, sizeof(plan.steps), h);
}

// GIVEN each synthetic seed pack of the planner-pack fuzzer (a few KB, and one mid-size) WHEN
// configured and planned the way the fuzzer does THEN every method plans: the seeds reach the
// whole configure and plan path, so a mutation of them is tested beyond open().
TEST(PlannerFuzzSeeds, EverySyntheticSeedPackConfiguresAndPlansEveryMethod) {
  int seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(XD_FUZZ_PACK_CORPUS)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("synthetic-", 0) != 0) continue;
    ++seeds;
    std::ifstream in(entry.path(), std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    OwnPlanner p(bytes);
    ASSERT_EQ(p.status, Status::kOk) << name;
    const GraphView& g = p.planner.pack().graph();
    ASSERT_GT(g.vertex_count, 1u) << name;
    PlanRequest request;
    const uint32_t dim = p.planner.pack().meta().state_dim;
    std::memcpy(request.start, g.state(0), sizeof(float) * dim);
    std::memcpy(request.goal, g.state(g.vertex_count - 1), sizeof(float) * dim);
    request.link_k = 8;
    request.ddim_steps = p.planner.pack().sampler().fixed_schedule() ? 0 : 2;
    request.candidates = 2;
    for (Method m : {Method::kXDiffuser, Method::kCompositionalDiffusion, Method::kGraphOnly}) {
      request.method = m;
      Plan plan;
      EXPECT_EQ(p.planner.plan(request, Budget{}, &plan), Status::kOk) << name << " " << method_name(m);
      EXPECT_GT(plan.steps, 0u) << name << " " << method_name(m);
    }
  }
  EXPECT_GE(seeds, 2);
}

// GIVEN one teacher pack as version 1 (no SMPL), version 2 with the free schedule, and version 2
// with its uniform 10-step schedule written out as a fixed one WHEN planning THEN the plans are
// the same bits (the fixed-schedule path computes the levels the uniform one does).
TEST(PackSampler, ATeacherPlansTheSameBitsInEveryPackVersion) {
  std::vector<uint8_t> v2;
  ASSERT_EQ(test::build_open_square_pack(&v2), "");
  std::vector<uint8_t> v1, fixed;
  ASSERT_EQ(test::with_sampler(v2, kPackVersionNoSampler, {}, false, &v1), "");
  ASSERT_EQ(
      test::with_sampler(v2, kPackVersion, {459, 408, 357, 306, 255, 204, 153, 102, 51, 0}, false, &fixed),
      "");
  OwnPlanner a(v2), b(v1), c(fixed);
  ASSERT_EQ(a.status, Status::kOk);
  ASSERT_EQ(b.status, Status::kOk);
  ASSERT_EQ(c.status, Status::kOk);
  EXPECT_EQ(a.planner.pack().format_version(), kPackVersion);
  EXPECT_EQ(b.planner.pack().format_version(), kPackVersionNoSampler);
  EXPECT_FALSE(b.planner.pack().sampler().fixed_schedule());
  EXPECT_TRUE(c.planner.pack().sampler().fixed_schedule());
  for (Method method : {Method::kXDiffuser, Method::kCompositionalDiffusion}) {
    Plan pa, pb, pc;
    ASSERT_EQ(a.planner.plan(square_request(method), Budget{}, &pa), Status::kOk);
    ASSERT_EQ(b.planner.plan(square_request(method), Budget{}, &pb), Status::kOk);
    ASSERT_EQ(c.planner.plan(square_request(method), Budget{}, &pc), Status::kOk);
    ASSERT_EQ(pa.stats.ddim_steps_done, 10u);
    EXPECT_EQ(hash_of(pa), hash_of(pb)) << method_name(method);
    EXPECT_EQ(hash_of(pa), hash_of(pc)) << method_name(method);
  }
}

// GIVEN a teacher pack without a tuned guidance and the same pack with one stored (0.5) WHEN a
// request asks for the pack's guidance (the default) THEN the teacher plans as with 0.8 and the
// other as with 0.5, bit for bit; an explicit eta overrides the pack's; other negative values are
// refused.
TEST(PackSampler, ARequestTakesThePacksTunedGuidanceUnlessItGivesOne) {
  std::vector<uint8_t> teacher, tuned;
  ASSERT_EQ(test::build_open_square_pack(&teacher), "");
  ASSERT_EQ(test::with_sampler(teacher, kPackVersion, {}, false, &tuned, 0.5f), "");
  OwnPlanner t(teacher), u(tuned);
  ASSERT_EQ(t.status, Status::kOk);
  ASSERT_EQ(u.status, Status::kOk);
  EXPECT_EQ(t.planner.pack().sampler().guidance_scale, 0.8f);
  EXPECT_EQ(u.planner.pack().sampler().guidance_scale, 0.5f);
  EXPECT_EQ(PlanRequest().guidance_scale, kPackGuidance) << "the default asks for the pack's";
  auto plan_hash = [](OwnPlanner& p, float guidance) {
    PlanRequest r = square_request();
    r.guidance_scale = guidance;
    Plan plan;
    EXPECT_EQ(p.planner.plan(r, Budget{}, &plan), Status::kOk);
    return hash_of(plan);
  };
  EXPECT_EQ(plan_hash(t, kPackGuidance), plan_hash(t, 0.8f));
  EXPECT_EQ(plan_hash(u, kPackGuidance), plan_hash(u, 0.5f));
  EXPECT_NE(plan_hash(u, kPackGuidance), plan_hash(u, 0.8f)) << "the eta changes the plan";
  EXPECT_EQ(plan_hash(u, 0.8f), plan_hash(t, 0.8f)) << "given explicitly, the pack's value is not used";
  for (float bad : {-0.5f, -2.0f, 1.5f, NAN}) {
    PlanRequest r = square_request();
    r.guidance_scale = bad;
    EXPECT_EQ(u.planner.check_request(r), Status::kInvalidArgument) << bad;
  }
}

// GIVEN a folded student (the writer's pack) WHEN planning THEN it runs its own step count only,
// one network row per segment and step, without heap, the same bits every time; and since the
// synthetic net's output does not depend on its input (conditional == unconditional), it plans
// the teacher's bits at the same levels.
TEST(PackSampler, AFoldedStudentRunsItsScheduleWithOneRowPerSegment) {
  std::vector<uint8_t> student, teacher, teacher_two_levels;
  ASSERT_EQ(test::build_open_square_student_pack(&student, {256, 0}), "");
  ASSERT_EQ(test::build_open_square_pack(&teacher), "");
  ASSERT_EQ(test::with_sampler(teacher, kPackVersion, {256, 0}, true, &teacher_two_levels), "");
  OwnPlanner s(student), t(teacher), folded(teacher_two_levels);
  ASSERT_EQ(s.status, Status::kOk);
  ASSERT_EQ(t.status, Status::kOk);
  ASSERT_EQ(folded.status, Status::kOk);
  const PackSampler& smpl = s.planner.pack().sampler();
  ASSERT_TRUE(smpl.fixed_schedule());
  EXPECT_TRUE(smpl.guidance_folded);
  ASSERT_EQ(smpl.step_count, 2u);
  EXPECT_EQ(smpl.timesteps[0], 256u);
  EXPECT_EQ(s.planner.pack().meta().default_ddim_steps, 2u);

  PlanRequest r = square_request();
  Plan plan, again;
  ASSERT_EQ(s.planner.plan(r, Budget{}, &plan), Status::kOk);
  EXPECT_EQ(plan.source, PlanSource::kDenoiser);
  EXPECT_EQ(plan.stats.ddim_steps_done, 2u);
  EXPECT_EQ(plan.stats.network_calls, 2u * plan.stats.segments);
  {
    test::AllocCounter counter;
    ASSERT_EQ(s.planner.plan(r, Budget{}, &again), Status::kOk);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(hash_of(plan), hash_of(again));
  r.ddim_steps = 2;
  EXPECT_EQ(s.planner.check_request(r), Status::kOk);
  r.ddim_steps = 3;  // a student has no other schedule
  EXPECT_EQ(s.planner.check_request(r), Status::kInvalidArgument);
  EXPECT_EQ(s.planner.plan(r, Budget{}, &again), Status::kInvalidArgument);

  Plan teacher_plan, folded_plan;
  PlanRequest tr = square_request();
  tr.ddim_steps = 2;  // uniform 2 steps: levels 256, 0
  ASSERT_EQ(t.planner.plan(tr, Budget{}, &teacher_plan), Status::kOk);
  ASSERT_EQ(folded.planner.plan(square_request(), Budget{}, &folded_plan), Status::kOk);
  EXPECT_EQ(hash_of(folded_plan), hash_of(teacher_plan));
}

// GIVEN 1- and 2-step students and a deadline that lands on every clock read of a plan in turn
// WHEN planning THEN each plan is either the whole denoise or, cut short, the route's
// interpolation (the graph-only plan's bits), or, when it fires before the route exists, no
// plan with outcome timeout: never a partial denoise.
TEST(PackSampler, AStudentsDeadlineSweepNeverHandsOutAPartialDenoise) {
  for (const std::vector<uint32_t>& schedule :
       {std::vector<uint32_t>{459}, std::vector<uint32_t>{400, 150}}) {
    std::vector<uint8_t> bytes;
    ASSERT_EQ(test::build_open_square_student_pack(&bytes, schedule), "");
    OwnPlanner s(bytes);
    ASSERT_EQ(s.status, Status::kOk);
    const uint32_t steps = static_cast<uint32_t>(schedule.size());
    Plan graph;
    ASSERT_EQ(s.planner.plan(square_request(Method::kGraphOnly), Budget{}, &graph), Status::kOk);
    ReadCountingClock clock;
    Budget budget;
    budget.clock = &clock;
    Plan plan;
    ASSERT_EQ(s.planner.plan(square_request(), budget, &plan), Status::kOk);
    ASSERT_EQ(plan.stats.ddim_steps_done, steps);
    const uint64_t reads = clock.reads;
    uint32_t whole = 0, route = 0, none = 0;
    for (uint64_t at = 0; at <= reads + 2; ++at) {
      clock.reads = 0;
      budget.deadline = Deadline{at};
      ASSERT_EQ(s.planner.plan(square_request(), budget, &plan), Status::kOk) << at;
      if (!plan.cut_short) {
        ++whole;
        EXPECT_EQ(plan.source, PlanSource::kDenoiser) << at;
        EXPECT_EQ(plan.stats.ddim_steps_done, steps) << at;
      } else if (plan.source == PlanSource::kRouteInterpolation) {
        ++route;
        EXPECT_EQ(hash_of(plan), hash_of(graph)) << at;
        EXPECT_LT(plan.stats.ddim_steps_done, steps) << at;
      } else {  // the deadline fired before the route existed: no plan, said so
        ++none;
        EXPECT_EQ(plan.steps, 0u) << at;
        EXPECT_EQ(plan.outcome, PlanOutcome::kTimeout) << at;
        EXPECT_EQ(plan.stats.network_calls, 0u) << at;
      }
    }
    EXPECT_GT(whole, 0u);
    EXPECT_GT(route, 0u);
    EXPECT_GT(none, 0u);
  }
}

// The first (and, with one step, only) DDIM step of a student starts only if its predicted
// cost fits: the prediction counts one row per segment, not the guidance pair.
TEST(PackSampler, AStudentsStepThatWouldOverrunTheDeadlineDoesNotStart) {
  for (const std::vector<uint32_t>& schedule :
       {std::vector<uint32_t>{459}, std::vector<uint32_t>{400, 150}}) {
    std::vector<uint8_t> bytes;
    ASSERT_EQ(test::build_open_square_student_pack(&bytes, schedule), "");
    // The dry run (K = 1, N = 40, its S steps: 40 S rows) took 8 ms.
    OneStepClock configure_clock(8000);
    OwnPlanner s(bytes, &configure_clock);
    ASSERT_EQ(s.status, Status::kOk);
    const uint32_t segments = s.planner.pack().meta().default_segments_k;
    const uint64_t step_us = s.planner.ddim_step_estimate_us(segments, 1);
    EXPECT_EQ(step_us, 8000u * segments / (schedule.size() * s.config.max_candidates));

    ManualClock clock(configure_clock.later_us);
    Budget budget;
    budget.clock = &clock;
    budget.deadline = Deadline{clock.now_us() + step_us / 2};
    Plan plan;
    ASSERT_EQ(s.planner.plan(square_request(), budget, &plan), Status::kOk);
    EXPECT_EQ(plan.stats.network_calls, 0u);
    EXPECT_TRUE(plan.cut_short);
    EXPECT_EQ(plan.source, PlanSource::kRouteInterpolation);
    EXPECT_GT(plan.steps, 0u);

    budget.deadline = Deadline{clock.now_us() + (schedule.size() + 1) * step_us};
    ASSERT_EQ(s.planner.plan(square_request(), budget, &plan), Status::kOk);
    EXPECT_FALSE(plan.cut_short);
    EXPECT_EQ(plan.source, PlanSource::kDenoiser);
    EXPECT_EQ(plan.stats.ddim_steps_done, schedule.size());
  }
}

}  // namespace
}  // namespace xd::planners
