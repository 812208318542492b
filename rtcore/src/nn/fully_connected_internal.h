// Private to the fully-connected kernels: the per-path entry points after validation.
#pragma once
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/nn/quantization.h"

namespace xd::nn::detail {

// requant(acc) + output offset, clamped to the activation range. Inline: it runs per output.
inline int8_t finish_output(int32_t acc, int32_t multiplier, int32_t shift, const FcQuant& quant) {
  int32_t y = requantize(acc, multiplier, shift) + quant.output_offset;
  if (y < quant.activation_min) y = quant.activation_min;
  if (y > quant.activation_max) y = quant.activation_max;
  return static_cast<int8_t>(y);
}
void fully_connected_s8_reference(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                  const int8_t* weights, const int32_t* bias, int8_t* output);
// Defined only when the x86 paths are compiled; the cpu_has_* functions are false otherwise.
bool cpu_has_avx2();
bool cpu_has_avx_vnni();
void fully_connected_s8_avx2(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                             const int8_t* weights, const int32_t* bias, int8_t* output);
void fully_connected_s8_avx_vnni(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                 const int8_t* weights, const int32_t* bias, int8_t* output);
// Armv7E-M DSP extension (SMLAD/SXTB16); cpu_has_arm_dsp() is a compile-time fact there.
// Uses quant.packed_weights when set (the fc_pack_weights_s8 layout), else the int8 rows.
bool cpu_has_arm_dsp();
size_t fc_packed_weights_bytes_arm_dsp(int32_t out_features, int32_t in_features);  // 0: not there
void fc_pack_weights_arm_dsp(const int8_t* weights, int32_t out_features, int32_t in_features, int16_t* dst);
// The DSP path's CMSIS-NN loop over int8 rows (no widened copy): what it runs for in > 1024,
// and the firmware benchmark's baseline (the kernel before the packed and widened loops).
void fully_connected_s8_arm_dsp_cmsis(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                      const int8_t* weights, const int32_t* bias, int8_t* output);
void fully_connected_s8_arm_dsp(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output);

// The float GEMV at AVX2 + FMA (x86-64 only; cpu_has_avx2_fma() is false elsewhere). relu:
// clamp at 0 after the bias. Used by fully_connected_f32 for kNone and kRelu.
bool cpu_has_avx2_fma();
void fully_connected_f32_avx2_fma(const FcDims& dims, const float* input, const float* weights,
                                  const float* bias, bool relu, float* output);

}  // namespace xd::nn::detail
