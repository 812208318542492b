// The x86 paths of fully_connected_s8 (AVX2, AVX-VNNI). Compiled with per-function target
// attributes, so the library runs on any x86-64 and picks a path only when the CPU reports it.
//
// Shape: a block of 8 accumulators, each a YMM register for the whole input loop: 8 weight
// rows x 1 input row, or 4 weight rows x 2 input rows when the batch has a pair left (the
// planner's CFG pair), so that every weight load feeds two rows. The accumulators are named
// values, never an indexed array: GCC keeps an array of __m256i in memory when an index is not
// a constant, and the loads/stores per multiply-add cost more than the arithmetic.
//
// Bit-identity with the reference: x + input_offset is exact in int16, every product and
// madd pair sum is an exact int32 (|w (x + off)| <= 128 * 255), and row sums stay below 2^31 by
// the kMaxFcFeatures contract, so reordering the additions cannot change the result.
#include "fully_connected_internal.h"

#if defined(XD_HAVE_AVX2_PATH)
#include <cpuid.h>
#include <immintrin.h>

#include <atomic>

#include "requantize_x86.h"

namespace xd::nn::detail {
namespace {

#define XD_AVX2 __attribute__((target("avx2"))) inline
#define XD_VNNI __attribute__((target("avx2,avxvnni"))) inline

// Lane k of the result is the sum of the eight lanes of a_k.
XD_AVX2 __m256i horizontal_sum8(__m256i a0, __m256i a1, __m256i a2, __m256i a3, __m256i a4, __m256i a5, __m256i a6,
                                __m256i a7) {
  const __m256i u0 = _mm256_hadd_epi32(_mm256_hadd_epi32(a0, a1), _mm256_hadd_epi32(a2, a3));  // [0123|0123]
  const __m256i u1 = _mm256_hadd_epi32(_mm256_hadd_epi32(a4, a5), _mm256_hadd_epi32(a6, a7));  // [4567|4567]
  return _mm256_add_epi32(_mm256_permute2x128_si256(u0, u1, 0x20), _mm256_permute2x128_si256(u0, u1, 0x31));
}

// A block: up to 8 (output row, input row) dot products in the 8 lanes of one vector.
// Lane k is (row o0 + k % rows_per_lane_group, batch b0 + k / rows_per_lane_group).
struct Block {
  int32_t o0 = 0;       // first output row
  int32_t rows = 0;     // output rows in the block (<= 8 for one input row, <= 4 for two)
  int32_t inputs = 1;   // input rows: 1 or 2
  const int8_t* w[8] = {};
  const int8_t* x[2] = {};
  int8_t* y[2] = {};
};

constexpr int32_t kRowsSingle = 8, kRowsPair = 4;

// The per-output-row values v[o0 .. o0 + group) in the block's lane order (full blocks only).
XD_AVX2 __m256i row_values(const Block& blk, const int32_t* v) {
  if (blk.inputs == 1) return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + blk.o0));
  return _mm256_broadcastsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v + blk.o0)));
}

// Scalar part shared by both paths: lanes hold the vector part of each dot; add the tail
// [vec_end, in) and the bias, requantize, clamp, store. With every shift <= 0 and a full block,
// the 8 lanes are requantized at once (requantize8); otherwise lane by lane, same result.
XD_AVX2 void finish_block(const Block& blk, __m256i lanes, int32_t vec_end, int32_t in, int32_t tail_offset,
                          const FcQuant& quant, const int32_t* bias) {
  const int32_t group = blk.inputs == 2 ? kRowsPair : kRowsSingle;
  alignas(32) int32_t dot[8];
  if (blk.rows == group) {
    // Full block: the common case stays in vectors unless there is a tail to add.
    if (vec_end < in) {
      _mm256_store_si256(reinterpret_cast<__m256i*>(dot), lanes);
      for (int k = 0; k < 8; ++k) {
        const int8_t* w = blk.w[k % group];
        const int8_t* x = blk.x[k / group];
        for (int32_t i = vec_end; i < in; ++i) dot[k] += static_cast<int32_t>(w[i]) * (x[i] + tail_offset);
      }
      lanes = _mm256_load_si256(reinterpret_cast<const __m256i*>(dot));
    }
    if (bias != nullptr) lanes = _mm256_add_epi32(lanes, row_values(blk, bias));
    const __m256i shift = row_values(blk, quant.shift);
    if (_mm256_movemask_epi8(_mm256_cmpgt_epi32(shift, _mm256_setzero_si256())) == 0) {
      __m256i q = _mm256_add_epi32(
          requantize8(lanes, row_values(blk, quant.multiplier), _mm256_sub_epi32(_mm256_setzero_si256(), shift)),
          _mm256_set1_epi32(quant.output_offset));
      q = _mm256_max_epi32(q, _mm256_set1_epi32(quant.activation_min));
      q = _mm256_min_epi32(q, _mm256_set1_epi32(quant.activation_max));
      _mm256_store_si256(reinterpret_cast<__m256i*>(dot), q);
      for (int k = 0; k < 8; ++k) blk.y[k / group][blk.o0 + k % group] = static_cast<int8_t>(dot[k]);
      return;
    }
    _mm256_store_si256(reinterpret_cast<__m256i*>(dot), lanes);  // bias and tail included
    for (int k = 0; k < 8; ++k) {
      const int32_t o = blk.o0 + k % group;
      blk.y[k / group][o] = finish_output(dot[k], quant.multiplier[o], quant.shift[o], quant);
    }
    return;
  }
  // A partial block (the last rows of a layer whose width is not a multiple of the group).
  _mm256_store_si256(reinterpret_cast<__m256i*>(dot), lanes);
  for (int k = 0; k < 8; ++k) {
    const int r = k % group, b = k / group;
    if (r >= blk.rows || b >= blk.inputs) continue;
    const int32_t o = blk.o0 + r;
    for (int32_t i = vec_end; i < in; ++i) dot[k] += static_cast<int32_t>(blk.w[r][i]) * (blk.x[b][i] + tail_offset);
    if (bias != nullptr) dot[k] += bias[o];
    blk.y[b][o] = finish_output(dot[k], quant.multiplier[o], quant.shift[o], quant);
  }
}

// Runs every block of a layer: pairs of input rows while two are left, then single rows.
// Dots(blk, lanes_out) is the path's vector part.
template <typename Dots>
XD_AVX2 void for_each_block(const FcDims& dims, const int8_t* input, const int8_t* weights, int8_t* output,
                            Dots&& dots) {
  const int32_t in = dims.in_features, out = dims.out_features;
  for (int32_t b = 0; b < dims.batches;) {
    Block blk;
    blk.inputs = dims.batches - b >= 2 ? 2 : 1;
    const int32_t group = blk.inputs == 2 ? kRowsPair : kRowsSingle;
    for (int j = 0; j < blk.inputs; ++j) {
      blk.x[j] = input + static_cast<size_t>(b + j) * in;
      blk.y[j] = output + static_cast<size_t>(b + j) * out;
    }
    for (int32_t o0 = 0; o0 < out; o0 += group) {
      blk.o0 = o0;
      blk.rows = out - o0 < group ? out - o0 : group;
      for (int r = 0; r < group; ++r) blk.w[r] = weights + static_cast<size_t>(o0 + (r < blk.rows ? r : 0)) * in;
      dots(blk);
    }
    b += blk.inputs;
  }
}

// ---- AVX2: int16 madd of widened weights and x + offset, 16 inputs a step.
XD_AVX2 __m256i widen16(const int8_t* p) {
  return _mm256_cvtepi8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}
XD_AVX2 __m256i madd_acc(__m256i acc, const int8_t* w, __m256i x16) {
  return _mm256_add_epi32(acc, _mm256_madd_epi16(widen16(w), x16));
}

// ---- AVX-VNNI: vpdpbusd multiplies unsigned by signed bytes and sums each group of four into
// an int32 lane, without saturation. With x_u = x + 128 (an XOR with 0x80):
//   sum w (x + off) = sum w x_u + (off - 128) sum w,
// with sum w precomputed (FcQuant::weight_sums) or taken with x_u = 1. Every partial sum is an
// exact int32 (|w x_u| <= 128 * 255), so the result equals the reference bit for bit.
XD_VNNI __m256i load_u8(const int8_t* x, __m256i flip) {
  return _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(x)), flip);
}
XD_VNNI __m256i dp(__m256i acc, __m256i xu, const int8_t* w) {
  return _mm256_dpbusd_avx_epi32(acc, xu, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w)));
}

}  // namespace

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }

__attribute__((target("avx2"))) void fully_connected_s8_avx2(const FcDims& dims, const FcQuant& quant,
                                                             const int8_t* input, const int8_t* weights,
                                                             const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t vec_end = in - in % 16;
  const __m256i offset = _mm256_set1_epi16(static_cast<int16_t>(quant.input_offset));
  for_each_block(dims, input, weights, output, [&](const Block& blk) __attribute__((target("avx2"))) {
    __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
    const int8_t *w0 = blk.w[0], *w1 = blk.w[1], *w2 = blk.w[2], *w3 = blk.w[3];
    if (blk.inputs == 2) {  // 4 rows x 2 inputs
      for (int32_t i = 0; i < vec_end; i += 16) {
        const __m256i x0 = _mm256_add_epi16(widen16(blk.x[0] + i), offset);
        const __m256i x1 = _mm256_add_epi16(widen16(blk.x[1] + i), offset);
        const __m256i v0 = widen16(w0 + i), v1 = widen16(w1 + i), v2 = widen16(w2 + i), v3 = widen16(w3 + i);
        a0 = _mm256_add_epi32(a0, _mm256_madd_epi16(v0, x0));
        a1 = _mm256_add_epi32(a1, _mm256_madd_epi16(v1, x0));
        a2 = _mm256_add_epi32(a2, _mm256_madd_epi16(v2, x0));
        a3 = _mm256_add_epi32(a3, _mm256_madd_epi16(v3, x0));
        a4 = _mm256_add_epi32(a4, _mm256_madd_epi16(v0, x1));
        a5 = _mm256_add_epi32(a5, _mm256_madd_epi16(v1, x1));
        a6 = _mm256_add_epi32(a6, _mm256_madd_epi16(v2, x1));
        a7 = _mm256_add_epi32(a7, _mm256_madd_epi16(v3, x1));
      }
    } else {  // 8 rows x 1 input
      const int8_t *w4 = blk.w[4], *w5 = blk.w[5], *w6 = blk.w[6], *w7 = blk.w[7];
      for (int32_t i = 0; i < vec_end; i += 16) {
        const __m256i x0 = _mm256_add_epi16(widen16(blk.x[0] + i), offset);
        a0 = madd_acc(a0, w0 + i, x0);
        a1 = madd_acc(a1, w1 + i, x0);
        a2 = madd_acc(a2, w2 + i, x0);
        a3 = madd_acc(a3, w3 + i, x0);
        a4 = madd_acc(a4, w4 + i, x0);
        a5 = madd_acc(a5, w5 + i, x0);
        a6 = madd_acc(a6, w6 + i, x0);
        a7 = madd_acc(a7, w7 + i, x0);
      }
    }
    finish_block(blk, horizontal_sum8(a0, a1, a2, a3, a4, a5, a6, a7), vec_end, in, quant.input_offset, quant,
                 bias);
  });
}

// CPUID leaf 7, sub-leaf 1, EAX bit 4 is AVX-VNNI (read directly: clang 14's
// __builtin_cpu_supports does not know "avxvnni"). AVX2 implies the OS saves the YMM state.
// The answer is cached: CPUID is a VM exit under a hypervisor (measured ~8 us here), and the
// dispatch asks on every kernel call.
bool cpu_has_avx_vnni() {
  static std::atomic<int> cached{-1};  // -1 unknown, 0 no, 1 yes; racing first calls agree
  int known = cached.load(std::memory_order_relaxed);
  if (known < 0) {
    unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
    known = __builtin_cpu_supports("avx2") && __get_cpuid_count(7, 1, &eax, &ebx, &ecx, &edx) != 0 &&
                    ((eax >> 4) & 1u) != 0
                ? 1
                : 0;
    cached.store(known, std::memory_order_relaxed);
  }
  return known == 1;
}

__attribute__((target("avx2,avxvnni"))) void fully_connected_s8_avx_vnni(const FcDims& dims, const FcQuant& quant,
                                                                         const int8_t* input, const int8_t* weights,
                                                                         const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t vec_end = in - in % 32;
  const __m256i flip = _mm256_set1_epi8(static_cast<char>(0x80));
  const int32_t offset_from_u8 = quant.input_offset - 128;
  for_each_block(dims, input, weights, output, [&](const Block& blk) __attribute__((target("avx2,avxvnni"))) {
    __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
    const int8_t *w0 = blk.w[0], *w1 = blk.w[1], *w2 = blk.w[2], *w3 = blk.w[3];
    const int32_t group = blk.inputs == 2 ? kRowsPair : kRowsSingle;
    if (blk.inputs == 2) {  // 4 rows x 2 inputs: each weight load feeds both inputs
      for (int32_t i = 0; i < vec_end; i += 32) {
        const __m256i x0 = load_u8(blk.x[0] + i, flip), x1 = load_u8(blk.x[1] + i, flip);
        const __m256i v0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w0 + i));
        const __m256i v1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w1 + i));
        const __m256i v2 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w2 + i));
        const __m256i v3 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w3 + i));
        a0 = _mm256_dpbusd_avx_epi32(a0, x0, v0);
        a1 = _mm256_dpbusd_avx_epi32(a1, x0, v1);
        a2 = _mm256_dpbusd_avx_epi32(a2, x0, v2);
        a3 = _mm256_dpbusd_avx_epi32(a3, x0, v3);
        a4 = _mm256_dpbusd_avx_epi32(a4, x1, v0);
        a5 = _mm256_dpbusd_avx_epi32(a5, x1, v1);
        a6 = _mm256_dpbusd_avx_epi32(a6, x1, v2);
        a7 = _mm256_dpbusd_avx_epi32(a7, x1, v3);
      }
    } else {
      const int8_t *w4 = blk.w[4], *w5 = blk.w[5], *w6 = blk.w[6], *w7 = blk.w[7];
      for (int32_t i = 0; i < vec_end; i += 32) {
        const __m256i x0 = load_u8(blk.x[0] + i, flip);
        a0 = dp(a0, x0, w0 + i);
        a1 = dp(a1, x0, w1 + i);
        a2 = dp(a2, x0, w2 + i);
        a3 = dp(a3, x0, w3 + i);
        a4 = dp(a4, x0, w4 + i);
        a5 = dp(a5, x0, w5 + i);
        a6 = dp(a6, x0, w6 + i);
        a7 = dp(a7, x0, w7 + i);
      }
    }
    // lanes = sum w x_u over [0, vec_end); add (off - 128) * sum w over the whole row. The tail
    // [vec_end, in) is then added by finish_block on x_u = x + 128 (tail_offset 128).
    __m256i lanes = horizontal_sum8(a0, a1, a2, a3, a4, a5, a6, a7);
    __m256i sums;
    if (quant.weight_sums != nullptr && blk.rows == group) {
      sums = row_values(blk, quant.weight_sums);
    } else {
      alignas(32) int32_t s[8];
      for (int k = 0; k < 8; ++k) {
        const int r = k % group;
        const int32_t o = blk.o0 + (r < blk.rows ? r : 0);
        s[k] = quant.weight_sums != nullptr ? quant.weight_sums[o] : 0;
        if (quant.weight_sums == nullptr) {
          const int8_t* w = blk.w[r < blk.rows ? r : 0];
          for (int32_t i = 0; i < in; ++i) s[k] += w[i];
        }
      }
      sums = _mm256_load_si256(reinterpret_cast<const __m256i*>(s));
    }
    lanes = _mm256_add_epi32(lanes, _mm256_mullo_epi32(_mm256_set1_epi32(offset_from_u8), sums));
    finish_block(blk, lanes, vec_end, in, 128, quant, bias);
  });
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
