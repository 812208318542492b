// Every shipped pack, closed loop in the Box2D maze: the five OGBench tasks of its maze (one
// fixed noisy draw each) must be reached with the full XDiffuser method, with no heap inside
// plan(), and the same inputs must give the same plan bits. A functional test, not a timing one.
#include <gtest/gtest.h>

#include <cstdio>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "closed_loop.h"
#include "eval_common.h"
#include "xd/hal/posix_clock.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"
#include "xd/sim/tasks.h"

namespace xd {
namespace {

std::vector<std::string> shipped_packs() {
  std::vector<std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(XD_PACK_DIR)) {
    if (entry.path().extension() == ".xdp") out.push_back(entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// packs/known_limits.tsv: "<pack name>\t<reason>" for packs known not to reach goals yet.
std::string known_limit(const std::string& pack_path) {
  const std::string name = std::filesystem::path(pack_path).stem().string();
  std::ifstream in(std::string(XD_PACK_DIR) + "/known_limits.tsv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t tab = line.find('\t');
    if (tab != std::string::npos && line.substr(0, tab) == name) return line.substr(tab + 1);
  }
  return "";
}

class ShippedPack : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedPack, ReachesTheGoalOnTheFiveTasksWithoutHeap) {
  const std::string limit = known_limit(GetParam());
  if (!limit.empty()) GTEST_SKIP() << "known limit (packs/known_limits.tsv): " << limit;
  hal::PosixClock clock;
  eval::LoadedPlanner loaded;
  ASSERT_EQ(eval::load_planner(GetParam(), planners::PlannerConfig{}, &clock, &loaded), "");
  const sim::MazeLayout& layout = sim::MazeLayout::get(loaded.maze);
  eval::EpisodeConfig config;
  config.request.link_k = loaded.planner.pack().meta().graph_k;
  const bool giant = loaded.maze == sim::MazeKind::kGiant;
  config.follower.max_replans = giant ? 10 : 0;
  // Every pack must reach all five. (Giant allowed one miss while its packs measured 96.6 % over
  // 2000 episodes; with route blocks, planners/edge_blocks.h, both giant packs reach 100 %.)
  const int misses_allowed = 0;
  int misses = 0;
  for (int task = 1; task <= sim::kTaskCount; ++task) {
    Pcg32 rng(task, 0x7e57);
    sim::Problem problem;
    ASSERT_EQ(sim::sample_task_problem(loaded.maze, task, rng, &problem), Status::kOk);
    config.request.seed = static_cast<uint64_t>(task);
    const eval::EpisodeResult r = eval::run_episode(loaded.planner, layout, problem, config, clock);
    EXPECT_EQ(r.error, "");
    if (!r.success) {
      ++misses;
      std::printf("%s task %d missed: first plan %s, %u replans\n", GetParam().c_str(), task,
                  planners::plan_outcome_name(r.first_outcome), r.replans);
    }
    EXPECT_EQ(r.heap_allocations, 0u) << "plan() allocated";
  }
  EXPECT_LE(misses, misses_allowed) << GetParam() << ": " << misses << " of " << sim::kTaskCount
                                    << " tasks missed";
}

TEST_P(ShippedPack, SameInputsAndSeedGiveTheSamePlanBits) {
  eval::LoadedPlanner loaded;
  ASSERT_EQ(eval::load_planner(GetParam(), planners::PlannerConfig{}, nullptr, &loaded), "");
  Pcg32 rng(1, 0x7e57);
  sim::Problem problem;
  ASSERT_EQ(sim::sample_task_problem(loaded.maze, 1, rng, &problem), Status::kOk);
  planners::PlanRequest request;
  request.link_k = loaded.planner.pack().meta().graph_k;
  request.start[0] = problem.start.x;
  request.start[1] = problem.start.y;
  request.goal[0] = problem.goal.x;
  request.goal[1] = problem.goal.y;
  uint64_t hashes[2];
  for (uint64_t& h : hashes) {
    planners::Plan plan;
    ASSERT_EQ(loaded.planner.plan(request, Budget{}, &plan), Status::kOk);
    ASSERT_GT(plan.steps, 0u);
    h = fnv1a64(plan.states.data(), plan.states.size_bytes());
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  request.seed = 99;  // a trained denoiser reads its noisy input: another seed, another plan
  planners::Plan plan;
  ASSERT_EQ(loaded.planner.plan(request, Budget{}, &plan), Status::kOk);
  EXPECT_NE(fnv1a64(plan.states.data(), plan.states.size_bytes()), hashes[0]);
}

INSTANTIATE_TEST_SUITE_P(Packs, ShippedPack, ::testing::ValuesIn(shipped_packs()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string name = std::filesystem::path(param_info.param).stem().string();
                           for (char& c : name) {
                             if (c == '-') c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace xd
