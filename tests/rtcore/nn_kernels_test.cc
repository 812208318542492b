#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "xd/rtcore/nn/elementwise.h"
#include "xd/rtcore/nn/float_reference.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/nn/quantization.h"
#include "xd/rtcore/random.h"

namespace xd::nn {
namespace {

// A float layer and its int8 quantization as the exporter makes it: symmetric per-channel
// weights, asymmetric activations, int32 bias at scale s_x * s_w[o].
struct QuantizedLayer {
  FcDims dims;
  std::vector<float> x, w, b;
  float x_scale = 0, y_scale = 0;
  int32_t x_zp = 0, y_zp = 0;
  std::vector<float> w_scale;
  std::vector<int8_t> xq, wq;
  std::vector<int32_t> bq, mult, shift;
  FcQuant quant;

  QuantizedLayer(int32_t batches, int32_t in, int32_t out, uint64_t seed) {
    dims = FcDims{batches, in, out};
    Pcg32 rng(seed);
    Gaussian g;
    x.resize(static_cast<size_t>(batches) * in);
    w.resize(static_cast<size_t>(out) * in);
    b.resize(out);
    for (auto& v : x) v = static_cast<float>(rng.uniform(-1.0, 3.0));  // asymmetric range
    for (auto& v : w) v = static_cast<float>(g.next(rng) / std::sqrt(in));
    for (auto& v : b) v = static_cast<float>(0.1 * g.next(rng));
    x_scale = 4.0f / 255.0f;
    x_zp = -128 + static_cast<int32_t>(std::lround(1.0 / x_scale));
    w_scale.resize(out);
    wq.resize(w.size());
    for (int32_t o = 0; o < out; ++o) {
      float m = 0;
      for (int32_t i = 0; i < in; ++i) m = std::max(m, std::fabs(w[static_cast<size_t>(o) * in + i]));
      w_scale[o] = m / 127.0f;
      quantize_f32_s8(&w[static_cast<size_t>(o) * in], &wq[static_cast<size_t>(o) * in], in, w_scale[o], 0);
    }
    xq.resize(x.size());
    quantize_f32_s8(x.data(), xq.data(), static_cast<int32_t>(x.size()), x_scale, x_zp);
    y_scale = 16.0f / 255.0f;  // outputs expected in about [-8, 8]
    y_zp = 0;
    bq.resize(out);
    mult.resize(out);
    shift.resize(out);
    for (int32_t o = 0; o < out; ++o) {
      bq[o] = static_cast<int32_t>(std::lround(b[o] / (x_scale * w_scale[o])));
      EXPECT_EQ(quantize_multiplier(static_cast<double>(x_scale) * w_scale[o] / y_scale, &mult[o], &shift[o]),
                Status::kOk);
    }
    quant = FcQuant{-x_zp, y_zp, -128, 127, mult.data(), shift.data()};
  }

  // A bound on |dequant(y_q) - y| from the quantization steps: input error s_x/2 and weight
  // error s_w/2 per term, bias rounding, output rounding s_y/2, and 1 code for the
  // requantization's rounding.
  double error_bound(int32_t batch, int32_t o) const {
    double sum_abs_w = 0, sum_abs_x = 0;
    for (int32_t i = 0; i < dims.in_features; ++i) {
      sum_abs_w += std::fabs(w[static_cast<size_t>(o) * dims.in_features + i]);
      sum_abs_x += std::fabs(x[static_cast<size_t>(batch) * dims.in_features + i]);
    }
    const double sx = x_scale, sw = w_scale[o];
    return sum_abs_w * sx / 2 + sum_abs_x * sw / 2 + dims.in_features * sx * sw / 4 + sx * sw / 2 +
           1.5 * y_scale;
  }
};

void run_path(const QuantizedLayer& L, KernelPath path, std::vector<int8_t>* out) {
  out->assign(static_cast<size_t>(L.dims.batches) * L.dims.out_features, 0);
  ASSERT_EQ(fully_connected_s8(L.dims, L.quant, L.xq.data(), L.wq.data(), L.bq.data(), out->data(), path),
            Status::kOk);
}

TEST(FullyConnectedS8, WithinTheQuantizationBoundOfFloat) {
  for (int32_t in : {16, 67, 256}) {
    QuantizedLayer L(3, in, 37, 100 + in);
    std::vector<int8_t> yq;
    run_path(L, KernelPath::kReference, &yq);
    std::vector<float> yf(yq.size());
    ASSERT_EQ(fully_connected_f32(L.dims, L.x.data(), L.w.data(), L.b.data(), Activation::kNone, yf.data()),
              Status::kOk);
    double worst_ratio = 0;
    for (int32_t bt = 0; bt < L.dims.batches; ++bt) {
      for (int32_t o = 0; o < L.dims.out_features; ++o) {
        const size_t k = static_cast<size_t>(bt) * L.dims.out_features + o;
        ASSERT_LT(std::fabs(yf[k]), 8.0f) << "test layer saturates; rescale it";
        const double err = std::fabs((yq[k] - L.y_zp) * L.y_scale - yf[k]);
        EXPECT_LE(err, L.error_bound(bt, o)) << "in=" << in << " b=" << bt << " o=" << o;
        worst_ratio = std::max(worst_ratio, err / L.error_bound(bt, o));
      }
    }
    // The bound is worst-case; typical errors are far below it. A kernel bug (wrong offset,
    // shift or rounding) shows up as errors near or above it.
    EXPECT_LT(worst_ratio, 0.8) << "in=" << in;
  }
}

class SimdPath : public ::testing::TestWithParam<KernelPath> {
 protected:
  void SetUp() override {
    if (!kernel_path_available(GetParam())) GTEST_SKIP() << "this CPU lacks " << kernel_path_name(GetParam());
  }
};

TEST_P(SimdPath, IsBitIdenticalToReference) {
  for (int32_t in : {1, 15, 16, 17, 31, 32, 33, 100, 174, 256, 512}) {
    for (int32_t out : {1, 3, 4, 5, 9, 64}) {
      // Batches 1 and 3 take the single-row blocks, 2 and 3 the row-pair blocks.
      const int32_t batches = 1 + (in + out) % 3;
      QuantizedLayer L(batches, in, out, 1000 * in + out);
      std::vector<int8_t> ref, simd, with_sums;
      run_path(L, KernelPath::kReference, &ref);
      run_path(L, GetParam(), &simd);
      EXPECT_EQ(ref, simd) << "in=" << in << " out=" << out;
      std::vector<int32_t> sums(out);
      weight_sums_s8(L.wq.data(), out, in, sums.data());
      L.quant.weight_sums = sums.data();
      run_path(L, GetParam(), &with_sums);
      EXPECT_EQ(ref, with_sums) << "precomputed sums, in=" << in << " out=" << out;
    }
  }
}

// Large left shifts saturate acc * 2^left at int32 in the vector epilogue as in the scalar one.
TEST_P(SimdPath, SaturatingLeftShiftsAreBitIdentical) {
  QuantizedLayer L(3, 64, 16, 91);
  for (int32_t o = 0; o < 16; ++o) L.shift[o] = o % 2 == 0 ? 30 : 12;
  std::vector<int8_t> ref, simd;
  run_path(L, KernelPath::kReference, &ref);
  run_path(L, GetParam(), &simd);
  EXPECT_EQ(ref, simd);
  int saturated = 0;
  for (int8_t v : ref) saturated += v == 127 || v == -128;
  EXPECT_GT(saturated, 0);  // the case is really exercised
}

// Left shifts (real multipliers > 1) mixed with right shifts in one block must agree too.
TEST_P(SimdPath, PositiveShiftsAreBitIdentical) {
  QuantizedLayer L(3, 96, 24, 77);
  for (int32_t o = 0; o < 24; o += 3) L.shift[o] = 2;  // some channels of every 8-block
  std::vector<int32_t> sums(24);
  weight_sums_s8(L.wq.data(), 24, 96, sums.data());
  L.quant.weight_sums = sums.data();
  std::vector<int8_t> ref, simd;
  run_path(L, KernelPath::kReference, &ref);
  run_path(L, GetParam(), &simd);
  EXPECT_EQ(ref, simd);
}

TEST_P(SimdPath, ExtremeInputsAreBitIdentical) {
  // All -128 weights and inputs with the largest offset: the widest accumulator the contract allows.
  const FcDims dims{1, kMaxFcFeatures, 4};
  std::vector<int8_t> x(kMaxFcFeatures, 127), w(4 * kMaxFcFeatures, -128);
  std::vector<int32_t> mult(4, 1 << 30), shift(4, -10);  // acc / 2^11 saturates
  const FcQuant q{128, 0, -128, 127, mult.data(), shift.data()};
  std::vector<int8_t> a(4), b(4);
  ASSERT_EQ(fully_connected_s8(dims, q, x.data(), w.data(), nullptr, a.data(), KernelPath::kReference), Status::kOk);
  ASSERT_EQ(fully_connected_s8(dims, q, x.data(), w.data(), nullptr, b.data(), GetParam()), Status::kOk);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[0], -128);
  // And the other extreme: the most negative input offset with all +127 weights and -128 inputs.
  std::vector<int8_t> x2(kMaxFcFeatures, -128), w2(4 * kMaxFcFeatures, 127);
  const FcQuant q2{-127, 0, -128, 127, mult.data(), shift.data()};
  ASSERT_EQ(fully_connected_s8(dims, q2, x2.data(), w2.data(), nullptr, a.data(), KernelPath::kReference), Status::kOk);
  ASSERT_EQ(fully_connected_s8(dims, q2, x2.data(), w2.data(), nullptr, b.data(), GetParam()), Status::kOk);
  EXPECT_EQ(a, b);
}

INSTANTIATE_TEST_SUITE_P(Paths, SimdPath, ::testing::Values(KernelPath::kAvx2, KernelPath::kAvxVnni),
                         [](const ::testing::TestParamInfo<KernelPath>& param_info) {
                           return std::string(kernel_path_name(param_info.param));
                         });

// fully_connected_f32 (AVX2 + FMA where the CPU has it, else Eigen) against a double-precision
// sum, on widths with vector tails, batches with and without a row pair left, ReLU and none.
TEST(FullyConnectedF32, MatchesADoubleReferenceOnOddShapes) {
  xd::Pcg32 rng(3, 77);
  for (const FcDims dims : {FcDims{1, 7, 3}, FcDims{2, 174, 256}, FcDims{3, 256, 81}, FcDims{5, 33, 9}}) {
    for (const Activation act : {Activation::kNone, Activation::kRelu}) {
      std::vector<float> x(static_cast<size_t>(dims.batches) * dims.in_features);
      std::vector<float> w(static_cast<size_t>(dims.out_features) * dims.in_features), bias(dims.out_features);
      for (float& v : x) v = static_cast<float>(rng.uniform(-1, 1));
      for (float& v : w) v = static_cast<float>(rng.uniform(-0.2, 0.2));
      for (float& v : bias) v = static_cast<float>(rng.uniform(-0.5, 0.5));
      std::vector<float> y(static_cast<size_t>(dims.batches) * dims.out_features, -7.0f);
      ASSERT_EQ(fully_connected_f32(dims, x.data(), w.data(), bias.data(), act, y.data()), Status::kOk);
      for (int32_t b = 0; b < dims.batches; ++b) {
        for (int32_t o = 0; o < dims.out_features; ++o) {
          double ref = bias[o];
          for (int32_t i = 0; i < dims.in_features; ++i) {
            ref += static_cast<double>(w[static_cast<size_t>(o) * dims.in_features + i]) * x[static_cast<size_t>(b) * dims.in_features + i];
          }
          if (act == Activation::kRelu && ref < 0) ref = 0;
          EXPECT_NEAR(y[static_cast<size_t>(b) * dims.out_features + o], ref, 1e-5)
              << dims.batches << "x" << dims.in_features << "x" << dims.out_features << " b" << b << " o" << o;
        }
      }
    }
  }
}

// The Cortex-M DSP path is compiled in only for Armv7E-M (tested there by the firmware test
// firmware_kernel_dsp); elsewhere it is reported unavailable and refused.
TEST(FullyConnectedS8, TheArmDspPathIsRefusedWhereItIsNotBuilt) {
#if !defined(__ARM_FEATURE_DSP)
  QuantizedLayer L(1, 8, 2, 9);
  std::vector<int8_t> y(2, 55);
  EXPECT_FALSE(kernel_path_available(KernelPath::kArmDsp));
  EXPECT_NE(best_kernel_path(), KernelPath::kArmDsp);
  EXPECT_EQ(fully_connected_s8(L.dims, L.quant, L.xq.data(), L.wq.data(), nullptr, y.data(), KernelPath::kArmDsp),
            Status::kUnsupported);
  EXPECT_EQ(y[0], 55);
#endif
  EXPECT_STREQ(kernel_path_name(KernelPath::kArmDsp), "arm_dsp");
}

TEST(FullyConnectedS8, RejectsBadParametersWithoutTouchingOutput) {
  QuantizedLayer L(1, 8, 2, 9);
  std::vector<int8_t> y(2, 55);
  FcDims bad = L.dims;
  bad.in_features = 0;
  EXPECT_EQ(fully_connected_s8(bad, L.quant, L.xq.data(), L.wq.data(), nullptr, y.data()), Status::kInvalidArgument);
  bad = L.dims;
  bad.out_features = kMaxFcFeatures + 1;
  EXPECT_EQ(fully_connected_s8(bad, L.quant, L.xq.data(), L.wq.data(), nullptr, y.data()), Status::kInvalidArgument);
  FcQuant q = L.quant;
  q.activation_min = 10;
  q.activation_max = 5;
  EXPECT_EQ(fully_connected_s8(L.dims, q, L.xq.data(), L.wq.data(), nullptr, y.data()), Status::kInvalidArgument);
  q = L.quant;
  q.multiplier = nullptr;
  EXPECT_EQ(fully_connected_s8(L.dims, q, L.xq.data(), L.wq.data(), nullptr, y.data()), Status::kInvalidArgument);
  EXPECT_EQ(fully_connected_s8(L.dims, L.quant, nullptr, L.wq.data(), nullptr, y.data()), Status::kInvalidArgument);
  EXPECT_EQ(y[0], 55);
  EXPECT_EQ(y[1], 55);
}

TEST(FullyConnectedS8, FusedReluClampsAtTheZeroPoint) {
  QuantizedLayer L(2, 32, 16, 11);
  L.quant.activation_min = L.y_zp;
  std::vector<int8_t> y;
  run_path(L, KernelPath::kReference, &y);
  int clamped = 0;
  for (int8_t v : y) {
    EXPECT_GE(v, L.y_zp);
    clamped += v == L.y_zp;
  }
  EXPECT_GT(clamped, 0);
}

TEST(Quantization, MultiplierRoundTripsAndRejectsNonsense) {
  for (double real : {1e-6, 0.001, 0.0157, 0.5, 0.75, 1.0, 3.3, 1000.0}) {
    int32_t m = 0, s = 0;
    ASSERT_EQ(quantize_multiplier(real, &m, &s), Status::kOk) << real;
    EXPECT_GE(m, 1 << 30);
    const double back = m * std::ldexp(1.0, s - 31);
    EXPECT_NEAR(back / real, 1.0, 1e-9) << real;
    // requantize(x) == round(x * real) for moderate x
    for (int32_t x : {-100000, -1001, -7, 0, 5, 999, 123456}) {
      const double exact = x * back;
      EXPECT_LE(std::fabs(requantize(x, m, s) - exact), 0.5 + 1e-9) << real << " " << x;
    }
  }
  int32_t m, s;
  EXPECT_EQ(quantize_multiplier(-1.0, &m, &s), Status::kInvalidArgument);
  EXPECT_EQ(quantize_multiplier(std::nan(""), &m, &s), Status::kInvalidArgument);
  EXPECT_EQ(quantize_multiplier(1e-30, &m, &s), Status::kInvalidArgument);
  EXPECT_EQ(quantize_multiplier(0.0, &m, &s), Status::kOk);
  EXPECT_EQ(m, 0);
}

// The 32-bit requantizations the kernels' hot loops use give the reference's bits: every right
// shift, accumulators at the int32 extremes and around every rounding boundary, random ones
// (requantize_right_small where its precondition holds: |acc| < 2^29).
TEST(Quantization, RequantizeRightIsBitIdenticalToRequantize) {
  Pcg32 rng(77, 3);
  std::vector<int32_t> accs = {
      INT32_MIN, INT32_MIN + 1, -(1 << 30), -65537,  -65536,        -3,       -2, -1, 0, 1, 2,
      3,         65535,         65536,      1 << 30, INT32_MAX - 1, INT32_MAX};
  for (int i = 0; i < 2000; ++i) accs.push_back(static_cast<int32_t>(rng.next_u32()));
  for (int i = 0; i < 2000; ++i) accs.push_back(static_cast<int32_t>(rng.bounded(1u << 24)) - (1 << 23));
  std::vector<int32_t> mults = {0, 1, 1 << 30, (1 << 30) + 1, INT32_MAX - 1, INT32_MAX};
  for (int i = 0; i < 20; ++i) mults.push_back((1 << 30) + static_cast<int32_t>(rng.bounded(1u << 30)));
  uint64_t checked = 0;
  for (int32_t right = 0; right <= 31; ++right) {
    for (int32_t m : mults) {
      for (int32_t a : accs) {
        ASSERT_EQ(requantize_right(a, m, right), requantize(a, m, -right)) << a << " " << m << " " << right;
        if (requantize_right_small_fits(a, -right)) {
          ASSERT_EQ(requantize_right_small(a, m, right), requantize(a, m, -right))
              << a << " " << m << " " << right;
        }
        ++checked;
      }
      // Half-way points of the final shift: a * m lands on k * 2^(31 + right) +- 2^(30 + right).
      for (int32_t k = -3; k <= 3 && right < 31 && m == (1 << 30); ++k) {
        const int64_t base = static_cast<int64_t>(k) * (int64_t{1} << (right + 1));  // k may be negative
        for (int64_t d = -2; d <= 2; ++d) {
          const int64_t a = base + (int64_t{1} << right) + d;
          if (a < INT32_MIN || a > INT32_MAX) continue;
          ASSERT_EQ(requantize_right(static_cast<int32_t>(a), m, right),
                    requantize(static_cast<int32_t>(a), m, -right))
              << a << " " << right;
          if (requantize_right_small_fits(static_cast<int32_t>(a), -right)) {
            ASSERT_EQ(requantize_right_small(static_cast<int32_t>(a), m, right),
                      requantize(static_cast<int32_t>(a), m, -right))
                << a << " " << right;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 100000u);
}

// Packed weights exist only where a kernel runs from them (the Cortex-M DSP path).
TEST(FullyConnectedS8, PackedWeightsAreRefusedWhereNoKernelUsesThem) {
#if !defined(__ARM_FEATURE_DSP)
  const int8_t w[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  alignas(8) int16_t dst[64];
  EXPECT_EQ(fc_packed_weights_bytes(2, 4), 0u);
  EXPECT_EQ(fc_pack_weights_s8(w, 2, 4, dst, sizeof(dst)), Status::kUnsupported);
#endif
  EXPECT_EQ(fc_pack_weights_s8(nullptr, 2, 4, nullptr, 0), Status::kInvalidArgument);
}

TEST(Quantization, RoundsHalfAwayAndSaturates) {
  const float in[7] = {0.5f, -0.5f, 1.49f, 200.0f, -200.0f, std::nanf(""), 2.5f};
  int8_t out[7];
  quantize_f32_s8(in, out, 7, 1.0f, 0);
  EXPECT_EQ(out[0], 1);
  EXPECT_EQ(out[1], -1);
  EXPECT_EQ(out[2], 1);
  EXPECT_EQ(out[3], 127);
  EXPECT_EQ(out[4], -128);
  EXPECT_EQ(out[5], 0);
  EXPECT_EQ(out[6], 3);
}

TEST(Activations, LookupTableMatchesFloatWithinOneCode) {
  for (Activation act : {Activation::kSilu, Activation::kMish, Activation::kGelu, Activation::kTanh}) {
    const float in_scale = 8.0f / 255.0f, out_scale = 6.0f / 255.0f;
    const int32_t in_zp = 0, out_zp = -64;
    int8_t table[256];
    build_activation_table_s8(act, in_scale, in_zp, out_scale, out_zp, table);
    int8_t in[256], out[256];
    for (int i = 0; i < 256; ++i) in[i] = static_cast<int8_t>(i - 128);
    ASSERT_EQ(lookup_s8(in, out, 256, table), Status::kOk);
    for (int i = 0; i < 256; ++i) {
      const float x = (in[i] - in_zp) * in_scale;
      const float expect = activation_f32(act, x);
      const float got = (out[i] - out_zp) * out_scale;
      EXPECT_LE(std::fabs(got - expect), out_scale * 0.5f + 1e-6f) << static_cast<int>(act) << " " << x;
    }
  }
  EXPECT_NEAR(activation_f32(Activation::kSilu, 1.0f), 0.7310586f, 1e-6f);
  EXPECT_NEAR(activation_f32(Activation::kMish, 1.0f), 0.8650984f, 1e-6f);
  EXPECT_NEAR(activation_f32(Activation::kGelu, 1.0f), 0.8413447f, 1e-6f);
}

TEST(Activations, ReluAndAdd) {
  int8_t v[4] = {-100, -5, 0, 90};
  ASSERT_EQ(relu_s8(v, v, 4, -5), Status::kOk);
  EXPECT_EQ(v[0], -5);
  EXPECT_EQ(v[3], 90);
  EXPECT_EQ(relu_s8(v, v, 4, 300), Status::kInvalidArgument);

  // a and b both at scale 0.05, zero point 0; output at scale 0.1.
  AddQuant q;
  const double twice_max = 2 * 0.05;
  ASSERT_EQ(quantize_multiplier(0.05 / twice_max, &q.a_multiplier, &q.a_shift), Status::kOk);
  ASSERT_EQ(quantize_multiplier(0.05 / twice_max, &q.b_multiplier, &q.b_shift), Status::kOk);
  ASSERT_EQ(quantize_multiplier(twice_max / ((1 << q.left_shift) * 0.1), &q.output_multiplier, &q.output_shift),
            Status::kOk);
  const int8_t a[4] = {10, -20, 100, 127}, b[4] = {10, 20, 100, 127};
  int8_t out[4];
  ASSERT_EQ(add_s8(a, b, out, 4, q), Status::kOk);
  EXPECT_EQ(out[0], 10);   // 0.5 + 0.5 = 1.0 -> 10 at scale 0.1
  EXPECT_EQ(out[1], 0);
  EXPECT_EQ(out[2], 100);
  EXPECT_EQ(out[3], 127);  // 12.7 saturates at 127
}

// add_s8 against the scalar formula, over random inputs and scales (the AVX2 lanes and the
// scalar tail must both agree with it bit for bit).
TEST(Activations, AddMatchesTheScalarFormulaEverywhere) {
  Pcg32 rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    const double sa = rng.uniform(0.005, 0.1), sb = rng.uniform(0.005, 0.1), so = rng.uniform(0.01, 0.2);
    const double twice_max = 2 * std::max(sa, sb);
    AddQuant q;
    q.a_offset = static_cast<int32_t>(rng.bounded(255)) - 127;
    q.b_offset = static_cast<int32_t>(rng.bounded(255)) - 127;
    q.output_offset = static_cast<int32_t>(rng.bounded(200)) - 100;
    q.activation_min = trial % 2 ? q.output_offset : -128;
    ASSERT_EQ(quantize_multiplier(sa / twice_max, &q.a_multiplier, &q.a_shift), Status::kOk);
    ASSERT_EQ(quantize_multiplier(sb / twice_max, &q.b_multiplier, &q.b_shift), Status::kOk);
    ASSERT_EQ(quantize_multiplier(twice_max / ((1 << q.left_shift) * so), &q.output_multiplier, &q.output_shift),
              Status::kOk);
    std::vector<int8_t> a(1003), b(1003), out(1003);
    for (size_t i = 0; i < a.size(); ++i) {
      a[i] = static_cast<int8_t>(rng.next_u32());
      b[i] = static_cast<int8_t>(rng.next_u32());
    }
    ASSERT_EQ(add_s8(a.data(), b.data(), out.data(), 1003, q), Status::kOk);
    for (size_t i = 0; i < a.size(); ++i) {
      const int32_t av = (a[i] + q.a_offset) * (1 << q.left_shift), bv = (b[i] + q.b_offset) * (1 << q.left_shift);
      const int32_t sum = requantize(av, q.a_multiplier, q.a_shift) + requantize(bv, q.b_multiplier, q.b_shift);
      const int32_t y = std::clamp(requantize(sum, q.output_multiplier, q.output_shift) + q.output_offset,
                                   q.activation_min, q.activation_max);
      ASSERT_EQ(out[i], y) << "trial " << trial << " element " << i;
    }
  }
}

TEST(FullyConnectedF32, MatchesANaiveLoop) {
  QuantizedLayer L(2, 33, 9, 3);
  std::vector<float> y(18);
  ASSERT_EQ(fully_connected_f32(L.dims, L.x.data(), L.w.data(), L.b.data(), Activation::kRelu, y.data()),
            Status::kOk);
  for (int32_t bt = 0; bt < 2; ++bt) {
    for (int32_t o = 0; o < 9; ++o) {
      double acc = L.b[o];
      for (int32_t i = 0; i < 33; ++i) acc += double{L.w[o * 33 + i]} * L.x[bt * 33 + i];
      EXPECT_NEAR(y[bt * 9 + o], std::max(acc, 0.0), 1e-5);
    }
  }
}

}  // namespace
}  // namespace xd::nn
