// The x86 paths of fully_connected_s8 (AVX2, AVX-VNNI). Compiled with per-function target
// attributes, so the library runs on any x86-64 and picks a path only when the CPU reports it.
//
// Bit-identity with the reference: x + input_offset is exact in int16, every product and
// madd pair sum is an exact int32 (|w (x + off)| <= 128 * 255), and row sums stay below 2^31 by
// the kMaxFcFeatures contract, so reordering the additions cannot change the result.
#include "fully_connected_internal.h"

#if defined(XD_HAVE_AVX2_PATH)
#include <cpuid.h>
#include <immintrin.h>

#include "requantize_x86.h"

namespace xd::nn::detail {
namespace {

constexpr int kRowsPerBlock = 4;

__attribute__((target("avx2"))) inline int32_t horizontal_sum(__m256i v) {
  const __m128i sum128 = _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  const __m128i sum64 = _mm_add_epi32(sum128, _mm_shuffle_epi32(sum128, 0x4e));
  const __m128i sum32 = _mm_add_epi32(sum64, _mm_shuffle_epi32(sum64, 0xb1));
  return _mm_cvtsi128_si32(sum32);
}

__attribute__((target("avx2"))) inline __m256i widen16(const int8_t* p) {
  return _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}

// Sums of eight accumulators: lane r of the result is the sum of acc[r]'s eight lanes.
__attribute__((target("avx2"))) inline __m256i horizontal_sum8(const __m256i* acc) {
  const __m256i t0 = _mm256_hadd_epi32(acc[0], acc[1]);
  const __m256i t1 = _mm256_hadd_epi32(acc[2], acc[3]);
  const __m256i t2 = _mm256_hadd_epi32(acc[4], acc[5]);
  const __m256i t3 = _mm256_hadd_epi32(acc[6], acc[7]);
  const __m256i u0 = _mm256_hadd_epi32(t0, t1);  // [0 1 2 3 | 0 1 2 3] halves
  const __m256i u1 = _mm256_hadd_epi32(t2, t3);  // [4 5 6 7 | 4 5 6 7] halves
  return _mm256_add_epi32(_mm256_permute2x128_si256(u0, u1, 0x20), _mm256_permute2x128_si256(u0, u1, 0x31));
}

}  // namespace

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }

__attribute__((target("avx2"))) void fully_connected_s8_avx2(const FcDims& dims, const FcQuant& quant,
                                                             const int8_t* input, const int8_t* weights,
                                                             const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t out = dims.out_features;
  const int32_t vec_end = in - in % 16;
  const __m256i offset = _mm256_set1_epi16(static_cast<int16_t>(quant.input_offset));

  for (int32_t b = 0; b < dims.batches; ++b) {
    const int8_t* x = input + static_cast<size_t>(b) * in;
    int8_t* y = output + static_cast<size_t>(b) * out;
    for (int32_t o0 = 0; o0 < out; o0 += kRowsPerBlock) {
      const int32_t rows = out - o0 < kRowsPerBlock ? out - o0 : kRowsPerBlock;
      const int8_t* w[kRowsPerBlock];
      for (int r = 0; r < kRowsPerBlock; ++r) w[r] = weights + static_cast<size_t>(o0 + (r < rows ? r : 0)) * in;
      __m256i acc[kRowsPerBlock] = {_mm256_setzero_si256(), _mm256_setzero_si256(), _mm256_setzero_si256(),
                                    _mm256_setzero_si256()};
      for (int32_t i = 0; i < vec_end; i += 16) {
        // x + input_offset is in [-255, 255]: exact in int16, so madd sums exact products.
        const __m256i xv = _mm256_add_epi16(widen16(x + i), offset);
        for (int r = 0; r < kRowsPerBlock; ++r) {
          acc[r] = _mm256_add_epi32(acc[r], _mm256_madd_epi16(widen16(w[r] + i), xv));
        }
      }
      for (int r = 0; r < rows; ++r) {
        int32_t dot = horizontal_sum(acc[r]);
        for (int32_t i = vec_end; i < in; ++i) dot += static_cast<int32_t>(w[r][i]) * (x[i] + quant.input_offset);
        const int32_t o = o0 + r;
        y[o] = finish_output((bias != nullptr ? bias[o] : 0) + dot, quant.multiplier[o], quant.shift[o], quant);
      }
    }
  }
}

// AVX-VNNI: vpdpbusd multiplies unsigned by signed bytes and sums each group of four into an
// int32 lane, without saturation. With x_u = x + 128 (an XOR with 0x80):
//   sum w (x + off) = sum w x_u + (off - 128) sum w,
// and sum w comes from the same instruction with x_u = 1. Every partial sum is an exact int32
// (|w x_u| <= 128 * 255), so the result equals the reference bit for bit.
// CPUID leaf 7, sub-leaf 1, EAX bit 4 is AVX-VNNI (read directly: clang 14's
// __builtin_cpu_supports does not know "avxvnni"). AVX2 implies the OS saves the YMM state.
bool cpu_has_avx_vnni() {
  if (!__builtin_cpu_supports("avx2")) return false;
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (__get_cpuid_count(7, 1, &eax, &ebx, &ecx, &edx) == 0) return false;
  return (eax >> 4) & 1u;
}

__attribute__((target("avx2,avxvnni"))) void fully_connected_s8_avx_vnni(const FcDims& dims, const FcQuant& quant,
                                                                         const int8_t* input, const int8_t* weights,
                                                                         const int32_t* bias, int8_t* output) {
  constexpr int kRows = 8;
  const int32_t in = dims.in_features;
  const int32_t out = dims.out_features;
  const int32_t vec_end = in - in % 32;
  const __m256i flip = _mm256_set1_epi8(static_cast<char>(0x80));
  const __m256i ones = _mm256_set1_epi8(1);
  const int32_t offset_from_u8 = quant.input_offset - 128;
  const bool have_sums = quant.weight_sums != nullptr;

  for (int32_t b = 0; b < dims.batches; ++b) {
    const int8_t* x = input + static_cast<size_t>(b) * in;
    int8_t* y = output + static_cast<size_t>(b) * out;
    for (int32_t o0 = 0; o0 < out; o0 += kRows) {
      const int32_t rows = out - o0 < kRows ? out - o0 : kRows;
      const int8_t* w[kRows];
      for (int r = 0; r < kRows; ++r) w[r] = weights + static_cast<size_t>(o0 + (r < rows ? r : 0)) * in;
      __m256i acc[kRows], wsum[kRows];
      for (int r = 0; r < kRows; ++r) acc[r] = wsum[r] = _mm256_setzero_si256();
      for (int32_t i = 0; i < vec_end; i += 32) {
        const __m256i xu = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(x + i)), flip);
        for (int r = 0; r < kRows; ++r) {
          const __m256i wv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w[r] + i));
          acc[r] = _mm256_dpbusd_avx_epi32(acc[r], xu, wv);
          if (!have_sums) wsum[r] = _mm256_dpbusd_avx_epi32(wsum[r], ones, wv);
        }
      }
      // A full block of 8 rows with no left shifts: reduce, requantize and clamp 8 lanes at once.
      if (rows == kRows && have_sums) {
        const __m256i shift = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(quant.shift + o0));
        if (_mm256_movemask_epi8(_mm256_cmpgt_epi32(shift, _mm256_setzero_si256())) == 0) {
          int32_t tail[kRows] = {};
          for (int r = 0; r < kRows; ++r) {
            for (int32_t i = vec_end; i < in; ++i) tail[r] += static_cast<int32_t>(w[r][i]) * (x[i] + 128);
          }
          __m256i dot = _mm256_add_epi32(horizontal_sum8(acc), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(tail)));
          dot = _mm256_add_epi32(dot, _mm256_mullo_epi32(_mm256_set1_epi32(offset_from_u8),
                                                         _mm256_loadu_si256(reinterpret_cast<const __m256i*>(quant.weight_sums + o0))));
          if (bias != nullptr) dot = _mm256_add_epi32(dot, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bias + o0)));
          const __m256i multiplier = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(quant.multiplier + o0));
          __m256i q = _mm256_add_epi32(requantize8(dot, multiplier, _mm256_sub_epi32(_mm256_setzero_si256(), shift)),
                                       _mm256_set1_epi32(quant.output_offset));
          q = _mm256_max_epi32(q, _mm256_set1_epi32(quant.activation_min));
          q = _mm256_min_epi32(q, _mm256_set1_epi32(quant.activation_max));
          int32_t lanes[kRows];
          _mm256_storeu_si256(reinterpret_cast<__m256i*>(lanes), q);
          for (int r = 0; r < kRows; ++r) y[o0 + r] = static_cast<int8_t>(lanes[r]);
          continue;
        }
      }
      for (int r = 0; r < rows; ++r) {
        const int32_t o = o0 + r;
        // With precomputed sums, the tail's weights are in them too: take the tail's x_u part.
        int32_t dot = horizontal_sum(acc[r]);
        if (have_sums) {
          for (int32_t i = vec_end; i < in; ++i) dot += static_cast<int32_t>(w[r][i]) * (x[i] + 128);
          dot += offset_from_u8 * quant.weight_sums[o];
        } else {
          dot += offset_from_u8 * horizontal_sum(wsum[r]);
          for (int32_t i = vec_end; i < in; ++i) dot += static_cast<int32_t>(w[r][i]) * (x[i] + quant.input_offset);
        }
        y[o] = finish_output((bias != nullptr ? bias[o] : 0) + dot, quant.multiplier[o], quant.shift[o], quant);
      }
    }
  }
}

}  // namespace xd::nn::detail

#else

namespace xd::nn::detail {

bool cpu_has_avx2() { return false; }
bool cpu_has_avx_vnni() { return false; }
void fully_connected_s8_avx2(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                             const int8_t* weights, const int32_t* bias, int8_t* output) {
  fully_connected_s8_reference(dims, quant, input, weights, bias, output);
}
void fully_connected_s8_avx_vnni(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                 const int8_t* weights, const int32_t* bias, int8_t* output) {
  fully_connected_s8_reference(dims, quant, input, weights, bias, output);
}

}  // namespace xd::nn::detail

#endif
