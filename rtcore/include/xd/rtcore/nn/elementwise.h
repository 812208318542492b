// The int8 activations and element-wise ops a small denoiser needs.
//  - lookup_s8: any pointwise activation (SiLU, Mish, GELU, tanh) as a 256-entry table built
//    offline by the exporter for the input and output quantization; bit-exact everywhere.
//  - relu_s8: max(x, zero_point) in place (or fuse it into fully_connected_s8).
//  - add_s8: y = requant(a) + requant(b), the residual connection, with per-input rescaling.
// Cost: O(count). Nothing allocates; in == out is allowed. add_s8 runs eight lanes at a time
// with AVX2 where the CPU has it, bit-identical to its scalar loop.
#pragma once
#include <stdint.h>

#include "xd/rtcore/status.h"

namespace xd::nn {

// table[q + 128] is the output for input code q.
Status lookup_s8(const int8_t* in, int8_t* out, int32_t count, const int8_t* table256);

Status relu_s8(const int8_t* in, int8_t* out, int32_t count, int32_t zero_point);

struct AddQuant {
  int32_t a_offset = 0, b_offset = 0;  // -zero_point of each input
  int32_t a_multiplier = 0, a_shift = 0;
  int32_t b_multiplier = 0, b_shift = 0;
  int32_t left_shift = 20;              // headroom before rescaling, as TFLite (20 for int8)
  int32_t output_offset = 0;
  int32_t output_multiplier = 0, output_shift = 0;
  int32_t activation_min = -128, activation_max = 127;
};
// real_a = (a + a_offset) * s_a etc.; multipliers come from quantize_multiplier of
// s_a / (2 max(s_a, s_b)), s_b / (2 max(s_a, s_b)) and 2 max(s_a, s_b) / (2^left_shift s_out).
Status add_s8(const int8_t* a, const int8_t* b, int8_t* out, int32_t count, const AddQuant& q);

}  // namespace xd::nn
