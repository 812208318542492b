#include "kernel_bench.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "xd/rtcore/nn/float_reference.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/random.h"

namespace xd::bench {
namespace {

// One square layer, batch 1 (GEMV): the shape of a per-segment denoiser layer.
struct Layer {
  explicit Layer(int n) : dims{1, n, n}, x(n), w(static_cast<size_t>(n) * n), y(n), xf(n), wf(w.size()), yf(n),
                          bias(n), mult(n, 1 << 30), shift(n, -9) {
    Pcg32 rng(static_cast<uint64_t>(n));
    for (auto& v : x) v = static_cast<int8_t>(rng.next_u32());
    for (auto& v : w) v = static_cast<int8_t>(rng.next_u32());
    for (size_t i = 0; i < w.size(); ++i) wf[i] = w[i] / 128.0f;
    for (size_t i = 0; i < x.size(); ++i) xf[i] = x[i] / 128.0f;
    sums.resize(n);
    nn::weight_sums_s8(w.data(), n, n, sums.data());  // once per layer, as a planner does at configure
    quant = nn::FcQuant{5, 0, -128, 127, mult.data(), shift.data(), sums.data()};
  }
  nn::FcDims dims;
  std::vector<int8_t> x, w, y;
  std::vector<float> xf, wf, yf;
  std::vector<int32_t> bias, mult, shift, sums;
  nn::FcQuant quant;
};

void set_rate(benchmark::State& state, int n) {
  // 2 operations (multiply, add) per weight per call.
  state.counters["GOP/s"] = benchmark::Counter(2.0 * n * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_fc_s8(benchmark::State& state, nn::KernelPath path) {
  if (!nn::kernel_path_available(path)) {
    state.SkipWithError("this CPU lacks the path");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  Layer L(n);
  for (auto _ : state) {
    nn::fully_connected_s8(L.dims, L.quant, L.x.data(), L.w.data(), L.bias.data(), L.y.data(), path);
    benchmark::DoNotOptimize(L.y.data());
    benchmark::ClobberMemory();
  }
  set_rate(state, n);
}

void BM_fc_f32(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Layer L(n);
  for (auto _ : state) {
    nn::fully_connected_f32(L.dims, L.xf.data(), L.wf.data(), nullptr, nn::Activation::kNone, L.yf.data());
    benchmark::DoNotOptimize(L.yf.data());
    benchmark::ClobberMemory();
  }
  set_rate(state, n);
}

void register_all() {
  for (int n : {256, 512}) {
    benchmark::RegisterBenchmark("fc_s8_reference", BM_fc_s8, nn::KernelPath::kReference)->Arg(n);
    benchmark::RegisterBenchmark("fc_s8_avx2", BM_fc_s8, nn::KernelPath::kAvx2)->Arg(n);
    benchmark::RegisterBenchmark("fc_s8_avx_vnni", BM_fc_s8, nn::KernelPath::kAvxVnni)->Arg(n);
    benchmark::RegisterBenchmark("fc_f32_eigen", BM_fc_f32)->Arg(n);
  }
}

// Prints the usual table, remembers each GOP/s, and adds the ratio table at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred || run.run_type != Run::RT_Iteration) continue;
      const auto it = run.counters.find("GOP/s");
      if (it != run.counters.end()) gops_[run.benchmark_name()] = it->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nint8 kernels vs the float Eigen path (same run; ratio > 1: int8 is faster)\n");
    std::printf("%-8s %-12s %10s %12s\n", "layer", "path", "GOP/s", "vs float");
    for (int n : {256, 512}) {
      const std::string suffix = "/" + std::to_string(n);
      const double f = lookup("fc_f32_eigen" + suffix);
      for (const char* path : {"fc_s8_reference", "fc_s8_avx2", "fc_s8_avx_vnni", "fc_f32_eigen"}) {
        const double g = lookup(path + suffix);
        if (g <= 0) continue;
        std::printf("%dx%-4d %-16s %8.2f %10.2fx\n", n, n, path + 3, g, f > 0 ? g / f : 0.0);
      }
    }
  }

 private:
  double lookup(const std::string& name) const {
    const auto it = gops_.find(name);
    return it == gops_.end() ? 0.0 : it->second;
  }
  std::map<std::string, double> gops_;
};

}  // namespace

int run_kernel_benchmarks(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

}  // namespace xd::bench
