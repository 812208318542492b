// Torch-free learning plumbing: n-step TDR targets, percentile calibration, and the
// dequantizer that lets training warm-start from a shipped pack.
#include <gtest/gtest.h>

#include <cmath>

#include "pack_test_util.h"
#include "quantizer.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::learn::test {
namespace {

// GIVEN a stitch-like corridor dataset WHEN n-step batches are drawn THEN every row's target
// terms are the discounted step count to s_n, or the exact discounted distance when the goal
// lies within the n steps (discount 0), and s_n is the recorded state n steps later.
TEST(TdrBatch, NStepTargetsAreExactDiscountedStepCounts) {
  const sim::Dataset data = make_corridor_dataset(40, 200, 11);
  const Limits lim = compute_limits(data);
  TdrBatchOptions o;
  o.gamma = 0.99;
  o.n_step_max = 16;
  Pcg32 rng(3, 4);
  Gaussian gauss;
  TdrBatch b;
  sample_tdr_batch(data, lim, static_cast<uint32_t>(data.episodes()), o, 2048, rng, gauss, &b);
  int exact = 0, bootstrapped = 0;
  for (uint32_t r = 0; r < 2048; ++r) {
    const double reward = b.reward[r], discount = b.discount[r];
    ASSERT_LE(reward, 0.0);
    if (discount == 0.0) {
      ++exact;  // reward = -(1 - gamma^m) / (1 - gamma) for an integer m in [0, 16]
      const double m = std::log(1.0 + reward * (1.0 - o.gamma)) / std::log(o.gamma);
      EXPECT_NEAR(m, std::round(m), 1e-3);
      EXPECT_LE(std::round(m), 16.0);
    } else {
      ++bootstrapped;  // discount = gamma^n and reward = -(1 - gamma^n) / (1 - gamma), same n
      const double n = std::log(discount) / std::log(o.gamma);
      EXPECT_NEAR(n, std::round(n), 1e-3);
      EXPECT_GE(std::round(n), 1.0);
      EXPECT_LE(std::round(n), 16.0);
      EXPECT_NEAR(reward, -(1.0 - discount) / (1.0 - o.gamma), 1e-3);
    }
  }
  EXPECT_GT(exact, 100);  // geometric goals often fall within 16 steps at gamma 0.99
  EXPECT_GT(bootstrapped, 1000);
  o.n_step_max = 1;  // HILP's one-step target: discount gamma or a reached goal
  sample_tdr_batch(data, lim, static_cast<uint32_t>(data.episodes()), o, 512, rng, gauss, &b);
  for (uint32_t r = 0; r < 512; ++r) {
    EXPECT_TRUE(b.discount[r] == 0.0f || std::fabs(b.discount[r] - 0.99f) < 1e-6f);
  }
}

// GIVEN a dataset of 6-D states WHEN denoiser rows are drawn THEN they have the width of
// layout_for(6), the target is the window's normalised knots, and an inpainted knot carries
// the clean state in all 6 dimensions with loss weight 0 on each.
TEST(DenoiserBatch, RowsFollowTheLayoutOfTheDatasetsStateDim) {
  namespace dl = planners::denoiser;
  sim::Dataset data;
  data.observation_dim = 6;
  data.action_dim = 3;
  Pcg32 fill(5, 6);
  for (uint32_t e = 0; e < 20; ++e) {
    for (uint32_t r = 0; r < 200; ++r) {
      for (int d = 0; d < 6; ++d) data.observations.push_back(static_cast<float>(fill.uniform(-2, 2)));
      for (int d = 0; d < 3; ++d) data.actions.push_back(0.0f);
    }
    data.episode_ends.push_back((e + 1) * 200);
  }
  const Limits lim = compute_limits(data);
  const std::vector<float> ac = cosine_alphas_cumprod(dl::kDiffusionSteps);
  const std::vector<float> emb = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
  Pcg32 rng(1, 2);
  Gaussian gauss;
  DenoiserBatch b;
  constexpr uint32_t kRows = 256;
  sample_denoiser_batch(data, lim, 20, ac, emb, kRows, rng, gauss, &b);
  constexpr dl::Layout L = dl::layout_for(6);
  ASSERT_EQ(b.input.size(), size_t{kRows} * L.input_dim);
  ASSERT_EQ(b.target.size(), size_t{kRows} * L.output_dim);
  uint32_t start_inpainted = 0;
  for (uint32_t r = 0; r < kRows; ++r) {
    const float* in = &b.input[size_t{r} * L.input_dim];
    const float* target = &b.target[size_t{r} * L.output_dim];
    const float* w = &b.weight[size_t{r} * L.output_dim];
    for (uint32_t k = 0; k < L.output_dim; ++k) ASSERT_LE(std::fabs(target[k]), 1.0f + 1e-5f);
    if (in[L.flag_start_inpaint] == 1.0f) {
      ++start_inpainted;
      for (uint32_t d = 0; d < 6; ++d) {
        EXPECT_EQ(in[L.segment_offset + d], target[d]);
        EXPECT_EQ(w[d], 0.0f);
      }
      EXPECT_EQ(w[6], 1.0f);  // knot 1 is denoised
    }
    if (in[L.flag_has_next] == 0.0f) {
      EXPECT_EQ(in[L.noise_level_next], 0.0f);  // no chunk, no level
    }
  }
  EXPECT_GT(start_inpainted, 60u);  // 40 % of rows
}

// The int8 weights of a pack come back exactly: dequantize, quantize again, same int8 bytes.
TEST(Dequantize, PackWeightsSurviveARoundTrip) {
  namespace dl = planners::denoiser;
  const sim::Dataset data = make_corridor_dataset(30, 200, 5);
  const PackInputs in = make_pack_inputs(data, 9, false);
  std::vector<uint8_t> section;
  QuantizeOptions qo;
  ASSERT_EQ(quantize_net(in.denoiser, in.denoiser_calibration,
                         static_cast<uint32_t>(in.denoiser_calibration.size() / dl::layout_for(2).input_dim),
                         qo, &section),
            "");
  FloatNet back;
  ASSERT_EQ(dequantize_net(section.data(), section.size(), in.denoiser.golden_input, in.denoiser.golden_batch, &back),
            "");
  ASSERT_EQ(back.layers.size(), in.denoiser.layers.size());
  for (size_t li = 0; li < back.layers.size(); ++li) {
    const FloatLayer& a = in.denoiser.layers[li];
    const FloatLayer& b = back.layers[li];
    ASSERT_EQ(a.in, b.in);
    ASSERT_EQ(a.out, b.out);
    EXPECT_EQ(a.activation, b.activation);
    EXPECT_EQ(a.skip, b.skip);
    for (uint32_t o = 0; o < a.out; ++o) {
      float m = 0.0f;
      for (uint32_t i = 0; i < a.in; ++i) m = std::max(m, std::fabs(a.weights[size_t{o} * a.in + i]));
      for (uint32_t i = 0; i < a.in; ++i) {  // within half a quantization step of the original
        ASSERT_NEAR(b.weights[size_t{o} * a.in + i], a.weights[size_t{o} * a.in + i], 0.5f * m / 127.0f + 1e-7f);
      }
    }
  }
  std::vector<uint8_t> again;
  ASSERT_EQ(quantize_net(back, in.denoiser_calibration,
                         static_cast<uint32_t>(in.denoiser_calibration.size() / dl::layout_for(2).input_dim),
                         qo, &again),
            "");
  // Same layout, and every layer's int8 weights byte for byte (activation scales may move a
  // little: the dequantized weights give slightly different calibration ranges).
  ASSERT_EQ(again.size(), section.size());
  ByteReader ra(ByteSpan(section.data(), section.size())), rb(ByteSpan(again.data(), again.size()));
  for (int k = 0; k < 8; ++k) (void)ra.u32(), (void)rb.u32();
  for (const FloatLayer& L : in.denoiser.layers) {
    for (int k = 0; k < 8; ++k) (void)ra.u32(), (void)rb.u32();
    const size_t w = (size_t{L.in} * L.out + 3) / 4 * 4;
    for (size_t k = 0; k < w; ++k) ASSERT_EQ(ra.u8(), rb.u8()) << "weight byte " << k;
    for (uint32_t o = 0; o < 2 * L.out; ++o) (void)ra.u32(), (void)rb.u32();  // bias, weight scale
  }
  // The golden rows are the dequantized model's own outputs.
  std::vector<float> y(back.golden_output.size());
  back.forward(back.golden_input.data(), back.golden_batch, y.data());
  for (size_t k = 0; k < y.size(); ++k) EXPECT_EQ(y[k], back.golden_output[k]);
  EXPECT_NE(dequantize_net(section.data(), section.size() / 2, in.denoiser.golden_input, in.denoiser.golden_batch,
                           &back),
            "");  // a truncated section is refused with a message
}

// Percentile calibration ignores rare outliers in hidden layers and keeps the output's extremes.
TEST(Calibration, PercentileRangesClipOutliersOfHiddenLayersOnly) {
  FloatNet net = make_plain_mlp_shape(1, {1}, 1);
  net.layers[0].weights = {1.0f};  // hidden = relu(x)
  net.layers[1].weights = {1.0f};  // out = hidden
  std::vector<float> x(10000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(i % 100) / 100.0f;  // [0, 0.99]
  x[17] = 50.0f;  // one outlier
  std::vector<float> y(x.size());
  FloatNet::Trace plain, clipped;
  net.forward(x.data(), static_cast<uint32_t>(x.size()), y.data(), &plain);
  clipped.percentile = 99.9;
  net.forward(x.data(), static_cast<uint32_t>(x.size()), y.data(), &clipped);
  EXPECT_FLOAT_EQ(plain.out[0].hi, 50.0f);
  EXPECT_LT(clipped.out[0].hi, 1.0f);   // the hidden range ignores the single outlier
  EXPECT_FLOAT_EQ(clipped.out[1].hi, 50.0f);  // the output keeps its true maximum
  EXPECT_FLOAT_EQ(clipped.input.hi, 50.0f);   // and so does the input
}

// Rows (x1, x2) with x1 in [0, 0.99] and x2 = 1 on every `outlier_every`-th row (0: none), plus
// `extra_outliers` rows with x2 = 1 at the end.
std::vector<float> two_input_rows(uint32_t rows, uint32_t outlier_every, uint32_t extra_outliers) {
  std::vector<float> x;
  for (uint32_t i = 0; i < rows; ++i) {
    x.push_back(static_cast<float>(i % 100) / 100.0f);
    x.push_back(outlier_every != 0 && i % outlier_every == 0 ? 1.0f : 0.0f);
  }
  for (uint32_t i = 0; i < extra_outliers; ++i) x.insert(x.end(), {0.5f, 1.0f});
  return x;
}

// A first layer (x1, x2) -> relu(x1, 50 x2): one hidden tensor whose rare rows hold a 50.
FloatNet with_outlier_layer(const std::vector<uint32_t>& hidden_after) {
  std::vector<uint32_t> hidden = {2};
  hidden.insert(hidden.end(), hidden_after.begin(), hidden_after.end());
  FloatNet net = make_plain_mlp_shape(2, hidden, 1);
  net.layers[0].weights = {1.0f, 0.0f, 0.0f, 50.0f};
  return net;
}

// The per-tensor search picks, per hidden tensor, the percentile the held-out rows want: keep
// the rare large activations when they reach the output, clip them when they do not.
TEST(Calibration, SearchKeepsOutliersThatMatterAndClipsThoseThatDoNot) {
  const std::vector<float> calibration = two_input_rows(10000, 0, 5);  // 5 rows in 10005 hold a 50
  const uint32_t rows = 10005;
  QuantizeOptions start_clipped;
  start_clipped.activation_percentile = 99.9;  // clips the 50s (99.99 keeps them)
  {
    // out = x1 + 50 x2: the outliers reach the output. Held-out: 1 row in 10 is one.
    FloatNet net = with_outlier_layer({});
    net.layers[1].weights = {1.0f, 1.0f};
    const std::vector<float> holdout = two_input_rows(1000, 10, 0);
    std::vector<uint8_t> section;
    CalibrationReport report;
    ASSERT_EQ(quantize_net_searched(net, calibration, rows, holdout, 1000, start_clipped, &section, &report),
              "");
    EXPECT_GT(report.out_percentile[0], 99.9) << describe_calibration(report);  // keeps the 50s in range
    EXPECT_EQ(report.out_percentile[1], 0.0);      // the output layer is not searched (min/max)
    EXPECT_GT(report.holdout_error_start, 10.0f);  // a clipped 50 comes out near 1
    EXPECT_LT(report.holdout_error, 0.5f);
    float error = 0.0f;  // the bytes written are the chosen calibration
    std::vector<float> expected(1000);
    net.forward(holdout.data(), 1000, expected.data());
    ASSERT_EQ(int8_max_abs_error(section, holdout, 1000, expected, &error), "");
    EXPECT_FLOAT_EQ(error, report.holdout_max_error);
    std::vector<uint8_t> again;
    ASSERT_EQ(quantize_net_searched(net, calibration, rows, holdout, 1000, start_clipped, &again, nullptr),
              "");
    EXPECT_EQ(again, section);  // deterministic
  }
  {
    // out = relu(1 - x1 - 50 x2): an outlier row gives 0 however the 50 is clipped, and the
    // other rows want the hidden tensor's fine scale. Held-out rows without outliers; the
    // search starts at min/max.
    FloatNet net = with_outlier_layer({1});
    net.layers[1].weights = {-1.0f, -1.0f};
    net.layers[1].bias = {1.0f};
    net.layers[2].weights = {1.0f};
    const std::vector<float> holdout = two_input_rows(1000, 0, 0);
    QuantizeOptions start_plain;
    start_plain.activation_percentile = 100.0;
    std::vector<uint8_t> section;
    CalibrationReport report;
    ASSERT_EQ(quantize_net_searched(net, calibration, rows, holdout, 1000, start_plain, &section, &report),
              "");
    EXPECT_EQ(report.out_percentile[0], 99.9) << describe_calibration(report);
    EXPECT_LT(report.holdout_error, report.holdout_error_start / 4) << describe_calibration(report);
    EXPECT_NE(describe_calibration(report).find("out0=99.9 "), std::string::npos)
        << describe_calibration(report);
  }
  // Mismatched rows are an error message, not a crash.
  FloatNet net = with_outlier_layer({});
  std::vector<uint8_t> section;
  EXPECT_NE(quantize_net_searched(net, calibration, rows, {1.0f}, 1, start_clipped, &section, nullptr), "");
}

}  // namespace
}  // namespace xd::learn::test
