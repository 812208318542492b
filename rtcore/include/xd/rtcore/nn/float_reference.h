// Float reference kernels for parity checks of the int8 path: Eigen Maps over caller
// buffers, in no-malloc mode (a heap allocation traps, in release builds too).
// Cost: batches * out * in multiply-adds. Nothing allocates.
#pragma once
#include <stdint.h>

#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/status.h"

namespace xd::nn {

enum class Activation : uint8_t { kNone, kRelu, kSilu, kMish, kGelu, kTanh };

// y[b] = act(W x[b] + bias). Same layouts as fully_connected_s8. bias is nullable.
// On x86-64 CPUs with AVX2 + FMA, kNone/kRelu run a hand-written FMA GEMV (the int8 kernels'
// ISA level); elsewhere Eigen. Not bit-identical across the two: a comparison path.
Status fully_connected_f32(const FcDims& dims, const float* input, const float* weights,
                           const float* bias, Activation activation, float* output);

// The scalar activation (host reference and LUT builder; uses libm).
float activation_f32(Activation activation, float x);

// Builds the 256-entry table of lookup_s8 for f between the given quantizations.
void build_activation_table_s8(Activation activation, float in_scale, int32_t in_zero_point,
                               float out_scale, int32_t out_zero_point, int8_t* table256);

}  // namespace xd::nn
