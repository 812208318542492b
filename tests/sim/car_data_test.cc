// Car datasets: layout, limits, statistics and bit-identical reruns.
#include "xd/sim/car_data.h"

#include <gtest/gtest.h>

#include <cmath>

#include "xd/rtcore/hash.h"
#include "xd/sim/car_footprint.h"
#include "xd/sim/dataset_io.h"

namespace xd::sim {
namespace {

uint64_t dataset_hash(const Dataset& d) {
  uint64_t h = fnv1a64(d.observations.data(), d.observations.size() * sizeof(float));
  h = fnv1a64(d.actions.data(), d.actions.size() * sizeof(float), h);
  return fnv1a64(d.episode_ends.data(), d.episode_ends.size() * sizeof(uint32_t), h);
}

void expect_valid_car_rows(const Dataset& d, MazeKind maze) {
  const planners::CarModel m;
  std::string error;
  ASSERT_EQ(validate_dataset(d, &error), Status::kOk) << error;
  EXPECT_EQ(d.observation_dim, planners::kCarStateDim);
  EXPECT_EQ(d.action_dim, 2u);
  for (size_t r = 0; r < d.rows(); ++r) {
    const float* s = d.observation(r);
    EXPECT_NEAR(s[2] * s[2] + s[3] * s[3], 1.0f, 1e-5);
    EXPECT_GE(s[4], m.min_speed_mps);
    EXPECT_LE(s[4], m.max_speed_mps);
    const float* a = &d.actions[2 * r];
    EXPECT_LE(std::fabs(a[0]), m.max_accel_mps2);
    EXPECT_LE(std::fabs(a[1]), m.max_steer_rad);
    // Kept rollouts never touched a wall: the body is off every wall (Box2D's 2 cm skin aside).
    EXPECT_FALSE(
        car_hits_walls(MazeLayout::get(maze), m, CarPose{s[0], s[1], std::atan2(s[3], s[2])}, -0.01));
  }
}

TEST(CarData, StitchRowsAreCarStatesAndRerunsAreBitIdentical) {
  CarDatasetRecipe recipe = car_recipe(DatasetKind::kStitch);
  recipe.episodes = 6;
  Dataset a, b;
  CarDatasetStats stats;
  ASSERT_EQ(generate_car_dataset(MazeKind::kLarge, recipe, 5, &a, &stats), Status::kOk);
  ASSERT_EQ(generate_car_dataset(MazeKind::kLarge, recipe, 5, &b, nullptr), Status::kOk);
  EXPECT_EQ(dataset_hash(a), dataset_hash(b));
  EXPECT_EQ(a.env, "carmaze-large-stitch");
  ASSERT_EQ(a.episodes(), 6u);
  EXPECT_EQ(a.rows(), 6u * 201u);
  expect_valid_car_rows(a, MazeKind::kLarge);
  EXPECT_EQ(stats.episodes, 6u);
  EXPECT_EQ(stats.rows, a.rows());
  EXPECT_GT(stats.speed_sum_mps, 0.0);
  EXPECT_GT(stats.reached, 0u);
  Dataset c;
  ASSERT_EQ(generate_car_dataset(MazeKind::kLarge, recipe, 6, &c, nullptr), Status::kOk);
  EXPECT_NE(dataset_hash(a), dataset_hash(c));
  // Both file formats keep it.
  for (DatasetFormat format : {DatasetFormat::kXdds, DatasetFormat::kNpz}) {
    std::vector<uint8_t> bytes;
    std::string error;
    ASSERT_EQ(format == DatasetFormat::kXdds ? encode_xdds(a, &bytes, &error) : encode_npz(a, &bytes, &error),
              Status::kOk);
    Dataset back;
    ASSERT_EQ(decode_dataset(ByteSpan(bytes.data(), bytes.size()), &back, &error), Status::kOk) << error;
    EXPECT_EQ(dataset_hash(back), dataset_hash(a));
  }
}

TEST(CarData, ExploreDrivesBothWaysWithoutContact) {
  CarDatasetRecipe recipe = car_recipe(DatasetKind::kExplore);
  recipe.episodes = 3;
  Dataset d;
  CarDatasetStats stats;
  ASSERT_EQ(generate_car_dataset(MazeKind::kMedium, recipe, 2, &d, &stats), Status::kOk);
  EXPECT_EQ(d.env, "carmaze-medium-explore");
  EXPECT_EQ(d.rows(), 3u * 501u);
  expect_valid_car_rows(d, MazeKind::kMedium);
  EXPECT_GT(stats.reversing_rows, 0u);
  EXPECT_LT(stats.reversing_rows, stats.rows / 2);
}

TEST(CarData, BadRecipesAreRefused) {
  Dataset d;
  CarDatasetRecipe recipe = car_recipe(DatasetKind::kNavigate);
  EXPECT_EQ(generate_car_dataset(MazeKind::kLarge, recipe, 1, &d, nullptr), Status::kInvalidArgument);
  recipe = car_recipe(DatasetKind::kStitch);
  recipe.steer_noise_rad = NAN;
  EXPECT_EQ(generate_car_dataset(MazeKind::kLarge, recipe, 1, &d, nullptr), Status::kInvalidArgument);
  recipe = car_recipe(DatasetKind::kStitch);
  recipe.episodes = 0;
  EXPECT_EQ(generate_car_dataset(MazeKind::kLarge, recipe, 1, &d, nullptr), Status::kInvalidArgument);
}

}  // namespace
}  // namespace xd::sim
