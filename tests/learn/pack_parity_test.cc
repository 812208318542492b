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

// The maze packs in packs/, the drone pack in packs/drone/ (kept apart so the maze-only
// closed-loop tests, hashes and timing bounds glob packs/*.xdp unchanged).
std::vector<std::string> shipped_packs() {
  std::vector<std::string> out;
  for (const std::string& dir : {std::string(XD_PACKS_DIR), std::string(XD_PACKS_DIR) + "/drone"}) {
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
    expect_golden_parity(pack);
  }
}

}  // namespace
}  // namespace xd::learn::test
