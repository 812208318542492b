// Writes the planner-pack fuzzer's seed packs, made by the real exporter (synthetic_pack.h):
// mostly packs of a few KB (a handful of vertices, a narrow denoiser, a short schedule, two
// golden rows), on which one input (open, arena_bytes, configure, three plans) costs well under
// a millisecond, so that the fuzzer makes thousands of executions per second; one mid-size pack
// (32 vertices, the one-layer denoiser, 38 KB) keeps a bigger network and graph in the corpus.
// The committed seeds (tests/fuzz/corpus/fuzz_planner_pack/synthetic-*.xdp) are checked against
// this output by the CTest test fuzz_pack_seeds_current.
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
    xd::test::BoxPackSize size;
    std::vector<uint32_t> student_timesteps;  // non-empty: a distilled student of that pack
  };
  // The planar maze shape and the drone's 6-D (p, v) shape; 1 to 3 segments; a teacher and a
  // student (fixed schedule, guidance folded).
  const xd::test::BoxPackSize tiny{4, 2};
  const Seed seeds[] = {{"synthetic-v6-k1-d2-tiny.xdp", 6, 1, 2, 4, tiny, {}},
                        {"synthetic-v8-k3-d2-tiny.xdp", 8, 3, 2, 8, tiny, {}},
                        {"synthetic-v8-k2-d6-tiny.xdp", 8, 2, 6, 4, tiny, {}},
                        {"synthetic-v6-k2-d2-tiny-student.xdp", 6, 2, 2, 8, tiny, {6, 2}},
                        {"synthetic-v32-k3-d2.xdp", 32, 3, 2, 20, {}, {}}};
  for (const Seed& s : seeds) {
    std::vector<uint8_t> bytes;
    std::string err =
        xd::test::build_open_box_pack(&bytes, s.vertices, s.segments, s.state_dim, s.diffusion_steps, s.size);
    if (err.empty() && !s.student_timesteps.empty()) {
      std::vector<uint8_t> teacher;
      teacher.swap(bytes);
      err = xd::test::build_student_pack_from(teacher, &bytes, s.student_timesteps);
    }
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
