// The float comparison path on a shipped pack without float weights: QuantizedMlp dequantizes
// the int8 weights at configure (PlannerConfig::float_from_int8), so Precision::kFloat runs the
// same networks in float. Checked against the pack's golden LibTorch outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "alloc_counter.h"
#include "shipped_planner.h"

namespace xd::planners {
namespace {

TEST(DequantizedFloatPath, IsTheInt8NetworkInFloatAndCloserToTheGoldenOutputs) {
  const std::vector<uint8_t> bytes = test::read_shipped_pack("pointmaze-medium-stitch.xdp");
  PlannerPack pack;
  ASSERT_EQ(pack.open(ByteSpan(bytes.data(), bytes.size())), Status::kOk);
  ASSERT_FALSE(pack.denoiser_info().has_float_weights) << "this test is about packs without float weights";
  for (uint32_t r = 0; r < pack.golden_count(); ++r) {
    GoldenRecord g;
    ASSERT_EQ(pack.golden(r, &g), Status::kOk);
    const ByteSpan section = g.network == kSectionTdr ? pack.tdr_network() : pack.denoiser_network();
    size_t need = 0, need_plain = 0;
    ASSERT_EQ(QuantizedMlp::arena_bytes(section, g.batch, &need, true), Status::kOk);
    ASSERT_EQ(QuantizedMlp::arena_bytes(section, g.batch, &need_plain), Status::kOk);
    EXPECT_GE(
        need - need_plain,
        sizeof(float) * (g.network == kSectionTdr ? pack.tdr_info() : pack.denoiser_info()).parameter_count);
    std::vector<uint8_t> buf(need);
    Arena arena(buf.data(), buf.size());
    QuantizedMlp mlp, plain;
    ASSERT_EQ(mlp.configure(section, arena, g.batch, true), Status::kOk);
    EXPECT_TRUE(mlp.has_float_path());
    std::vector<uint8_t> buf2(need_plain);
    Arena arena2(buf2.data(), buf2.size());
    ASSERT_EQ(plain.configure(section, arena2, g.batch), Status::kOk);
    std::vector<float> q(g.float_output.size()), f(g.float_output.size());
    EXPECT_EQ(plain.run(g.input.data(), f.data(), g.batch, Precision::kFloat), Status::kUnsupported);
    {
      test::AllocCounter counter;
      ASSERT_EQ(mlp.run(g.input.data(), q.data(), g.batch), Status::kOk);
      ASSERT_EQ(mlp.run(g.input.data(), f.data(), g.batch, Precision::kFloat), Status::kOk);
      EXPECT_EQ(counter.allocations(), 0u);
    }
    float err_q = 0, err_f = 0;
    for (size_t i = 0; i < q.size(); ++i) {
      err_q = std::fmax(err_q, std::fabs(q[i] - g.float_output[i]));
      err_f = std::fmax(err_f, std::fabs(f[i] - g.float_output[i]));
    }
    // Only the weights are quantized in the float run (activations stay float): its error
    // against LibTorch's float model is below the full int8 path's.
    EXPECT_LT(err_f, err_q) << "record " << r;
    EXPECT_GT(err_f, 0.0f) << "record " << r << ": dequantized weights cannot be exact";
  }
}

TEST(DequantizedFloatPath, ThePlannerPlansInFloatWithinItsArena) {
  PlannerConfig config;
  config.max_candidates = 1;
  config.float_from_int8 = true;
  test::ShippedPlanner p;
  ASSERT_EQ(p.open("pointmaze-medium-stitch.xdp", config), Status::kOk);
  PlanRequest r = p.request(0.0f, 0.0f, 20.0f, 20.0f);  // OGBench medium task 1: (1, 1) -> (6, 6)
  r.precision = Precision::kFloat;
  Plan plan;
  ASSERT_EQ(p.planner.plan(r, Budget{}, &plan), Status::kOk);
  EXPECT_EQ(plan.outcome, PlanOutcome::kExact);
  EXPECT_GT(plan.steps, 1u);
  EXPECT_LE(p.arena->high_water_bytes(), p.arena_bytes);
}

}  // namespace
}  // namespace xd::planners
