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

#include <string.h>

#include "requantize_x86.h"

namespace xd::nn::detail {
namespace {

#define XD_AVX2 __attribute__((target("avx2"))) inline
#define XD_VNNI __attribute__((target("avx2,avxvnni"))) inline

// Lane k of the result is the sum of the eight lanes of a_k.
XD_AVX2 __m256i horizontal_sum8(__m256i a0, __m256i a1, __m256i a2, __m256i a3, __m256i a4, __m256i a5,
                                __m256i a6, __m256i a7) {
  const __m256i u0 = _mm256_hadd_epi32(_mm256_hadd_epi32(a0, a1), _mm256_hadd_epi32(a2, a3));  // [0123|0123]
  const __m256i u1 = _mm256_hadd_epi32(_mm256_hadd_epi32(a4, a5), _mm256_hadd_epi32(a6, a7));  // [4567|4567]
  return _mm256_add_epi32(_mm256_permute2x128_si256(u0, u1, 0x20), _mm256_permute2x128_si256(u0, u1, 0x31));
}

// A block: up to 8 (output row, input row) dot products in the 8 lanes of one vector.
// Lane k is (row o0 + k % rows_per_lane_group, batch b0 + k / rows_per_lane_group).
struct Block {
  int32_t o0 = 0;      // first output row
  int32_t rows = 0;    // output rows in the block (<= 8 for one input row, <= 4 for two)
  int32_t inputs = 1;  // input rows: 1 or 2
  const int8_t* w[8] = {};
  const int8_t* x[2] = {};
  int8_t* y[2] = {};
};

constexpr int32_t kRowsSingle = 8, kRowsPair = 4;

// The last in % step bytes of each row, copied into zeroed step-wide buffers, so that the tail
// runs as one more vector step: zero weights make the padding's products zero whatever the
// padded input is, and nothing is read past a row's end.
struct PaddedTail {
  alignas(32) int8_t w[8][32];
  alignas(32) int8_t x[2][32];
  PaddedTail(const Block& blk, int32_t vec_end, int32_t in, int32_t rows_used) {
    memset(this, 0, sizeof(*this));
    for (int r = 0; r < rows_used; ++r) memcpy(w[r], blk.w[r] + vec_end, static_cast<size_t>(in - vec_end));
    for (int b = 0; b < blk.inputs; ++b) memcpy(x[b], blk.x[b] + vec_end, static_cast<size_t>(in - vec_end));
  }
};

// The per-output-row values v[o0 .. o0 + group) in the block's lane order (full blocks only).
XD_AVX2 __m256i row_values(const Block& blk, const int32_t* v) {
  if (blk.inputs == 1) return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + blk.o0));
  return _mm256_broadcastsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v + blk.o0)));
}

// Scalar part shared by both paths: lanes hold the vector part of each dot; add the tail
// [vec_end, in) and the bias, requantize, clamp, store. A full block is requantized 8 lanes at
// once (requantize8_any_shift), a partial one lane by lane: the same integer steps either way.
template <int group>  // lanes per input row: kRowsSingle or kRowsPair (a constant: no divisions)
XD_AVX2 __attribute__((always_inline)) void finish_block_of(const Block& blk, __m256i lanes, int32_t vec_end,
                                                            int32_t in, int32_t tail_offset,
                                                            const FcQuant& quant, const int32_t* bias) {
  alignas(32) int32_t dot[8];
  if (blk.rows == group) {
    // Full block: all in vectors (the kernels pass vec_end == in: their tails are padded steps).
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
    __m256i q = _mm256_add_epi32(
        requantize8_any_shift(lanes, row_values(blk, quant.multiplier), row_values(blk, quant.shift)),
        _mm256_set1_epi32(quant.output_offset));
    q = _mm256_max_epi32(q, _mm256_set1_epi32(quant.activation_min));
    q = _mm256_min_epi32(q, _mm256_set1_epi32(quant.activation_max));
    // Clamped to int8 already, so the saturating packs are exact: bytes 0-3 are lanes 0-3.
    const __m256i bytes = _mm256_packs_epi16(_mm256_packs_epi32(q, q), _mm256_setzero_si256());
    const int32_t low = _mm_cvtsi128_si32(_mm256_castsi256_si128(bytes));
    const int32_t high = _mm_cvtsi128_si32(_mm256_extracti128_si256(bytes, 1));
    memcpy(blk.y[0] + blk.o0, &low, 4);
    memcpy(group == kRowsPair ? blk.y[1] + blk.o0 : blk.y[0] + blk.o0 + 4, &high, 4);
    return;
  }
  // A partial block (the last rows of a layer whose width is not a multiple of the group).
  _mm256_store_si256(reinterpret_cast<__m256i*>(dot), lanes);
  for (int k = 0; k < 8; ++k) {
    const int r = k % group, b = k / group;
    if (r >= blk.rows || b >= blk.inputs) continue;
    const int32_t o = blk.o0 + r;
    for (int32_t i = vec_end; i < in; ++i)
      dot[k] += static_cast<int32_t>(blk.w[r][i]) * (blk.x[b][i] + tail_offset);
    if (bias != nullptr) dot[k] += bias[o];
    blk.y[b][o] = finish_output(dot[k], quant.multiplier[o], quant.shift[o], quant);
  }
}

// Inlined into each kernel's block loop: a call per block costed ~20 % of the epilogue.
XD_AVX2 __attribute__((always_inline)) void finish_block(const Block& blk, __m256i lanes, int32_t vec_end,
                                                         int32_t in, int32_t tail_offset,
                                                         const FcQuant& quant, const int32_t* bias) {
  if (blk.inputs == 2) {
    finish_block_of<kRowsPair>(blk, lanes, vec_end, in, tail_offset, quant, bias);
  } else {
    finish_block_of<kRowsSingle>(blk, lanes, vec_end, in, tail_offset, quant, bias);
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
      for (int r = 0; r < group; ++r)
        blk.w[r] = weights + static_cast<size_t>(o0 + (r < blk.rows ? r : 0)) * in;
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

// Eight named accumulators (a struct, not an array: they stay in registers).
struct Acc8 {
  __m256i a0, a1, a2, a3, a4, a5, a6, a7;
  XD_AVX2 void clear() { a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = _mm256_setzero_si256(); }
  XD_AVX2 __m256i sum() const { return horizontal_sum8(a0, a1, a2, a3, a4, a5, a6, a7); }
};

// One step of 16 inputs: rows w[0..3] x inputs (xa, xb) into a0-a3 / a4-a7.
XD_AVX2 void avx2_pair_step(Acc8& c, const int8_t* const* w, int32_t i, const int8_t* xa, const int8_t* xb,
                            __m256i offset) {
  const __m256i x0 = _mm256_add_epi16(widen16(xa), offset), x1 = _mm256_add_epi16(widen16(xb), offset);
  const __m256i v0 = widen16(w[0] + i), v1 = widen16(w[1] + i), v2 = widen16(w[2] + i),
                v3 = widen16(w[3] + i);
  c.a0 = _mm256_add_epi32(c.a0, _mm256_madd_epi16(v0, x0));
  c.a1 = _mm256_add_epi32(c.a1, _mm256_madd_epi16(v1, x0));
  c.a2 = _mm256_add_epi32(c.a2, _mm256_madd_epi16(v2, x0));
  c.a3 = _mm256_add_epi32(c.a3, _mm256_madd_epi16(v3, x0));
  c.a4 = _mm256_add_epi32(c.a4, _mm256_madd_epi16(v0, x1));
  c.a5 = _mm256_add_epi32(c.a5, _mm256_madd_epi16(v1, x1));
  c.a6 = _mm256_add_epi32(c.a6, _mm256_madd_epi16(v2, x1));
  c.a7 = _mm256_add_epi32(c.a7, _mm256_madd_epi16(v3, x1));
}
// One step of 16 inputs: rows w[0..7] x one input.
XD_AVX2 void avx2_single_step(Acc8& c, const int8_t* const* w, int32_t i, const int8_t* xa, __m256i offset) {
  const __m256i x0 = _mm256_add_epi16(widen16(xa), offset);
  c.a0 = madd_acc(c.a0, w[0] + i, x0);
  c.a1 = madd_acc(c.a1, w[1] + i, x0);
  c.a2 = madd_acc(c.a2, w[2] + i, x0);
  c.a3 = madd_acc(c.a3, w[3] + i, x0);
  c.a4 = madd_acc(c.a4, w[4] + i, x0);
  c.a5 = madd_acc(c.a5, w[5] + i, x0);
  c.a6 = madd_acc(c.a6, w[6] + i, x0);
  c.a7 = madd_acc(c.a7, w[7] + i, x0);
}
// The same shapes for AVX-VNNI, 32 inputs a step.
XD_VNNI void vnni_pair_step(Acc8& c, const int8_t* const* w, int32_t i, const int8_t* xa, const int8_t* xb,
                            __m256i flip) {
  const __m256i x0 = load_u8(xa, flip), x1 = load_u8(xb, flip);
  const __m256i v0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w[0] + i));
  const __m256i v1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w[1] + i));
  const __m256i v2 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w[2] + i));
  const __m256i v3 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w[3] + i));
  c.a0 = _mm256_dpbusd_avx_epi32(c.a0, x0, v0);
  c.a1 = _mm256_dpbusd_avx_epi32(c.a1, x0, v1);
  c.a2 = _mm256_dpbusd_avx_epi32(c.a2, x0, v2);
  c.a3 = _mm256_dpbusd_avx_epi32(c.a3, x0, v3);
  c.a4 = _mm256_dpbusd_avx_epi32(c.a4, x1, v0);
  c.a5 = _mm256_dpbusd_avx_epi32(c.a5, x1, v1);
  c.a6 = _mm256_dpbusd_avx_epi32(c.a6, x1, v2);
  c.a7 = _mm256_dpbusd_avx_epi32(c.a7, x1, v3);
}
XD_VNNI void vnni_single_step(Acc8& c, const int8_t* const* w, int32_t i, const int8_t* xa, __m256i flip) {
  const __m256i x0 = load_u8(xa, flip);
  c.a0 = dp(c.a0, x0, w[0] + i);
  c.a1 = dp(c.a1, x0, w[1] + i);
  c.a2 = dp(c.a2, x0, w[2] + i);
  c.a3 = dp(c.a3, x0, w[3] + i);
  c.a4 = dp(c.a4, x0, w[4] + i);
  c.a5 = dp(c.a5, x0, w[5] + i);
  c.a6 = dp(c.a6, x0, w[6] + i);
  c.a7 = dp(c.a7, x0, w[7] + i);
}

}  // namespace

bool cpu_has_avx2() { return __builtin_cpu_supports("avx2"); }

__attribute__((target("avx2"))) void fully_connected_s8_avx2(const FcDims& dims, const FcQuant& quant,
                                                             const int8_t* input, const int8_t* weights,
                                                             const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t vec_end = in - in % 16;
  const __m256i offset = _mm256_set1_epi16(static_cast<int16_t>(quant.input_offset));
  for_each_block(
      dims, input, weights, output, [&](const Block& blk) __attribute__((target("avx2"))) {
        Acc8 acc;
        acc.clear();
        if (blk.inputs == 2) {  // 4 rows x 2 inputs
          for (int32_t i = 0; i < vec_end; i += 16)
            avx2_pair_step(acc, blk.w, i, blk.x[0] + i, blk.x[1] + i, offset);
          if (vec_end < in) {
            const PaddedTail t(blk, vec_end, in, kRowsPair);
            const int8_t* w[8] = {t.w[0], t.w[1], t.w[2], t.w[3]};
            avx2_pair_step(acc, w, 0, t.x[0], t.x[1], offset);
          }
        } else {  // 8 rows x 1 input
          for (int32_t i = 0; i < vec_end; i += 16) avx2_single_step(acc, blk.w, i, blk.x[0] + i, offset);
          if (vec_end < in) {
            const PaddedTail t(blk, vec_end, in, kRowsSingle);
            const int8_t* w[8] = {t.w[0], t.w[1], t.w[2], t.w[3], t.w[4], t.w[5], t.w[6], t.w[7]};
            avx2_single_step(acc, w, 0, t.x[0], offset);
          }
        }
        finish_block(blk, acc.sum(), in, in, quant.input_offset, quant, bias);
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

__attribute__((target("avx2,avxvnni"))) void fully_connected_s8_avx_vnni(
    const FcDims& dims, const FcQuant& quant, const int8_t* input, const int8_t* weights, const int32_t* bias,
    int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t vec_end = in - in % 32;
  const __m256i flip = _mm256_set1_epi8(static_cast<char>(0x80));
  const int32_t offset_from_u8 = quant.input_offset - 128;
  for_each_block(
      dims, input, weights, output, [&](const Block& blk) __attribute__((target("avx2,avxvnni"))) {
        Acc8 acc;
        acc.clear();
        const int32_t group = blk.inputs == 2 ? kRowsPair : kRowsSingle;
        if (blk.inputs == 2) {  // 4 rows x 2 inputs: each weight load feeds both inputs
          for (int32_t i = 0; i < vec_end; i += 32)
            vnni_pair_step(acc, blk.w, i, blk.x[0] + i, blk.x[1] + i, flip);
          if (vec_end < in) {
            const PaddedTail t(blk, vec_end, in, kRowsPair);
            const int8_t* w[8] = {t.w[0], t.w[1], t.w[2], t.w[3]};
            vnni_pair_step(acc, w, 0, t.x[0], t.x[1], flip);
          }
        } else {
          for (int32_t i = 0; i < vec_end; i += 32) vnni_single_step(acc, blk.w, i, blk.x[0] + i, flip);
          if (vec_end < in) {
            const PaddedTail t(blk, vec_end, in, kRowsSingle);
            const int8_t* w[8] = {t.w[0], t.w[1], t.w[2], t.w[3], t.w[4], t.w[5], t.w[6], t.w[7]};
            vnni_single_step(acc, w, 0, t.x[0], flip);
          }
        }
        // lanes = sum w x_u over the whole row (the padded tail adds zero products); add
        // (off - 128) * sum w.
        __m256i lanes = acc.sum();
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
        finish_block(blk, lanes, in, in, 128, quant, bias);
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
