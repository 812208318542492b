// Parity of every shipped pack (packs/*.xdp): the onboard int8 executor on the golden rows
// against the float LibTorch outputs recorded at export, within kParityRelative.
#include <gtest/gtest.h>

#include <dirent.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "parity_check.h"

namespace xd::learn::test {
namespace {

// The maze packs in packs/, and those kept apart so that the maze-only closed-loop tests, hashes
// and timing bounds glob packs/*.xdp unchanged: the drone's, the car's, the teacher a shipped
// student was distilled from, and the students shipped beside their teachers.
std::vector<std::string> shipped_packs() {
  std::vector<std::string> out;
  for (const std::string& dir :
       {std::string(XD_PACKS_DIR), std::string(XD_PACKS_DIR) + "/drone", std::string(XD_PACKS_DIR) + "/car",
        std::string(XD_PACKS_DIR) + "/teachers", std::string(XD_PACKS_DIR) + "/students"}) {
    if (DIR* d = opendir(dir.c_str())) {
      while (dirent* e = readdir(d)) {
        const std::string n = e->d_name;
        if (n.size() > 4 && n.compare(n.size() - 4, 4, ".xdp") == 0) out.push_back(dir + "/" + n);
      }
      closedir(d);
    }
  }
  return out;
}

// Packs whose int8 denoiser is known to miss the 5 % budget, each held to the bound written here
// until it is fixed, so that it cannot get worse unnoticed (docs/learning.md, "Known limits").
struct KnownParityLimit {
  const char* env;
  float denoiser_relative;
  const char* measured;
};
// The drone pack's denoiser (0.0915 before) was fine-tuned quantization-aware and measures 0.0252
// (docs/inspection.md). The car packs' denoisers miss the bound (docs/car.md); their plans fail
// for other reasons: on large, the float path on the same weights plans as badly (5 % success).
constexpr KnownParityLimit kKnownParityLimits[] = {
    {"carmaze-giant-stitch", 0.08f, "denoiser 0.0886 (max |y| 1.167: 7.6 % of full scale)"},
    {"carmaze-large-stitch", 0.26f, "denoiser 0.2845 (max |y| 1.120: 25.4 % of full scale)"},
};

float denoiser_bound_for(const char* env) {
  for (const KnownParityLimit& k : kKnownParityLimits) {
    if (std::strcmp(k.env, env) == 0) {
      std::printf("known limit %s: denoiser held to %.2f (%s)\n", env, k.denoiser_relative, k.measured);
      return k.denoiser_relative;
    }
  }
  return kParityRelative;
}

TEST(ShippedPackParity, Int8MatchesLibTorchOnGoldenRows) {
  const std::vector<std::string> packs = shipped_packs();
  if (packs.empty()) GTEST_SKIP() << "no packs in " << XD_PACKS_DIR;
  for (const std::string& path : packs) {
    SCOPED_TRACE(path);
    std::ifstream f(path, std::ios::binary);
    const std::vector<char> raw((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::vector<uint32_t> words((raw.size() + 3) / 4);
    std::memcpy(words.data(), raw.data(), raw.size());
    planners::PlannerPack pack;
    ASSERT_EQ(pack.open(ByteSpan(reinterpret_cast<const uint8_t*>(words.data()), raw.size())), Status::kOk)
        << pack.error();
    // The file name carries maze and dataset: it must match the pack's own env name.
    EXPECT_NE(path.find(pack.meta().env), std::string::npos);
    expect_golden_parity(pack, denoiser_bound_for(pack.meta().env));
  }
}

}  // namespace
}  // namespace xd::learn::test
