// Writes the planner-pack fuzzer's seed packs: small synthetic packs made by the real exporter
// (synthetic_pack.h), 35-160 KB each, so that the fuzzer runs configure() and plan() hundreds
// of times per second instead of about once per second on a 1.5 MB shipped pack. The committed seeds
// (tests/fuzz/corpus/fuzz_planner_pack/synthetic-*.xdp) are checked against this output by the
// CTest test fuzz_pack_seeds_current.
//   usage: xd_fuzz_pack_seeds OUT_DIR
#include <cstdio>
#include <string>
#include <vector>

#include "synthetic_pack.h"
#include "xd/host/atomic_file.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: xd_fuzz_pack_seeds OUT_DIR\n");
    return 2;
  }
  struct Seed {
    const char* name;
    uint32_t vertices, segments, state_dim, diffusion_steps;
  };
  // The planar maze shape and the drone's 6-D (p, v) shape; 1 to 3 segments.
  const Seed seeds[] = {{"synthetic-v16-k1-d2.xdp", 16, 1, 2, 16},
                        {"synthetic-v32-k3-d2.xdp", 32, 3, 2, 20},
                        {"synthetic-v24-k2-d6.xdp", 24, 2, 6, 16}};
  for (const Seed& s : seeds) {
    std::vector<uint8_t> bytes;
    std::string err =
        xd::test::build_open_box_pack(&bytes, s.vertices, s.segments, s.state_dim, s.diffusion_steps);
    if (err.empty())
      err = xd::host::write_file_atomically(std::string(argv[1]) + "/" + s.name, bytes.data(), bytes.size());
    if (!err.empty()) {
      std::fprintf(stderr, "xd_fuzz_pack_seeds: %s: %s\n", s.name, err.c_str());
      return 1;
    }
    std::printf("%s: %zu bytes\n", s.name, bytes.size());
  }
  return 0;
}
