#include "xd/rtcore/eigen.h"  // first: Eigen in no-malloc mode, trapping in release too

#include "xd/rtcore/nn/float_reference.h"

#include <math.h>

#include "fully_connected_internal.h"
#include "xd/rtcore/nn/quantization.h"

namespace xd::nn {

float activation_f32(Activation activation, float x) {
  switch (activation) {
    case Activation::kNone: return x;
    case Activation::kRelu: return x > 0.0f ? x : 0.0f;
    case Activation::kSilu: return x / (1.0f + expf(-x));
    case Activation::kMish: return x * tanhf(log1pf(expf(x)));
    case Activation::kGelu: return 0.5f * x * (1.0f + erff(x * 0.70710678f));
    case Activation::kTanh: return tanhf(x);
  }
  return x;
}

Status fully_connected_f32(const FcDims& dims, const float* input, const float* weights, const float* bias,
                           Activation activation, float* output) {
  if (input == nullptr || weights == nullptr || output == nullptr) return Status::kInvalidArgument;
  if (dims.batches < 1 || dims.in_features < 1 || dims.out_features < 1) return Status::kInvalidArgument;
  // The int8 kernels' ISA level where the CPU has it (AVX2 + FMA), so float vs int8 is fair.
  if ((activation == Activation::kNone || activation == Activation::kRelu) && detail::cpu_has_avx2_fma()) {
    detail::fully_connected_f32_avx2_fma(dims, input, weights, bias, activation == Activation::kRelu, output);
    return Status::kOk;
  }
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMajor> w(weights, dims.out_features, dims.in_features);
  for (int32_t b = 0; b < dims.batches; ++b) {
    const Eigen::Map<const Eigen::VectorXf> x(input + static_cast<size_t>(b) * dims.in_features, dims.in_features);
    Eigen::Map<Eigen::VectorXf> y(output + static_cast<size_t>(b) * dims.out_features, dims.out_features);
    y.noalias() = w * x;  // GEMV straight into the caller's buffer: no temporary
    if (bias != nullptr) y += Eigen::Map<const Eigen::VectorXf>(bias, dims.out_features);
    if (activation != Activation::kNone) {
      for (int32_t o = 0; o < dims.out_features; ++o) y[o] = activation_f32(activation, y[o]);
    }
  }
  return Status::kOk;
}

void build_activation_table_s8(Activation activation, float in_scale, int32_t in_zero_point, float out_scale,
                               int32_t out_zero_point, int8_t* table256) {
  for (int32_t q = -128; q <= 127; ++q) {
    const float x = static_cast<float>(q - in_zero_point) * in_scale;
    const float y = activation_f32(activation, x);
    quantize_f32_s8(&y, &table256[q + 128], 1, out_scale, out_zero_point);
  }
}

}  // namespace xd::nn
