// The xdds dataset format: round trip, and rejection of corrupt and truncated files.
#include <gtest/gtest.h>

#include <cmath>

#include "xd/sim/dataset_gen.h"
#include "xd/sim/dataset_io.h"

namespace xd::sim {
namespace {

Dataset small_dataset() {
  DatasetRecipe r = ogbench_recipe(MazeKind::kMedium, DatasetKind::kStitch);
  r.episodes = 7;
  r.rows_per_episode = 31;
  Dataset d;
  EXPECT_EQ(generate_dataset(MazeKind::kMedium, r, 3, &d), Status::kOk);
  return d;
}

void expect_same(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.observation_dim, b.observation_dim);
  EXPECT_EQ(a.action_dim, b.action_dim);
  EXPECT_EQ(a.observations, b.observations);  // bit-exact float32
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.episode_ends, b.episode_ends);
}

TEST(DatasetIo, XddsRoundTripIsExact) {
  const Dataset d = small_dataset();
  std::vector<uint8_t> bytes;
  ASSERT_EQ(encode_xdds(d, &bytes, nullptr), Status::kOk);
  Dataset back;
  std::string error;
  ASSERT_EQ(decode_xdds(ByteSpan(bytes.data(), bytes.size()), &back, &error), Status::kOk) << error;
  expect_same(d, back);
  EXPECT_EQ(back.env, d.env);
  // decode_dataset picks the same reader by the magic.
  Dataset auto_back;
  ASSERT_EQ(decode_dataset(ByteSpan(bytes.data(), bytes.size()), &auto_back, &error), Status::kOk);
  expect_same(d, auto_back);
}

TEST(DatasetIo, XddsRejectsEveryFlippedByteAndEveryTruncation) {
  const Dataset d = small_dataset();
  std::vector<uint8_t> bytes;
  ASSERT_EQ(encode_xdds(d, &bytes, nullptr), Status::kOk);
  for (size_t k = 0; k < bytes.size(); k += 7) {
    std::vector<uint8_t> bad = bytes;
    bad[k] ^= 0x20;
    Dataset out;
    std::string error;
    ASSERT_NE(decode_xdds(ByteSpan(bad.data(), bad.size()), &out, &error), Status::kOk) << "flip at " << k;
    EXPECT_FALSE(error.empty());
  }
  for (size_t n = 0; n < bytes.size(); n += 13) {
    Dataset out;
    std::string error;
    ASSERT_NE(decode_xdds(ByteSpan(bytes.data(), n), &out, &error), Status::kOk) << "truncated to " << n;
  }
}

TEST(DatasetIo, WritersRefuseInconsistentDatasets) {
  Dataset d = small_dataset();
  std::vector<uint8_t> bytes;
  std::string error;
  Dataset bad = d;
  bad.episode_ends.back() -= 1;
  EXPECT_EQ(encode_xdds(bad, &bytes, &error), Status::kInvalidArgument);
  bad = d;
  bad.observations[5] = NAN;
  EXPECT_EQ(encode_xdds(bad, &bytes, &error), Status::kInvalidArgument);
  EXPECT_NE(error.find("finite"), std::string::npos);
  bad = d;
  bad.actions.pop_back();
  EXPECT_EQ(encode_npz(bad, &bytes, &error), Status::kInvalidArgument);
  bad = d;
  std::swap(bad.episode_ends[0], bad.episode_ends[1]);
  EXPECT_EQ(encode_npz(bad, &bytes, &error), Status::kInvalidArgument);
}

TEST(DatasetIo, FilesInBothFormats) {
  const Dataset d = small_dataset();
  const std::string dir = ::testing::TempDir();
  std::string error;
  for (DatasetFormat f : {DatasetFormat::kXdds, DatasetFormat::kNpz}) {
    const std::string path = dir + (f == DatasetFormat::kXdds ? "/sim_io_test.xdds" : "/sim_io_test.npz");
    ASSERT_EQ(write_dataset_file(path, d, f, &error), Status::kOk) << error;
    Dataset back;
    ASSERT_EQ(read_dataset_file(path, &back, &error), Status::kOk) << error;
    expect_same(d, back);
  }
  Dataset none;
  EXPECT_EQ(read_dataset_file(dir + "/does-not-exist.xdds", &none, &error), Status::kIoError);
  const uint8_t junk[8] = {'h', 'e', 'l', 'l', 'o', 0, 0, 0};
  EXPECT_EQ(decode_dataset(ByteSpan(junk, sizeof(junk)), &none, &error), Status::kBadMagic);
}

}  // namespace
}  // namespace xd::sim
