// The Cortex-M DSP-extension path of fully_connected_s8 (Armv7E-M: Cortex-M4/M7/M33), the
// CMSIS-NN arm_nn_vec_mat_mult_t_s8 scheme: four int8 at a time are sign-extended into two
// int16 pairs (SXTB16 of the word and of the word rotated by 8), the input offset is added in
// the same step (SXTAB16), and SMLAD adds both pair products to the accumulator.
//
// Bit-identity with the reference: x + input_offset lies in [-255, 255] (exact in int16), each
// SMLAD adds two exact products of at most 128 * 255, and the row sum stays below 2^31 by the
// kMaxFcFeatures contract: integer addition in any order gives the reference's acc exactly.
// Two output rows share each loaded input word. Rows need no alignment (unaligned LDR).
#include "fully_connected_internal.h"

#if defined(__ARM_FEATURE_DSP)
#include <arm_acle.h>
#include <string.h>

namespace xd::nn::detail {
namespace {

inline uint32_t load_word(const int8_t* p) {
  uint32_t v;
  memcpy(&v, p, sizeof(v));  // one LDR: the M7 allows unaligned word loads
  return v;
}
inline uint32_t rotate8(uint32_t v) { return (v >> 8) | (v << 24); }  // folds into SXTB16's ROR

// Input bytes [x0 x1 x2 x3] + offset as int16 pairs: even = (x0, x2), odd = (x1, x3).
struct InputPairs {
  int16x2_t even, odd;
};
inline InputPairs input_pairs(const int8_t* x, int16x2_t offset_pair) {
  const uint32_t v = load_word(x);
  return {__sxtab16(offset_pair, static_cast<int8x4_t>(v)),
          __sxtab16(offset_pair, static_cast<int8x4_t>(rotate8(v)))};
}
inline int32_t dot4(const int8_t* w, const InputPairs& x, int32_t acc) {
  const uint32_t v = load_word(w);
  acc = __smlad(__sxtb16(static_cast<int8x4_t>(v)), x.even, acc);
  return __smlad(__sxtb16(static_cast<int8x4_t>(rotate8(v))), x.odd, acc);
}

}  // namespace

bool cpu_has_arm_dsp() { return true; }

void fully_connected_s8_arm_dsp(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t out = dims.out_features;
  const int32_t vec_end = in - in % 4;
  const uint32_t off16 = static_cast<uint16_t>(static_cast<int16_t>(quant.input_offset));
  const int16x2_t offset_pair = static_cast<int16x2_t>(off16 | (off16 << 16));
  for (int32_t b = 0; b < dims.batches; ++b) {
    const int8_t* x = input + static_cast<size_t>(b) * in;
    int8_t* y = output + static_cast<size_t>(b) * out;
    int32_t o = 0;
    for (; o + 2 <= out; o += 2) {
      const int8_t* w0 = weights + static_cast<size_t>(o) * in;
      const int8_t* w1 = w0 + in;
      int32_t acc0 = bias != nullptr ? bias[o] : 0;
      int32_t acc1 = bias != nullptr ? bias[o + 1] : 0;
      for (int32_t i = 0; i < vec_end; i += 4) {
        const InputPairs xp = input_pairs(x + i, offset_pair);
        acc0 = dot4(w0 + i, xp, acc0);
        acc1 = dot4(w1 + i, xp, acc1);
      }
      for (int32_t i = vec_end; i < in; ++i) {
        const int32_t xi = x[i] + quant.input_offset;
        acc0 += w0[i] * xi;
        acc1 += w1[i] * xi;
      }
      y[o] = finish_output(acc0, quant.multiplier[o], quant.shift[o], quant);
      y[o + 1] = finish_output(acc1, quant.multiplier[o + 1], quant.shift[o + 1], quant);
    }
    if (o < out) {  // an odd last row
      const int8_t* w0 = weights + static_cast<size_t>(o) * in;
      int32_t acc0 = bias != nullptr ? bias[o] : 0;
      for (int32_t i = 0; i < vec_end; i += 4) acc0 = dot4(w0 + i, input_pairs(x + i, offset_pair), acc0);
      for (int32_t i = vec_end; i < in; ++i) acc0 += w0[i] * (x[i] + quant.input_offset);
      y[o] = finish_output(acc0, quant.multiplier[o], quant.shift[o], quant);
    }
  }
}

}  // namespace xd::nn::detail

#else

namespace xd::nn::detail {

bool cpu_has_arm_dsp() { return false; }
void fully_connected_s8_arm_dsp(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output) {
  fully_connected_s8_reference(dims, quant, input, weights, bias, output);
}

}  // namespace xd::nn::detail

#endif
