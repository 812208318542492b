// Google Benchmarks of the int8 fully-connected kernel (reference, AVX2, AVX-VNNI paths) against
// the float path (AVX2+FMA where the CPU has it), at 256x256 and 512x512, batch 1 and 16 (one
// batched DDIM step of the giant pack), and the single-core AVX-VNNI peak. run_kernel_benchmarks()
// runs them and then prints GOP/s, the int8/float ratio and the kernel's share of the peak, all
// measured in the same run. x86-64 only.
#pragma once

namespace xd::bench {

// argc/argv are Google Benchmark flags (e.g. --benchmark_min_time=0.2). Returns 0 on success.
int run_kernel_benchmarks(int argc, char** argv);

}  // namespace xd::bench
