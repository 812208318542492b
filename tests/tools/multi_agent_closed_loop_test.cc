// PP-XDiffuser on the shipped PointMaze medium pack: two agents at a time, all in one Box2D
// world with contacts, must every one reach its goal with no contact and no heap inside the
// plan call; four agents' plans are checked pairwise by an independent loop; the same inputs
// give the same plan bits.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "closed_loop.h"
#include "multi_agent_loop.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/maze_world.h"

namespace xd {
namespace {

struct MediumPlanner {
  std::vector<uint8_t> pack;
  std::vector<uint8_t> buffer;
  std::unique_ptr<Arena> arena;
  planners::MultiAgentPlanner planner;
  hal::PosixClock clock;

  explicit MediumPlanner(uint32_t max_agents) {
    EXPECT_EQ(host::read_whole_file(std::string(XD_PACK_DIR) + "/pointmaze-medium-stitch.xdp",
                                    host::kMaxPackFileBytes, &pack),
              "");
    planners::MultiAgentConfig config;
    config.prioritized.max_agents = max_agents;
    const ByteSpan bytes(pack.data(), pack.size());
    size_t size = 0;
    EXPECT_EQ(planners::MultiAgentPlanner::arena_bytes(bytes, config, &size), Status::kOk);
    buffer.assign(size, 0);
    arena = std::make_unique<Arena>(buffer.data(), buffer.size());
    EXPECT_EQ(planner.configure(bytes, *arena, config, &clock), Status::kOk);
  }
};

eval::MultiAgentEpisodeConfig pp_config(const planners::MultiAgentPlanner& planner) {
  eval::MultiAgentEpisodeConfig c;
  c.request.method = planners::MultiAgentMethod::kPrioritized;
  c.request.single.link_k = planner.pack().meta().graph_k;
  c.request.search.link_k = planner.pack().meta().graph_k;
  c.request.search.link_max_cost = planner.pack().meta().graph_alpha;
  c.request.search.delta_m = 2.0f;
  return c;
}

TEST(MultiAgentShippedPack, TwoAgentsReachTheirGoalsWithoutContact) {
  MediumPlanner m(2);
  const eval::MultiAgentEpisodeConfig config = pp_config(m.planner);
  const sim::MazeLayout& layout = sim::MazeLayout::get(sim::MazeKind::kMedium);
  for (uint64_t episode = 0; episode < 4; ++episode) {
    Pcg32 rng(episode, 0x3a9e);
    std::vector<sim::Problem> problems;
    ASSERT_EQ(eval::sample_multi_agent_problems(sim::MazeKind::kMedium, 2, rng, &problems), Status::kOk);
    const eval::MultiAgentEpisodeResult r = eval::run_multi_agent_episode(m.planner, layout, problems, config, episode, m.clock);
    ASSERT_EQ(r.error, "");
    EXPECT_TRUE(r.success) << "episode " << episode << ": closest " << r.min_distance_m << " m";
    EXPECT_EQ(r.contact_steps, 0u) << "episode " << episode;
    EXPECT_GE(r.min_distance_m, 1.4f);
    EXPECT_EQ(r.heap_allocations, 0u);
    for (planners::PlanOutcome o : r.outcomes) EXPECT_EQ(o, planners::PlanOutcome::kExact);
  }
}

TEST(MultiAgentShippedPack, FourAgentPlansKeepTheirDistanceAndRepeatBitForBit) {
  MediumPlanner m(4);
  eval::MultiAgentEpisodeConfig config = pp_config(m.planner);
  uint32_t redenoised = 0, fallbacks = 0;
  // Episodes until both repair levels have been seen (at least 3, at most 12), so that the
  // pairwise check below covers repaired plans whatever the pack's denoiser does.
  for (uint64_t episode = 0; episode < 12 && (episode < 3 || redenoised < 2 || fallbacks < 1); ++episode) {
    Pcg32 rng(100 + episode, 0x3a9e);
    std::vector<sim::Problem> problems;
    ASSERT_EQ(eval::sample_multi_agent_problems(sim::MazeKind::kMedium, 4, rng, &problems), Status::kOk);
    std::vector<float> starts, goals;
    for (const sim::Problem& p : problems) {
      starts.insert(starts.end(), {p.start.x, p.start.y});
      goals.insert(goals.end(), {p.goal.x, p.goal.y});
    }
    planners::MultiAgentRequest request = config.request;
    request.agents = 4;
    request.starts = Span<const float>(starts.data(), starts.size());
    request.goals = Span<const float>(goals.data(), goals.size());
    request.seed = episode;
    uint64_t hashes[2] = {kFnv1a64Offset, kFnv1a64Offset};
    for (int repeat = 0; repeat < 2; ++repeat) {
      planners::MultiAgentStats stats;
      {
        test::AllocCounter counter;
        ASSERT_EQ(m.planner.plan(request, Budget(), &stats), Status::kOk);
        EXPECT_EQ(counter.allocations(), 0u);
      }
      EXPECT_EQ(stats.search.agents_exact, 4u);
      if (repeat == 0) {
        redenoised += stats.redenoised;
        fallbacks += stats.search_path_fallbacks;
      }
      EXPECT_EQ(stats.conflicting_pairs_left, 0u);
      for (uint32_t a = 0; a < 4; ++a) {
        const planners::AgentPlan& p = m.planner.agent(a);
        ASSERT_GT(p.steps, 0u);
        hashes[repeat] = fnv1a64(p.states.data(), p.states.size() * sizeof(float), hashes[repeat]);
        // Plans start at the start and end within 1 m of the goal.
        EXPECT_NEAR(p.states[0], starts[2 * a], 1e-4f);
        EXPECT_LT(std::hypot(p.states[2 * (p.steps - 1)] - goals[2 * a], p.states[2 * p.steps - 1] - goals[2 * a + 1]),
                  1.0f);
      }
      // Independent pairwise check at every env step (plans held at their last state).
      for (uint32_t a = 0; a < 4; ++a) {
        for (uint32_t b = a + 1; b < 4; ++b) {
          const planners::AgentPlan& pa = m.planner.agent(a);
          const planners::AgentPlan& pb = m.planner.agent(b);
          for (uint32_t i = 0; i < std::max(pa.steps, pb.steps); ++i) {
            const uint32_t ia = std::min(i, pa.steps - 1), ib = std::min(i, pb.steps - 1);
            const float d = std::hypot(pa.states[2 * ia] - pb.states[2 * ib], pa.states[2 * ia + 1] - pb.states[2 * ib + 1]);
            ASSERT_GE(d, request.check_delta_m) << "agents " << a << ", " << b << " at step " << i;
          }
        }
      }
    }
    EXPECT_EQ(hashes[0], hashes[1]) << "episode " << episode;
  }
  // Both repair levels were exercised (a re-denoise that fixes a conflict, and one that does not
  // and falls back to the search path), so the check above covered repaired plans too.
  EXPECT_GE(redenoised, 2u);
  EXPECT_GE(fallbacks, 1u);
}

TEST(MultiAgentShippedPack, AnExhaustedBudgetGivesTimeoutsNotErrors) {
  MediumPlanner m(4);
  planners::MultiAgentRequest request = pp_config(m.planner).request;
  Pcg32 rng(7, 0x3a9e);
  std::vector<sim::Problem> problems;
  ASSERT_EQ(eval::sample_multi_agent_problems(sim::MazeKind::kMedium, 4, rng, &problems), Status::kOk);
  std::vector<float> starts, goals;
  for (const sim::Problem& p : problems) {
    starts.insert(starts.end(), {p.start.x, p.start.y});
    goals.insert(goals.end(), {p.goal.x, p.goal.y});
  }
  request.agents = 4;
  request.starts = Span<const float>(starts.data(), starts.size());
  request.goals = Span<const float>(goals.data(), goals.size());
  Budget budget;
  budget.max_iterations = 20;  // A* expansions over the whole call: not enough for one agent
  planners::MultiAgentStats stats;
  ASSERT_EQ(m.planner.plan(request, budget, &stats), Status::kOk);
  EXPECT_EQ(stats.search.budget_stop, Status::kIterationLimit);
  uint32_t timeouts = 0;
  for (uint32_t a = 0; a < 4; ++a) {
    if (m.planner.agent(a).outcome == planners::PlanOutcome::kTimeout) {
      ++timeouts;
      EXPECT_EQ(m.planner.agent(a).steps, 0u);  // no plan: the agent stays where it is
    }
  }
  EXPECT_GE(timeouts, 3u);
}

TEST(MultiAgentShippedPack, RejectsMisuse) {
  MediumPlanner m(2);
  planners::MultiAgentRequest request = pp_config(m.planner).request;
  planners::MultiAgentStats stats;
  const float points[6] = {0, 0, 4, 0, 8, 0};
  request.agents = 3;  // more than configured
  request.starts = Span<const float>(points, 6);
  request.goals = Span<const float>(points, 6);
  EXPECT_EQ(m.planner.plan(request, Budget(), &stats), Status::kInvalidArgument);
  request.agents = 2;  // spans of the wrong length
  EXPECT_EQ(m.planner.plan(request, Budget(), &stats), Status::kInvalidArgument);
  request.starts = Span<const float>(points, 4);
  request.goals = Span<const float>(points + 2, 4);
  request.check_delta_m = 3.0f;  // above the search delta: the repair guarantee would not hold
  EXPECT_EQ(m.planner.plan(request, Budget(), &stats), Status::kInvalidArgument);
  EXPECT_EQ(m.planner.plan(request, Budget(), nullptr), Status::kInvalidArgument);
  // A start in a wall is an outcome, not an error.
  request.check_delta_m = 1.8f;
  const float wall_start[4] = {100, 100, 8, 0};
  request.starts = Span<const float>(wall_start, 4);
  ASSERT_EQ(m.planner.plan(request, Budget(), &stats), Status::kOk);
  EXPECT_NE(m.planner.agent(0).outcome, planners::PlanOutcome::kExact);
  EXPECT_EQ(m.planner.agent(0).steps, 0u);
}

}  // namespace
}  // namespace xd
