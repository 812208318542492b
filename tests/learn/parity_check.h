// The parity bound shared by the parity tests: on every golden row, the onboard int8 output
// may differ from the float LibTorch output by at most kParityRelative * max(1, max |float|)
// of that record. 5% of full scale is the int8 budget: per-tensor 8-bit activations carry
// ~0.4% step each and a 9-layer chain adds them up; measured errors are far below (see
// docs/learning.md).
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "xd/planners/planner_pack.h"
#include "xd/planners/quantized_mlp.h"

namespace xd::learn::test {

constexpr float kParityRelative = 0.05f;

// denoiser_relative: the denoiser's bound, kParityRelative unless a pack is a documented known
// limit (pack_parity_test.cc).
inline void expect_golden_parity(const planners::PlannerPack& pack,
                                 float denoiser_relative = kParityRelative) {
  ASSERT_GE(pack.golden_count(), 2u);
  for (uint32_t i = 0; i < pack.golden_count(); ++i) {
    planners::GoldenRecord g;
    ASSERT_EQ(pack.golden(i, &g), Status::kOk);
    const ByteSpan net = g.network == planners::kSectionTdr ? pack.tdr_network() : pack.denoiser_network();
    size_t need = 0;
    ASSERT_EQ(planners::QuantizedMlp::arena_bytes(net, g.batch, &need), Status::kOk);
    std::vector<uint8_t> buf(need);
    Arena arena(buf.data(), buf.size());
    planners::QuantizedMlp mlp;
    ASSERT_EQ(mlp.configure(net, arena, g.batch), Status::kOk);
    std::vector<float> out(g.float_output.size());
    ASSERT_EQ(mlp.run(g.input.data(), out.data(), g.batch), Status::kOk);
    float max_ref = 0.0f, err = 0.0f;
    for (size_t k = 0; k < out.size(); ++k) {
      max_ref = std::fmax(max_ref, std::fabs(g.float_output[k]));
      err = std::fmax(err, std::fabs(out[k] - g.float_output[k]));
    }
    const float relative = g.network == planners::kSectionTdr ? kParityRelative : denoiser_relative;
    const float bound = relative * std::fmax(1.0f, max_ref);
    EXPECT_LE(err, bound) << pack.meta().env << " record " << i;
    std::printf("parity %s %s: max |int8 - libtorch| = %.5f (bound %.5f, max |y| %.3f)\n", pack.meta().env,
                g.network == planners::kSectionTdr ? "TDRN" : "DNSN", err, bound, max_ref);
  }
}

}  // namespace xd::learn::test
