#include "xd/rtcore/nn/elementwise.h"

#include "xd/rtcore/nn/quantization.h"

#if defined(XD_HAVE_AVX2_PATH)
#include <immintrin.h>

#include "requantize_x86.h"
#endif

namespace xd::nn {
namespace {

// add_one for a_shift, b_shift, output_shift <= 0 (the packs' case): the same bits through
// requantize_right, about 3x fewer instructions where the 64-bit arithmetic is slow (Cortex-M).
// The inputs (|a + offset| <= 383, shifted by <= 20) are below 2^29, so their rescaling always
// takes requantize_right_small; the sum takes it when it fits (always, for the packs' scales).
int8_t add_one_right(int8_t a, int8_t b, const AddQuant& q) {
  const int32_t av = (a + q.a_offset) * (1 << q.left_shift);
  const int32_t bv = (b + q.b_offset) * (1 << q.left_shift);
  const int32_t sum = requantize_right_small(av, q.a_multiplier, -q.a_shift) +
                      requantize_right_small(bv, q.b_multiplier, -q.b_shift);
  int32_t y = (requantize_right_small_fits(sum, q.output_shift)
                   ? requantize_right_small(sum, q.output_multiplier, -q.output_shift)
                   : requantize_right(sum, q.output_multiplier, -q.output_shift)) +
              q.output_offset;
  y = y < q.activation_min ? q.activation_min : y > q.activation_max ? q.activation_max : y;
  return static_cast<int8_t>(y);
}

int8_t add_one(int8_t a, int8_t b, const AddQuant& q) {
  const int32_t av = (a + q.a_offset) * (1 << q.left_shift);
  const int32_t bv = (b + q.b_offset) * (1 << q.left_shift);
  const int32_t sum = requantize(av, q.a_multiplier, q.a_shift) + requantize(bv, q.b_multiplier, q.b_shift);
  int32_t y = requantize(sum, q.output_multiplier, q.output_shift) + q.output_offset;
  y = y < q.activation_min ? q.activation_min : y > q.activation_max ? q.activation_max : y;
  return static_cast<int8_t>(y);
}

#if defined(XD_HAVE_AVX2_PATH)
// Eight elements per step with the same integer steps as add_one (shifts <= 0 only).
__attribute__((target("avx2"))) int32_t add_s8_avx2(const int8_t* a, const int8_t* b, int8_t* out, int32_t count,
                                                    const AddQuant& q) {
  const __m256i a_offset = _mm256_set1_epi32(q.a_offset), b_offset = _mm256_set1_epi32(q.b_offset);
  const __m256i a_mult = _mm256_set1_epi32(q.a_multiplier), b_mult = _mm256_set1_epi32(q.b_multiplier);
  const __m256i a_right = _mm256_set1_epi32(-q.a_shift), b_right = _mm256_set1_epi32(-q.b_shift);
  const __m256i o_mult = _mm256_set1_epi32(q.output_multiplier), o_right = _mm256_set1_epi32(-q.output_shift);
  const __m256i o_offset = _mm256_set1_epi32(q.output_offset);
  const __m256i lo = _mm256_set1_epi32(q.activation_min), hi = _mm256_set1_epi32(q.activation_max);
  const __m128i left = _mm_cvtsi32_si128(q.left_shift);
  int32_t i = 0;
  for (; i + 8 <= count; i += 8) {
    const __m256i av = _mm256_sll_epi32(
        _mm256_add_epi32(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(a + i))), a_offset), left);
    const __m256i bv = _mm256_sll_epi32(
        _mm256_add_epi32(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(b + i))), b_offset), left);
    const __m256i sum = _mm256_add_epi32(detail::requantize8(av, a_mult, a_right), detail::requantize8(bv, b_mult, b_right));
    __m256i y = _mm256_add_epi32(detail::requantize8(sum, o_mult, o_right), o_offset);
    y = _mm256_min_epi32(_mm256_max_epi32(y, lo), hi);
    int32_t lanes[8];
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(lanes), y);
    for (int k = 0; k < 8; ++k) out[i + k] = static_cast<int8_t>(lanes[k]);
  }
  return i;
}
#endif

}  // namespace

Status lookup_s8(const int8_t* in, int8_t* out, int32_t count, const int8_t* table256) {
  if (in == nullptr || out == nullptr || table256 == nullptr || count < 0) return Status::kInvalidArgument;
  for (int32_t i = 0; i < count; ++i) out[i] = table256[in[i] + 128];
  return Status::kOk;
}

Status relu_s8(const int8_t* in, int8_t* out, int32_t count, int32_t zero_point) {
  if (in == nullptr || out == nullptr || count < 0 || zero_point < -128 || zero_point > 127) {
    return Status::kInvalidArgument;
  }
  const int8_t floor = static_cast<int8_t>(zero_point);
  for (int32_t i = 0; i < count; ++i) out[i] = in[i] < floor ? floor : in[i];
  return Status::kOk;
}

Status add_s8(const int8_t* a, const int8_t* b, int8_t* out, int32_t count, const AddQuant& q) {
  if (a == nullptr || b == nullptr || out == nullptr || count < 0) return Status::kInvalidArgument;
  if (q.left_shift < 0 || q.left_shift > 20 || q.activation_min > q.activation_max ||
      q.activation_min < -128 || q.activation_max > 127) {
    return Status::kInvalidArgument;
  }
  int32_t done = 0;
#if defined(XD_HAVE_AVX2_PATH)
  if (q.a_shift <= 0 && q.b_shift <= 0 && q.output_shift <= 0 && __builtin_cpu_supports("avx2")) {
    done = add_s8_avx2(a, b, out, count, q);
  }
#endif
  const bool right_shifts = q.a_shift <= 0 && q.b_shift <= 0 && q.output_shift <= 0 && q.a_shift >= -31 &&
                            q.b_shift >= -31 && q.output_shift >= -31 && q.a_multiplier >= 0 &&
                            q.b_multiplier >= 0 && q.output_multiplier >= 0 && q.a_offset >= -255 &&
                            q.a_offset <= 255 && q.b_offset >= -255 && q.b_offset <= 255;
  if (right_shifts) {
    const AddQuant local = q;  // the int8 stores may alias q: keep its fields in registers
    for (int32_t i = done; i < count; ++i) out[i] = add_one_right(a[i], b[i], local);
  } else {
    for (int32_t i = done; i < count; ++i) out[i] = add_one(a[i], b[i], q);
  }
  return Status::kOk;
}

}  // namespace xd::nn
