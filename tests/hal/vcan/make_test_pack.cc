// Writes the synthetic open-square planner pack (tests/planners/synthetic_pack.h) to a file,
// for the HIL fault scenarios: they need a pack that exists without training.
// usage: xd_make_test_pack OUT.xdp
#include <stdio.h>

#include <vector>

#include "synthetic_pack.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: xd_make_test_pack OUT.xdp\n");
    return 2;
  }
  std::vector<uint8_t> bytes;
  const std::string err = xd::test::build_open_square_pack(&bytes);
  if (!err.empty()) {
    fprintf(stderr, "xd_make_test_pack: %s\n", err.c_str());
    return 1;
  }
  FILE* f = fopen(argv[1], "wb");
  if (f == nullptr || fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() || fclose(f) != 0) {
    fprintf(stderr, "xd_make_test_pack: cannot write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
