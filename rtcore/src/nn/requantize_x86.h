// Private to rtcore's x86 kernels: requantize() for eight int32 lanes (AVX2), bit-identical
// to the scalar version in xd/rtcore/nn/quantization.h. Include only under XD_HAVE_AVX2_PATH.
#pragma once
#include <immintrin.h>
#include <stdint.h>

namespace xd::nn::detail {

// requantize() (quantization.h) for eight lanes at once, for shifts <= 0 only (no left shift).
// The same integer steps as the scalar code, so the result is bit-identical:
//   srdhm(a, m) = sign(a) * ((|a| m + 2^30 - [a < 0]) >> 31)   (m in [0, 2^31))
// is exactly saturating_rounding_doubling_high_mul's rounding, then rounding_divide_by_pot.
__attribute__((target("avx2"))) inline __m256i requantize8(__m256i a, __m256i multiplier,
                                                           __m256i right_shift) {
  const __m256i negative = _mm256_srli_epi32(a, 31);  // 1 where a < 0
  const __m256i magnitude = _mm256_abs_epi32(a);      // INT32_MIN stays 2^31 as unsigned: fine
  const __m256i nudge =
      _mm256_sub_epi64(_mm256_set1_epi64x(1ll << 30), _mm256_and_si256(negative, _mm256_set1_epi64x(1)));
  const __m256i nudge_odd = _mm256_sub_epi64(_mm256_set1_epi64x(1ll << 30), _mm256_srli_epi64(negative, 32));
  const __m256i even =
      _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epu32(magnitude, multiplier), nudge), 31);
  const __m256i odd = _mm256_srli_epi64(
      _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(magnitude, 32), _mm256_srli_epi64(multiplier, 32)),
                       nudge_odd),
      31);
  const __m256i high =
      _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0xAA);  // products < 2^62: 31 bits left
  const __m256i x = _mm256_sign_epi32(high, a);                    // a == 0 gives 0, as does the scalar path
  // rounding_divide_by_pot(x, e): (x >> e) + (remainder > (mask >> 1) + [x < 0]).
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, right_shift), one);
  const __m256i remainder = _mm256_and_si256(x, mask);
  const __m256i threshold = _mm256_add_epi32(_mm256_srli_epi32(mask, 1), _mm256_srli_epi32(x, 31));
  return _mm256_sub_epi32(_mm256_srav_epi32(x, right_shift), _mm256_cmpgt_epi32(remainder, threshold));
}

// requantize() for eight lanes with any shift in [-31, 30]: a left shift saturates like the
// scalar code (acc * 2^left clamped to int32), then requantize8 with the right shift (0 there).
__attribute__((target("avx2"))) inline __m256i requantize8_any_shift(__m256i acc, __m256i multiplier,
                                                                     __m256i shift) {
  const __m256i zero = _mm256_setzero_si256();
  const __m256i left = _mm256_max_epi32(shift, zero);
  const __m256i right = _mm256_max_epi32(_mm256_sub_epi32(zero, shift), zero);
  const __m256i shifted = _mm256_sllv_epi32(acc, left);
  const __m256i overflow =
      _mm256_xor_si256(_mm256_cmpeq_epi32(_mm256_srav_epi32(shifted, left), acc), _mm256_set1_epi32(-1));
  const __m256i saturated = _mm256_blendv_epi8(_mm256_set1_epi32(INT32_MAX), _mm256_set1_epi32(INT32_MIN),
                                               _mm256_cmpgt_epi32(zero, acc));
  return requantize8(_mm256_blendv_epi8(shifted, saturated, overflow), multiplier, right);
}

}  // namespace xd::nn::detail
