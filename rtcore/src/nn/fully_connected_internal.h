// Private to the fully-connected kernels: the per-path entry points after validation.
#pragma once
#include "xd/rtcore/nn/fully_connected.h"

namespace xd::nn::detail {

int8_t finish_output(int32_t acc, int32_t multiplier, int32_t shift, const FcQuant& quant);
void fully_connected_s8_reference(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                  const int8_t* weights, const int32_t* bias, int8_t* output);
// Defined only when the AVX2 path is compiled; cpu_has_avx2() is false otherwise.
bool cpu_has_avx2();
void fully_connected_s8_avx2(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                             const int8_t* weights, const int32_t* bias, int8_t* output);

}  // namespace xd::nn::detail
