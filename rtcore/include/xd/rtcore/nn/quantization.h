// Fixed-point requantization shared bit-for-bit by the host exporter and the onboard kernels
// (the TFLite / CMSIS-NN scheme). A real multiplier M in (0, 2^31) is stored as
// (multiplier, shift) with M = multiplier * 2^(shift - 31), multiplier in [2^30, 2^31).
#pragma once
#include <stdint.h>

#include "xd/rtcore/status.h"

namespace xd::nn {

// Splits a real multiplier into (multiplier, shift); no libm. real = 0 gives (0, 0).
// Errors: kInvalidArgument for real < 0, NaN, or real >= 2^31 / real < 2^-31 (out of range).
Status quantize_multiplier(double real, int32_t* multiplier, int32_t* shift);

// round(a * b / 2^31) with saturation at INT32_MAX for (INT32_MIN, INT32_MIN).
inline int32_t saturating_rounding_doubling_high_mul(int32_t a, int32_t b) {
  if (a == INT32_MIN && b == INT32_MIN) return INT32_MAX;
  const int64_t ab = static_cast<int64_t>(a) * static_cast<int64_t>(b);
  const int64_t nudge = ab >= 0 ? (1ll << 30) : (1 - (1ll << 30));
  return static_cast<int32_t>((ab + nudge) / (1ll << 31));
}

// x / 2^exponent, rounded half away from zero. exponent in [0, 31].
inline int32_t rounding_divide_by_pot(int32_t x, int32_t exponent) {
  const int32_t mask = static_cast<int32_t>((1ll << exponent) - 1);
  const int32_t remainder = x & mask;
  const int32_t threshold = (mask >> 1) + (x < 0 ? 1 : 0);
  return (x >> exponent) + (remainder > threshold ? 1 : 0);
}

// acc * M for M = (multiplier, shift) as above. shift in [-31, 30].
inline int32_t requantize(int32_t acc, int32_t multiplier, int32_t shift) {
  const int32_t left = shift > 0 ? shift : 0;
  const int32_t right = shift > 0 ? 0 : -shift;
  const int64_t shifted = static_cast<int64_t>(acc) * (1ll << left);
  const int32_t clamped = shifted > INT32_MAX ? INT32_MAX
                          : shifted < INT32_MIN ? INT32_MIN
                                                : static_cast<int32_t>(shifted);
  return rounding_divide_by_pot(saturating_rounding_doubling_high_mul(clamped, multiplier), right);
}

// requantize(acc, multiplier, -right) for multiplier >= 0 and right in [0, 31], bit for bit,
// in 32-bit steps around one 32 x 32 -> 64 multiply (the kernels' per-output hot path):
// (a * m + 2^30) >> 31 equals the nudged, truncating division above for either sign of a * m
// (both are floor((a * m + 2^30) / 2^31)), and the shift is rounding_divide_by_pot's form.
inline int32_t requantize_right(int32_t acc, int32_t multiplier, int32_t right) {
  const int64_t ab = static_cast<int64_t>(acc) * static_cast<int64_t>(multiplier);
  const int32_t high = static_cast<int32_t>(static_cast<uint64_t>(ab + (1ll << 30)) >> 31);
  const int32_t mask = static_cast<int32_t>((1u << right) - 1u);
  const int32_t threshold = (mask >> 1) - (high >> 31);  // + 1 when high < 0
  return (high >> right) + ((high & mask) > threshold ? 1 : 0);
}

// requantize_right for |acc| < 2^29 (the kernels' accumulators, the residual adds' inputs),
// three instructions shorter: floor((high + c) / 2^r) with c = (2^r - [high < 0]) >> 1 equals
// rounding_divide_by_pot(high, r) (for r >= 1, c = 2^(r-1) - [high < 0] lies in [0, 2^r), and
// floor((high + c) / 2^r) = floor(high / 2^r) + [rem + c >= 2^r]; for r = 0 both are high);
// |high| < 2^29 keeps high + c inside int32.
inline bool requantize_right_small_fits(int32_t acc, int32_t shift) {
  return shift <= 0 && static_cast<uint32_t>(acc) + (1u << 29) < (1u << 30);  // unsigned: no overflow
}
inline int32_t requantize_right_small(int32_t acc, int32_t multiplier, int32_t right) {
  const int64_t ab = static_cast<int64_t>(acc) * static_cast<int64_t>(multiplier);
  const int32_t high = static_cast<int32_t>(static_cast<uint64_t>(ab + (1ll << 30)) >> 31);
  const int32_t c = static_cast<int32_t>(((1u << right) - (static_cast<uint32_t>(high) >> 31)) >> 1);
  return (high + c) >> right;
}

// float <-> int8 with scale and zero point: q = clamp(round_half_away(x / scale) + zp).
// NaN maps to the zero point. No libm.
void quantize_f32_s8(const float* in, int8_t* out, int32_t count, float scale, int32_t zero_point);
void dequantize_s8_f32(const int8_t* in, float* out, int32_t count, float scale, int32_t zero_point);

}  // namespace xd::nn
