#include <cstdio>
#include <cstring>

#include "commands.h"
#include "kernel_bench.h"

namespace xd::tool {

int run_bench(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--help") == 0) {
    std::printf(
        "usage: xdtool bench [google-benchmark flags]\n\n"
        "Runs the int8 fully-connected kernels (reference, AVX2) and the float Eigen path on\n"
        "256x256 and 512x512 layers on one core, then prints GOP/s and the int8/float ratios\n"
        "measured in the same run. Example: xdtool bench --benchmark_min_time=0.5\n");
    return 0;
  }
  return bench::run_kernel_benchmarks(argc, argv);
}

}  // namespace xd::tool
