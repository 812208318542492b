// Dataset generators: counts, stitch goal distances, free space, recipes and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "xd/rtcore/hash.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/oracle.h"

namespace xd::sim {
namespace {

uint64_t dataset_hash(const Dataset& d) {
  uint64_t h = fnv1a64(d.observations.data(), d.observations.size() * sizeof(float));
  h = fnv1a64(d.actions.data(), d.actions.size() * sizeof(float), h);
  return fnv1a64(d.episode_ends.data(), d.episode_ends.size() * sizeof(uint32_t), h);
}

DatasetRecipe small(MazeKind maze, DatasetKind kind, uint32_t episodes) {
  DatasetRecipe r = ogbench_recipe(maze, kind);
  r.episodes = episodes;
  return r;
}

TEST(DatasetGen, OgbenchRecipes) {
  const DatasetRecipe stitch = ogbench_recipe(MazeKind::kGiant, DatasetKind::kStitch);
  EXPECT_EQ(stitch.episodes, 5000u);
  EXPECT_EQ(stitch.rows_per_episode, 201u);
  EXPECT_EQ(stitch.action_noise, 0.5f);
  EXPECT_EQ(ogbench_recipe(MazeKind::kGiant, DatasetKind::kNavigate).episodes, 500u);
  EXPECT_EQ(ogbench_recipe(MazeKind::kGiant, DatasetKind::kNavigate).rows_per_episode, 2001u);
  EXPECT_EQ(ogbench_recipe(MazeKind::kLarge, DatasetKind::kNavigate).episodes, 1000u);
  EXPECT_EQ(ogbench_recipe(MazeKind::kLarge, DatasetKind::kNavigate).rows_per_episode, 1001u);
  EXPECT_EQ(ogbench_recipe(MazeKind::kMedium, DatasetKind::kExplore).action_noise, 1.0f);
  EXPECT_EQ(ogbench_recipe(MazeKind::kMedium, DatasetKind::kExplore).rows_per_episode, 501u);
}

TEST(DatasetGen, CountsAndFreeSpaceForEveryMazeAndKind) {
  for (MazeKind maze : {MazeKind::kMedium, MazeKind::kLarge, MazeKind::kGiant}) {
    const MazeLayout& m = MazeLayout::get(maze);
    for (DatasetKind kind : {DatasetKind::kStitch, DatasetKind::kNavigate, DatasetKind::kExplore}) {
      const DatasetRecipe r = small(maze, kind, 20);
      Dataset d;
      ASSERT_EQ(generate_dataset(maze, r, 1, &d), Status::kOk);
      EXPECT_EQ(d.env, std::string("pointmaze-") + maze_kind_name(maze) + "-" + dataset_kind_name(kind));
      ASSERT_EQ(d.episodes(), 20u);
      ASSERT_EQ(d.rows(), 20u * r.rows_per_episode);
      for (size_t e = 0; e < d.episodes(); ++e) EXPECT_EQ(d.episode_end(e) - d.episode_begin(e), r.rows_per_episode);
      for (size_t row = 0; row < d.rows(); ++row) {
        const Vec2 xy{d.observation(row)[0], d.observation(row)[1]};
        ASSERT_GE(m.distance_to_walls_m(xy), kAgentRadius_m) << "row " << row;
        ASSERT_LE(std::fabs(d.actions[2 * row]), 1.0f);
        ASSERT_LE(std::fabs(d.actions[2 * row + 1]), 1.0f);
      }
      // Each row's next observation differs by at most 0.2 m per axis within an episode, plus
      // what contacts push back out (a point that first stopped at 0.700 m from a face is
      // pushed to ~0.71 m; at convex corners that push has a component along the motion:
      // measured at most 0.033 m per step over these datasets).
      float max_step = 0.0f;
      for (size_t e = 0; e < d.episodes(); ++e) {
        for (uint32_t row = d.episode_begin(e); row + 1 < d.episode_end(e); ++row) {
          max_step = std::fmax(max_step, std::fabs(d.observation(row + 1)[0] - d.observation(row)[0]));
          max_step = std::fmax(max_step, std::fabs(d.observation(row + 1)[1] - d.observation(row)[1]));
        }
      }
      EXPECT_LE(max_step, kActionScale_m + 0.05f) << d.env;
      std::printf("%s: largest per-axis step %.4f m\n", d.env.c_str(), max_step);
    }
  }
}

TEST(DatasetGen, StitchEpisodesEndFourCellsFromTheirStart) {
  // The oracle walks to a goal exactly 4 BFS cells away and hovers there: at the end of each
  // 201-row episode the point is in a cell 4 BFS steps from its start cell (or, for the rare
  // start cell without such a cell, where it started).
  const MazeLayout& g = MazeLayout::get(MazeKind::kGiant);
  Dataset d;
  ASSERT_EQ(generate_dataset(MazeKind::kGiant, small(MazeKind::kGiant, DatasetKind::kStitch, 300), 2, &d), Status::kOk);
  int at_four = 0;
  for (size_t e = 0; e < d.episodes(); ++e) {
    const float* first = d.observation(d.episode_begin(e));
    const float* last = d.observation(d.episode_end(e) - 1);
    const Cell start = MazeLayout::cell_of({first[0], first[1]});
    const Cell end = MazeLayout::cell_of({last[0], last[1]});
    const int dist = g.bfs_distance(start, end);
    EXPECT_LE(dist, 4) << "episode " << e;
    at_four += dist == 4 ? 1 : 0;
  }
  // Noise 0.5 over 100 hover steps rarely pushes the point out of the goal cell; measured
  // 300/300 with seed 2. Allow a few strays.
  EXPECT_GE(at_four, 285);
}

TEST(DatasetGen, NavigateReachesSeveralGoalsPerEpisode) {
  // 1001 steps at ~0.17 m/step cover ~170 m: a navigate episode must visit many vertex cells.
  Dataset d;
  ASSERT_EQ(generate_dataset(MazeKind::kLarge, small(MazeKind::kLarge, DatasetKind::kNavigate, 5), 3, &d), Status::kOk);
  for (size_t e = 0; e < d.episodes(); ++e) {
    std::vector<int> visited(12 * 9, 0);
    int distinct = 0;
    for (uint32_t row = d.episode_begin(e); row < d.episode_end(e); ++row) {
      const Cell c = MazeLayout::cell_of({d.observation(row)[0], d.observation(row)[1]});
      if (!visited[c.i * 12 + c.j]++) ++distinct;
    }
    EXPECT_GE(distinct, 10) << "episode " << e;
  }
}

TEST(DatasetGen, ExploreHoldsDirectionForTenSteps) {
  // With zero noise the action is the held unit direction: it changes only every 10 steps.
  DatasetRecipe r = small(MazeKind::kMedium, DatasetKind::kExplore, 3);
  r.action_noise = 0.0f;
  Dataset d;
  ASSERT_EQ(generate_dataset(MazeKind::kMedium, r, 4, &d), Status::kOk);
  for (size_t e = 0; e < d.episodes(); ++e) {
    for (uint32_t t = 1; t < r.rows_per_episode; ++t) {
      const uint32_t row = d.episode_begin(e) + t;
      const bool same = d.actions[2 * row] == d.actions[2 * row - 2] && d.actions[2 * row + 1] == d.actions[2 * row - 1];
      if (t % 10 != 0) {
        ASSERT_TRUE(same) << "row " << row;
      }
      const float n = std::hypot(d.actions[2 * row], d.actions[2 * row + 1]);
      ASSERT_NEAR(n, 1.0f, 1e-5f);
    }
  }
}

TEST(DatasetGen, SameSeedGivesBitIdenticalDatasets) {
  Dataset a, b, c;
  const DatasetRecipe r = small(MazeKind::kGiant, DatasetKind::kStitch, 50);
  ASSERT_EQ(generate_dataset(MazeKind::kGiant, r, 9, &a), Status::kOk);
  ASSERT_EQ(generate_dataset(MazeKind::kGiant, r, 9, &b), Status::kOk);
  ASSERT_EQ(generate_dataset(MazeKind::kGiant, r, 10, &c), Status::kOk);
  EXPECT_EQ(dataset_hash(a), dataset_hash(b));
  EXPECT_NE(dataset_hash(a), dataset_hash(c));
}

TEST(DatasetGen, RejectsBadRecipes) {
  Dataset d;
  DatasetRecipe r = ogbench_recipe(MazeKind::kMedium, DatasetKind::kStitch);
  r.episodes = 0;
  EXPECT_EQ(generate_dataset(MazeKind::kMedium, r, 1, &d), Status::kInvalidArgument);
  r.episodes = 1;
  r.action_noise = NAN;
  EXPECT_EQ(generate_dataset(MazeKind::kMedium, r, 1, &d), Status::kInvalidArgument);
  r.action_noise = 0.5f;
  r.rows_per_episode = 1u << 20;
  r.episodes = 1u << 12;
  EXPECT_EQ(generate_dataset(MazeKind::kMedium, r, 1, &d), Status::kOutOfRange);
}

}  // namespace
}  // namespace xd::sim
