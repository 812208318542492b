// fully_connected_s8: y = requant(W x + b) for int8 activations and per-output-channel int8
// weights with int32 accumulation (the CMSIS-NN arm_fully_connected_s8 contract, with
// per-channel scales).
//
//   acc[o]  = bias[o] + sum_i W[o][i] * (x[i] + input_offset)
//   y[o]    = clamp(requantize(acc[o], multiplier[o], shift[o]) + output_offset,
//                   activation_min, activation_max)
//
// Weights are symmetric (zero point 0), row-major [out_features][in_features]. Activations are
// asymmetric: input_offset = -input_zero_point, output_offset = output_zero_point. A fused ReLU
// is activation_min = output_zero_point.
//
// Paths: a portable reference (always built); on x86-64 an AVX2 path and an AVX-VNNI path
// (u8 x s8 dot products into int32), picked at run time by what the CPU has; on Armv7E-M
// (Cortex-M4/M7, compiled in when __ARM_FEATURE_DSP) a DSP-extension path (SXTB16/SMLAD, as
// CMSIS-NN). All are bit-identical: their integer arithmetic is exact.
// Packed weights: the DSP path runs about 3x faster from weights widened to int16 once, at
// configure (fc_pack_weights_s8: 2 bytes per weight, in caller memory), than from int8 rows.
// Scratch: none from the caller (fully_connected_s8_get_buffer_size() is 0); the packed DSP
// path keeps 12 KB on the stack (two widened input rows and their accumulators). Nothing allocates.
// Cost: batches * out_features * in_features multiply-adds.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/status.h"

namespace xd::nn {

struct FcDims {
  int32_t batches = 1;       // rows of x and y, >= 1
  int32_t in_features = 0;   // 1 .. kMaxFcFeatures
  int32_t out_features = 0;  // 1 .. kMaxFcFeatures
};

struct FcQuant {
  int32_t input_offset = 0;     // -input_zero_point, in [-127, 128]
  int32_t output_offset = 0;    // output_zero_point, in [-128, 127]
  int32_t activation_min = -128;
  int32_t activation_max = 127;  // activation_min <= activation_max, both in [-128, 127]
  const int32_t* multiplier = nullptr;  // [out_features], from quantize_multiplier()
  const int32_t* shift = nullptr;       // [out_features], in [-31, 30]
  // Optional [out_features]: sum_i W[o][i], precomputed once per layer (weights are constant),
  // e.g. with weight_sums_s8() at configure time. The VNNI path needs these sums; without them it
  // computes them on every call, which costs a second dot product per weight. Ignored by the
  // other paths. Must match the weights exactly, or the VNNI result is wrong.
  const int32_t* weight_sums = nullptr;
  // Optional: the same weights in fc_pack_weights_s8's layout, for the Cortex-M DSP path (the
  // others ignore it). Must match the weights exactly, or every path but the reference differs.
  const int16_t* packed_weights = nullptr;
};

// The packed weights of the Cortex-M DSP path: int16, four output rows interleaved per step of
// four inputs, zero-padded to multiples of 4 (two SMLAD operands per 64-bit load, no sign
// extension at run time). Bytes of the packed form of an [out][in] matrix on this CPU: 0 where
// no kernel uses it (x86) or beyond kMaxPackedFcFeatures; then leave packed_weights null.
constexpr int32_t kMaxPackedFcFeatures = 1024;
size_t fc_packed_weights_bytes(int32_t out_features, int32_t in_features);
// Fills dst (fc_packed_weights_bytes() bytes, 8-byte aligned) from row-major weights. O(out * in).
// Errors: kInvalidArgument (null, misaligned, dst_bytes too small), kUnsupported (bytes are 0).
Status fc_pack_weights_s8(const int8_t* weights, int32_t out_features, int32_t in_features, int16_t* dst,
                          size_t dst_bytes);

// sums[o] = sum_i weights[o][i] for a [out][in] weight matrix. O(out * in).
void weight_sums_s8(const int8_t* weights, int32_t out_features, int32_t in_features, int32_t* sums);

// 4096 features keep |acc| < 2^31: 4096 * 128 * 255 + |bias| (bias <= 2^30 by contract).
constexpr int32_t kMaxFcFeatures = 4096;

enum class KernelPath : uint8_t { kAuto, kReference, kAvx2, kAvxVnni, kArmDsp };

// The path kAuto resolves to on this CPU.
KernelPath best_kernel_path();
bool kernel_path_available(KernelPath path);
const char* kernel_path_name(KernelPath path);

size_t fully_connected_s8_get_buffer_size(const FcDims& dims);

// input [batches][in], weights [out][in], bias [out] (nullable), output [batches][out].
// Errors: kInvalidArgument (null pointers, dimensions or quantization parameters out of
// range), kUnsupported (an explicit path this CPU lacks). Output is untouched on error.
Status fully_connected_s8(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                          const int8_t* weights, const int32_t* bias, int8_t* output,
                          KernelPath path = KernelPath::kAuto);

}  // namespace xd::nn
