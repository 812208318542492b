// Google Benchmark of one denoiser forward pass on the real shape (174 -> 256, 3 residual
// blocks of 256, -> 80), int8 vs float path, batch 1 and 2 (a CFG pair). Random weights: the
// cost does not depend on their values. Run: build/<dir>/tests/learn/learn_denoiser_bench
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "pack_test_util.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/planners/planner_pack.h"

namespace {

using namespace xd;
constexpr planners::denoiser::Layout kMaze = planners::denoiser::layout_for(2);

// The fixture cannot go on without its pack and network: stop with the reason.
void require(Status status, const char* what) {
  if (status == Status::kOk) return;
  std::fprintf(stderr, "denoiser_bench: %s failed: %s\n", what, status_name(status));
  std::abort();
}

struct Fixture {
  Fixture() {
    const sim::Dataset data = learn::make_corridor_dataset(40, 200, 1);
    learn::PackInputs in = learn::test::make_pack_inputs(data, 7, true);
    in.denoiser = learn::make_residual_mlp_shape(kMaze.input_dim, 256, 3, kMaze.output_dim);
    learn::test::randomize(&in.denoiser, 3, 1.0f);
    learn::test::set_float_golden(&in.denoiser, in.denoiser_calibration, 8);
    std::vector<uint8_t> bytes;
    const std::string built = learn::build_pack(in, &bytes, nullptr);
    if (!built.empty()) {
      std::fprintf(stderr, "denoiser_bench: build_pack failed: %s\n", built.c_str());
      std::abort();
    }
    pack_bytes = std::make_unique<learn::test::AlignedBytes>(bytes);
    require(pack.open(pack_bytes->span()), "pack open");
    buf.resize(1 << 22);
    arena = std::make_unique<Arena>(buf.data(), buf.size());
    require(mlp.configure(pack.denoiser_network(), *arena, 2), "denoiser configure");
    require(pack.golden(1, &golden), "golden record 1");
  }
  std::unique_ptr<learn::test::AlignedBytes> pack_bytes;
  planners::PlannerPack pack;
  std::vector<uint8_t> buf;
  std::unique_ptr<Arena> arena;
  planners::QuantizedMlp mlp;
  planners::GoldenRecord golden;
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_denoiser(benchmark::State& state, planners::Precision precision) {
  Fixture& f = fixture();
  const uint32_t batch = static_cast<uint32_t>(state.range(0));
  float out[2 * kMaze.output_dim];
  if (f.mlp.run(f.golden.input.data(), out, batch, precision) != Status::kOk) {
    state.SkipWithError("the denoiser refused the batch");
    return;
  }
  for (auto _ : state) {
    (void)f.mlp.run(f.golden.input.data(), out, batch, precision);  // checked above, same arguments
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK_CAPTURE(BM_denoiser, int8, planners::Precision::kInt8)->Arg(1)->Arg(2);
BENCHMARK_CAPTURE(BM_denoiser, float, planners::Precision::kFloat)->Arg(1)->Arg(2);

}  // namespace

BENCHMARK_MAIN();
