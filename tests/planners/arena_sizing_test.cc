// Arena sizing by a measuring dry run (rtcore/arena.h measure_arena_bytes, hal/arena_sizing.h):
// on the shipped medium pack, the dry run's figure is exactly what configure and plan() need
// (one alignment unit less and configure fails), at any aligned address, plans in it are bit-identical to
// plans in the formula's buffer, and the hand formula the C API keeps for targets stays an upper bound.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "xd/host/arena_sizing.h"
#include "xd/host/file_reader.h"
#include "xd/planners/multi_agent_planner.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/hash.h"

namespace xd {
namespace {

std::vector<uint8_t> medium_pack() {
  std::vector<uint8_t> pack;
  EXPECT_EQ(host::read_whole_file(std::string(XD_PACK_DIR) + "/pointmaze-medium-stitch.xdp",
                                  host::kMaxPackFileBytes, &pack),
            "");
  return pack;
}

// A buffer of exactly `bytes`, aligned to kArenaSizingAlign (new[] of max_align_t).
struct AlignedBuffer {
  explicit AlignedBuffer(size_t bytes)
      : memory(new std::max_align_t[bytes / sizeof(std::max_align_t) + 1]), size(bytes) {}
  std::unique_ptr<std::max_align_t[]> memory;
  size_t size;
};

// Plans the three methods from (1, 1) to (6, 6); the FNV hash of every plan's states.
uint64_t plan_hash(planners::Planner& planner) {
  uint64_t hash = kFnv1a64Offset;
  for (planners::Method method : {planners::Method::kXDiffuser, planners::Method::kCompositionalDiffusion,
                                  planners::Method::kGraphOnly}) {
    planners::PlanRequest request;
    request.method = method;
    request.start[0] = request.start[1] = 1.0f;
    request.goal[0] = request.goal[1] = 6.0f;
    request.link_k = planner.pack().meta().graph_k;
    request.candidates = method == planners::Method::kCompositionalDiffusion ? 4 : 1;
    planners::Plan plan;
    EXPECT_EQ(planner.plan(request, Budget(), &plan), Status::kOk) << planners::method_name(method);
    EXPECT_GT(plan.steps, 0u);
    hash = fnv1a64(plan.states.data(), plan.states.size_bytes(), hash);
  }
  return hash;
}

TEST(ArenaSizing, TheDryRunIsExactlyWhatThePlannerNeedsAndTheFormulaStaysABound) {
  const std::vector<uint8_t> bytes = medium_pack();
  const ByteSpan pack(bytes.data(), bytes.size());
  planners::PlannerConfig config;
  config.max_candidates = 4;
  size_t measured = 0, formula = 0;
  auto dry = std::make_unique<planners::Planner>();
  ASSERT_EQ(host::dry_run_arena_bytes([&](Arena& a) { return dry->configure(pack, a, config, nullptr); },
                                      &measured),
            Status::kOk);
  ASSERT_EQ(planners::Planner::arena_bytes(pack, config, &formula), Status::kOk);
  std::printf("planner arena: dry run %zu bytes, formula %zu (+%zu)\n", measured, formula,
              formula - measured);
  EXPECT_GE(formula, measured);

  AlignedBuffer exact(measured), roomy(formula);
  Arena exact_arena(exact.memory.get(), exact.size), roomy_arena(roomy.memory.get(), roomy.size);
  auto in_exact = std::make_unique<planners::Planner>(), in_roomy = std::make_unique<planners::Planner>();
  ASSERT_EQ(in_exact->configure(pack, exact_arena, config, nullptr), Status::kOk);
  ASSERT_EQ(in_roomy->configure(pack, roomy_arena, config, nullptr), Status::kOk);
  const size_t after_configure = exact_arena.high_water_bytes();
  EXPECT_EQ(measured % kArenaSizingAlign, 0u);
  EXPECT_LE(after_configure, measured);
  EXPECT_GT(after_configure, measured - kArenaSizingAlign);
  EXPECT_EQ(plan_hash(*in_exact), plan_hash(*in_roomy));
  EXPECT_EQ(exact_arena.high_water_bytes(), after_configure);  // plan() took nothing more

  AlignedBuffer short_by_16(measured - kArenaSizingAlign);
  Arena short_arena(short_by_16.memory.get(), short_by_16.size);
  auto in_short = std::make_unique<planners::Planner>();
  EXPECT_EQ(in_short->configure(pack, short_arena, config, nullptr), Status::kArenaFull);

  // Any buffer aligned to kArenaSizingAlign: the figure does not depend on the address beyond it.
  AlignedBuffer wide(measured + 8192);
  uint8_t* const page =
      reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(wide.memory.get()) + 4095) / 4096 * 4096);
  for (size_t offset : {0, 16, 32, 48, 64, 80, 112, 2064, 4080}) {
    Arena at(page + offset, measured);
    auto planner = std::make_unique<planners::Planner>();
    ASSERT_EQ(planner->configure(pack, at, config, nullptr), Status::kOk) << "buffer at page + " << offset;
  }
}

TEST(ArenaSizing, TheMultiAgentPlannerToo) {
  const std::vector<uint8_t> bytes = medium_pack();
  const ByteSpan pack(bytes.data(), bytes.size());
  planners::MultiAgentConfig config;
  config.prioritized.max_agents = 3;
  size_t measured = 0, formula = 0;
  auto dry = std::make_unique<planners::MultiAgentPlanner>();
  ASSERT_EQ(host::dry_run_arena_bytes([&](Arena& a) { return dry->configure(pack, a, config, nullptr); },
                                      &measured),
            Status::kOk);
  ASSERT_EQ(planners::MultiAgentPlanner::arena_bytes(pack, config, &formula), Status::kOk);
  std::printf("multi-agent arena: dry run %zu bytes, formula %zu (+%zu)\n", measured, formula,
              formula - measured);
  EXPECT_GE(formula, measured);
  AlignedBuffer exact(measured), short_by_16(measured - kArenaSizingAlign);
  Arena exact_arena(exact.memory.get(), exact.size), short_arena(short_by_16.memory.get(), short_by_16.size);
  auto in_exact = std::make_unique<planners::MultiAgentPlanner>(),
       in_short = std::make_unique<planners::MultiAgentPlanner>();
  ASSERT_EQ(in_exact->configure(pack, exact_arena, config, nullptr), Status::kOk);
  EXPECT_EQ(in_short->configure(pack, short_arena, config, nullptr), Status::kArenaFull);
  planners::MultiAgentRequest request;
  request.method = planners::MultiAgentMethod::kPrioritized;
  request.agents = 2;
  const float starts[4] = {1.0f, 1.0f, 6.0f, 6.0f}, goals[4] = {6.0f, 6.0f, 1.0f, 1.0f};
  request.starts = Span<const float>(starts, 4);
  request.goals = Span<const float>(goals, 4);
  request.single.link_k = request.search.link_k = in_exact->pack().meta().graph_k;
  request.search.link_max_cost = in_exact->pack().meta().graph_alpha;
  request.search.delta_m = 2.0f;  // >= check_delta_m, as xdtool eval --agents
  planners::MultiAgentStats stats;
  EXPECT_EQ(measured % kArenaSizingAlign, 0u);
  const size_t after_configure = exact_arena.high_water_bytes();
  EXPECT_EQ(in_exact->plan(request, Budget(), &stats), Status::kOk);
  EXPECT_EQ(exact_arena.high_water_bytes(), after_configure);
}

TEST(ArenaSizing, AWorkBufferTooSmallReportsTheShortfallAndAMisalignedOneIsRefused) {
  const std::vector<uint8_t> bytes = medium_pack();
  const ByteSpan pack(bytes.data(), bytes.size());
  AlignedBuffer small(1024);
  auto dry = std::make_unique<planners::Planner>();
  auto configure = [&](Arena& a) { return dry->configure(pack, a, planners::PlannerConfig(), nullptr); };
  size_t measured = 0;
  ArenaShortfall shortfall;
  EXPECT_EQ(measure_arena_bytes(small.memory.get(), small.size, configure, &measured, &shortfall),
            Status::kArenaFull);
  EXPECT_GT(shortfall.missing_bytes(), 0u);
  EXPECT_EQ(
      measure_arena_bytes(reinterpret_cast<uint8_t*>(small.memory.get()) + 4, 512, configure, &measured),
      Status::kInvalidArgument);
}

}  // namespace
}  // namespace xd
