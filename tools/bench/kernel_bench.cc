#include "kernel_bench.h"

#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "xd/rtcore/nn/float_reference.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/random.h"

namespace xd::bench {
namespace {

// One square layer: batch 1 (a GEMV), or batch 16 (the rows of one batched DDIM step of the
// giant pack: the CFG pair x K = 8 segments).
struct Layer {
  Layer(int n, int batch)
      : dims{batch, n, n},
        x(static_cast<size_t>(n) * batch),
        w(static_cast<size_t>(n) * n),
        y(static_cast<size_t>(n) * batch),
        xf(x.size()),
        wf(w.size()),
        yf(y.size()),
        bias(n),
        mult(n, 1 << 30),
        shift(n, -9) {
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

void set_rate(benchmark::State& state, int n, int batch) {
  // 2 operations (multiply, add) per weight per row per call.
  state.counters["GOP/s"] =
      benchmark::Counter(2.0 * n * n * batch * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_fc_s8(benchmark::State& state, nn::KernelPath path) {
  if (!nn::kernel_path_available(path)) {
    state.SkipWithError("this CPU lacks the path");
    return;
  }
  const int n = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  Layer L(n, batch);
  if (nn::fully_connected_s8(L.dims, L.quant, L.x.data(), L.w.data(), L.bias.data(), L.y.data(), path) !=
      Status::kOk) {
    state.SkipWithError("the kernel refused the layer");
    return;
  }
  for (auto _ : state) {
    // Checked once above: the same arguments cannot fail in the timed loop.
    (void)nn::fully_connected_s8(L.dims, L.quant, L.x.data(), L.w.data(), L.bias.data(), L.y.data(), path);
    benchmark::DoNotOptimize(L.y.data());
    benchmark::ClobberMemory();
  }
  set_rate(state, n, batch);
}

void BM_fc_f32(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  Layer L(n, batch);
  if (nn::fully_connected_f32(L.dims, L.xf.data(), L.wf.data(), nullptr, nn::Activation::kNone,
                              L.yf.data()) != Status::kOk) {
    state.SkipWithError("the kernel refused the layer");
    return;
  }
  for (auto _ : state) {
    // Checked once above: the same arguments cannot fail in the timed loop.
    (void)nn::fully_connected_f32(L.dims, L.xf.data(), L.wf.data(), nullptr, nn::Activation::kNone,
                                  L.yf.data());
    benchmark::DoNotOptimize(L.yf.data());
    benchmark::ClobberMemory();
  }
  set_rate(state, n, batch);
}

// The single-core AVX-VNNI peak: 8 independent vpdpbusd chains on L1-resident data, nothing
// else (no loads beyond L1, no requantization): what no real kernel can beat.
__attribute__((target("avx2,avxvnni"))) int32_t vnni_peak_loop(const int8_t* data, int iterations) {
  __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
  const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(data));
  for (int i = 0; i < iterations; ++i) {
    const int8_t* p = data + (i & 15) * 256;
    a0 = _mm256_dpbusd_avx_epi32(a0, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
    a1 = _mm256_dpbusd_avx_epi32(a1, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 32)));
    a2 = _mm256_dpbusd_avx_epi32(a2, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 64)));
    a3 = _mm256_dpbusd_avx_epi32(a3, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 96)));
    a4 = _mm256_dpbusd_avx_epi32(a4, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 128)));
    a5 = _mm256_dpbusd_avx_epi32(a5, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 160)));
    a6 = _mm256_dpbusd_avx_epi32(a6, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 192)));
    a7 = _mm256_dpbusd_avx_epi32(a7, x, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 224)));
  }
  const __m256i s = _mm256_add_epi32(_mm256_add_epi32(_mm256_add_epi32(a0, a1), _mm256_add_epi32(a2, a3)),
                                     _mm256_add_epi32(_mm256_add_epi32(a4, a5), _mm256_add_epi32(a6, a7)));
  return _mm256_extract_epi32(s, 0);
}

void BM_vnni_peak(benchmark::State& state) {
  if (!nn::kernel_path_available(nn::KernelPath::kAvxVnni)) {
    state.SkipWithError("this CPU lacks AVX-VNNI");
    return;
  }
  std::vector<int8_t> data(16 * 256, 3);
  constexpr int kIterations = 4096;
  for (auto _ : state) benchmark::DoNotOptimize(vnni_peak_loop(data.data(), kIterations));
  // 8 vpdpbusd x 32 multiply-adds x 2 operations per iteration.
  state.counters["GOP/s"] =
      benchmark::Counter(kIterations * 8.0 * 32 * 2 * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

constexpr int kBatches[] = {1, 16};

void register_all() {
  for (int n : {256, 512}) {
    for (int batch : kBatches) {
      benchmark::RegisterBenchmark("fc_s8_reference", BM_fc_s8, nn::KernelPath::kReference)->Args({n, batch});
      benchmark::RegisterBenchmark("fc_s8_avx2", BM_fc_s8, nn::KernelPath::kAvx2)->Args({n, batch});
      benchmark::RegisterBenchmark("fc_s8_avx_vnni", BM_fc_s8, nn::KernelPath::kAvxVnni)->Args({n, batch});
      benchmark::RegisterBenchmark("fc_f32", BM_fc_f32)->Args({n, batch});
    }
  }
  benchmark::RegisterBenchmark("vnni_peak", BM_vnni_peak);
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
    std::printf("\nint8 kernels vs the float path (AVX2+FMA where the CPU has it, else Eigen), same run;\n");
    std::printf("ratio > 1: int8 is faster\n");
    std::printf("%-14s %-12s %10s %12s\n", "layer x batch", "path", "GOP/s", "vs float");
    for (int n : {256, 512}) {
      for (int batch : kBatches) {
        const std::string suffix = "/" + std::to_string(n) + "/" + std::to_string(batch);
        const double f = lookup("fc_f32" + suffix);
        for (const char* path : {"fc_s8_reference", "fc_s8_avx2", "fc_s8_avx_vnni", "fc_f32"}) {
          const double g = lookup(path + suffix);
          if (g <= 0) continue;
          std::printf("%dx%d x %-4d %-16s %8.2f %10.2fx\n", n, n, batch, path + 3, g, f > 0 ? g / f : 0.0);
        }
      }
    }
    const double peak = lookup("vnni_peak"), batched = lookup("fc_s8_avx_vnni/256/16");
    if (peak > 0 && batched > 0) {
      std::printf(
          "AVX-VNNI peak (8 vpdpbusd chains, L1 data) %.1f GOP/s; the kernel at 256x256 x 16: %.0f %% of "
          "it\n",
          peak, 100.0 * batched / peak);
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
