#include <cstdio>
#include <cstring>

#include "commands.h"
#include "kernel_bench.h"

namespace xd::tool {

int run_bench(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--help") == 0) {
    std::printf(
        "usage: xdtool bench [google-benchmark flags]\n\n"
        "Runs the int8 fully-connected kernels (reference, AVX2, AVX-VNNI) and the float path\n"
        "(AVX2+FMA) on 256x256 and 512x512 layers at batch 1 and 16 on one core, and the AVX-VNNI\n"
        "peak, then prints GOP/s, the int8/float ratios and the kernel's share of the peak, all\n"
        "measured in the same run. Example: xdtool bench --benchmark_min_time=0.5\n\n"
        "usage: xdtool bench --pack FILE [--repeats N] [--cd-candidates N]\n\n"
        "Plans the 5 OGBench tasks with the onboard planner on one core and prints each stage's\n"
        "latency (validate, insert, search, waypoints, denoise, total) as p50/p99/max, the\n"
        "float/int8 (float on dequantized int8 weights when the pack has none) and\n"
        "cd(N=40)/xdiffuser(N=1) time ratios, the memory the pack needs, and the route search\n"
        "against Boost Graph Library's Dijkstra on the same graph and queries.\n");
    return 0;
  }
#if defined(XD_TOOL_EVAL)
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--pack") == 0) return run_plan_bench(argc, argv);
  }
#endif
  return bench::run_kernel_benchmarks(argc, argv);
}

}  // namespace xd::tool
