#include "kernel_bench.h"

int main(int argc, char** argv) { return xd::bench::run_kernel_benchmarks(argc, argv); }
