// Google Benchmarks of the int8 fully-connected kernel (reference and AVX2 paths) against the
// float Eigen path, at 256x256 and 512x512. run_kernel_benchmarks() runs them and then prints
// GOP/s and the int8/float speed ratio of each layer size, all measured in the same run.
#pragma once

namespace xd::bench {

// argc/argv are Google Benchmark flags (e.g. --benchmark_min_time=0.2). Returns 0 on success.
int run_kernel_benchmarks(int argc, char** argv);

}  // namespace xd::bench
