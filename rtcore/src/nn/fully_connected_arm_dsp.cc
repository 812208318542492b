// The Cortex-M DSP-extension paths of fully_connected_s8 (Armv7E-M: Cortex-M4/M7/M33).
//
// Packed weights (FcQuant::packed_weights, fc_pack_weights_s8): the weights as int16, four
// output rows interleaved per step of four inputs, so that one 64-bit load (LDRD) gives two
// ready SMLAD operands and no weight needs a sign extension at run time. The activations of
// the one or two batch rows in flight are widened once per call (x + input_offset as int16,
// zero-padded to the step) into a stack buffer, so the inner loop is loads and SMLADs only:
// batch 1 keeps 4 rows in flight (one activation load feeds 8 SMLADs), batch 2 keeps 2 rows
// x 2 batch rows (one weight load feeds 4). The int32 accumulators of a call land in a stack
// buffer and are requantized in a separate loop (timed as its own stage by the stage profile).
//
// Row-major weights (no packed form): CMSIS-NN's arm_nn_vec_mat_mult_t_s8 scheme. SXTAB16
// adds the input offset while sign-extending two int8 pairs, SXTB16 (with the ROR 8 folded
// in) extends the weights, SMLAD accumulates two products; two output rows share each input.
//
// Bit-identity with the reference: x + input_offset lies in [-255, 255] (exact in int16), each
// SMLAD adds two exact products of at most 128 * 255, and the row sum stays below 2^31 by the
// kMaxFcFeatures contract: integer addition in any order gives the reference's acc exactly.
#include "fully_connected_internal.h"
#include "xd/rtcore/stage_profile.h"

#if defined(__ARM_FEATURE_DSP)
#include <arm_acle.h>
#include <stddef.h>
#include <string.h>

namespace xd::nn::detail {
namespace {

inline uint32_t load_word(const void* p) {
  uint32_t v;
  memcpy(&v, p, sizeof(v));  // one LDR: the M7 allows unaligned word loads
  return v;
}
inline uint32_t rotate8(uint32_t v) { return (v >> 8) | (v << 24); }  // folds into SXTB16's ROR

// ---- row-major int8 weights -------------------------------------------------------------

constexpr int32_t kStepInputs = 4;
constexpr int32_t kMaxRowsFcFeatures = 1024;  // wider: row_major_wide (no widened copy on the stack)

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

// in > kMaxRowsFcFeatures: the CMSIS-NN scheme, two rows per pass, no widened copy.
void row_major_wide(const FcDims& dims, const FcQuant& quant, const int8_t* input, const int8_t* weights,
                    const int32_t* bias, int8_t* output) {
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

// Activations for the int8-row loops: x + offset widened once per call into SXTB16's pair order,
// per step of 4 inputs the words (x0, x2), (x1, x3) of batch row 0, then of batch row 1 when two
// rows are interleaved (kRows = 2). Only whole steps; the in % 4 tail stays scalar.
template <int32_t kRows>
void widen_pairs(const int8_t* x, int32_t in, int32_t offset, uint32_t* dst, int32_t row) {
  const uint32_t off16 = static_cast<uint16_t>(static_cast<int16_t>(offset));
  const int16x2_t offset_pair = static_cast<int16x2_t>(off16 | (off16 << 16));
  dst += 2 * row;
  for (int32_t i = 0; i + 4 <= in; i += 4, dst += 2 * kRows) {
    const uint32_t v = load_word(x + i);
    dst[0] = static_cast<uint32_t>(__sxtab16(offset_pair, static_cast<int8x4_t>(v)));
    dst[1] = static_cast<uint32_t>(__sxtab16(offset_pair, static_cast<int8x4_t>(rotate8(v))));
  }
}

// Two batch rows x one weight row per step: LDM of both rows' 4 widened inputs, one LDR of 4
// weights, two SXTB16 (the second with ROR 8), four SMLADs: 8 instructions per 8 multiply-adds.
#define XD_ROWS2_STEP                   \
  "ldmia %[x]!, {r8, r9, r10, r11}\n\t" \
  "ldr %[t0], [%[w]], #4\n\t"           \
  "sxtb16 %[t1], %[t0]\n\t"             \
  "sxtb16 %[t0], %[t0], ror #8\n\t"     \
  "smlad %[p], %[t1], r8, %[p]\n\t"     \
  "smlad %[p], %[t0], r9, %[p]\n\t"     \
  "smlad %[q], %[t1], r10, %[q]\n\t"    \
  "smlad %[q], %[t0], r11, %[q]\n\t"

// One weight row against one batch row: LDRD of the widened inputs, LDR, SXTB16 x2, SMLAD x2.
#define XD_ROWS1_STEP                  \
  "ldrd %[x0], %[x1], [%[x]], #8\n\t"  \
  "ldr %[t0], [%[w]], #4\n\t"          \
  "sxtb16 %[t1], %[t0]\n\t"            \
  "sxtb16 %[t0], %[t0], ror #8\n\t"    \
  "smlad %[p], %[t1], %[x0], %[p]\n\t" \
  "smlad %[p], %[t0], %[x1], %[p]\n\t"

// acc (and acc_z for the second batch row) += row . x over whole steps; the weight row needs no
// alignment (LDR), the widened inputs are 8-byte aligned.
__attribute__((always_inline)) inline void rows_dot_batch2(const int8_t* w, const uint32_t* xs, int32_t steps,
                                                           int32_t* acc, int32_t* acc_z) {
  int32_t p = *acc, q = *acc_z;
  uint32_t t0, t1;
  const uint32_t* x = xs;
  const uint32_t* const x_end4 = xs + 4 * (steps / 4 * 4);
  const uint32_t* const x_end = xs + 4 * steps;
  asm volatile(
      "cmp %[x], %[x_end4]\n\t"
      "beq 2f\n\t"
      "1:\n\t" XD_ROWS2_STEP XD_ROWS2_STEP XD_ROWS2_STEP XD_ROWS2_STEP
      "cmp %[x], %[x_end4]\n\t"
      "bne 1b\n\t"
      "2:\n\t"
      "cmp %[x], %[x_end]\n\t"
      "beq 3f\n\t" XD_ROWS2_STEP
      "b 2b\n\t"
      "3:\n\t"
      : [p] "+r"(p), [q] "+r"(q), [x] "+r"(x), [w] "+r"(w), [t0] "=&r"(t0), [t1] "=&r"(t1)
      : [x_end4] "r"(x_end4), [x_end] "r"(x_end)
      : "r8", "r9", "r10", "r11", "cc", "memory");
  *acc = p;
  *acc_z = q;
}

// Two weight rows x two batch rows per step: one LDM of both batch rows' inputs feeds both
// weight rows: 15 instructions per 16 multiply-adds.
#define XD_ROWS2X2_STEP                   \
  "ldmia %[x]!, {r8, r9, r10, r11}\n\t"   \
  "ldr %[t0], [%[w0]], #4\n\t"            \
  "sxtb16 %[t1], %[t0]\n\t"               \
  "sxtb16 %[t0], %[t0], ror #8\n\t"       \
  "smlad %[p0], %[t1], r8, %[p0]\n\t"     \
  "smlad %[p0], %[t0], r9, %[p0]\n\t"     \
  "smlad %[q0], %[t1], r10, %[q0]\n\t"    \
  "smlad %[q0], %[t0], r11, %[q0]\n\t"    \
  "ldr %[t0], [%[w1]], #4\n\t"            \
  "sxtb16 %[t1], %[t0]\n\t"               \
  "sxtb16 %[t0], %[t0], ror #8\n\t"       \
  "smlad %[p1], %[t1], r8, %[p1]\n\t"     \
  "smlad %[p1], %[t0], r9, %[p1]\n\t"     \
  "smlad %[q1], %[t1], r10, %[q1]\n\t"    \
  "smlad %[q1], %[t0], r11, %[q1]\n\t"

// acc[0..1] (batch row 0, weight rows w0, w1) and acc[2..3] (batch row 1) over whole steps: one
// asm loop of 4-step rounds, one of single steps (each asm has one end register: 14 in use).
__attribute__((always_inline)) inline void rows2_dot_batch2(const int8_t* w0, const int8_t* w1, const uint32_t* xs,
                                                            int32_t steps, int32_t* acc) {
  int32_t p0 = 0, p1 = 0, q0 = 0, q1 = 0;
  uint32_t t0, t1;
  const uint32_t* x = xs;
  const uint32_t* const x_end4 = xs + 4 * (steps / 4 * 4);
  const uint32_t* const x_end = xs + 4 * steps;
  if (x != x_end4) {
    asm volatile("1:\n\t" XD_ROWS2X2_STEP XD_ROWS2X2_STEP XD_ROWS2X2_STEP XD_ROWS2X2_STEP
                 "cmp %[x], %[end]\n\t"
                 "bne 1b\n\t"
                 : [p0] "+r"(p0), [p1] "+r"(p1), [q0] "+r"(q0), [q1] "+r"(q1), [x] "+r"(x), [w0] "+r"(w0),
                   [w1] "+r"(w1), [t0] "=&r"(t0), [t1] "=&r"(t1)
                 : [end] "r"(x_end4)
                 : "r8", "r9", "r10", "r11", "cc", "memory");
  }
  if (x != x_end) {
    asm volatile("1:\n\t" XD_ROWS2X2_STEP
                 "cmp %[x], %[end]\n\t"
                 "bne 1b\n\t"
                 : [p0] "+r"(p0), [p1] "+r"(p1), [q0] "+r"(q0), [q1] "+r"(q1), [x] "+r"(x), [w0] "+r"(w0),
                   [w1] "+r"(w1), [t0] "=&r"(t0), [t1] "=&r"(t1)
                 : [end] "r"(x_end)
                 : "r8", "r9", "r10", "r11", "cc", "memory");
  }
  acc[0] = p0;
  acc[1] = p1;
  acc[2] = q0;
  acc[3] = q1;
}
#undef XD_ROWS2X2_STEP

// Two weight rows x one batch row per step: one LDRD of the inputs feeds both weight rows: 11
// instructions per 8 multiply-adds.
#define XD_ROWS2X1_STEP                      \
  "ldrd %[x0], %[x1], [%[x]], #8\n\t"        \
  "ldr %[t0], [%[w0]], #4\n\t"               \
  "sxtb16 %[t1], %[t0]\n\t"                  \
  "sxtb16 %[t0], %[t0], ror #8\n\t"          \
  "smlad %[p0], %[t1], %[x0], %[p0]\n\t"     \
  "smlad %[p0], %[t0], %[x1], %[p0]\n\t"     \
  "ldr %[t0], [%[w1]], #4\n\t"               \
  "sxtb16 %[t1], %[t0]\n\t"                  \
  "sxtb16 %[t0], %[t0], ror #8\n\t"          \
  "smlad %[p1], %[t1], %[x0], %[p1]\n\t"     \
  "smlad %[p1], %[t0], %[x1], %[p1]\n\t"

__attribute__((always_inline)) inline void rows2_dot_batch1(const int8_t* w0, const int8_t* w1, const uint32_t* xs,
                                                            int32_t steps, int32_t* acc) {
  int32_t p0 = 0, p1 = 0;
  uint32_t t0, t1, x0, x1;
  const uint32_t* x = xs;
  const uint32_t* const x_end4 = xs + 2 * (steps / 4 * 4);
  const uint32_t* const x_end = xs + 2 * steps;
  if (x != x_end4) {
    asm volatile("1:\n\t" XD_ROWS2X1_STEP XD_ROWS2X1_STEP XD_ROWS2X1_STEP XD_ROWS2X1_STEP
                 "cmp %[x], %[end]\n\t"
                 "bne 1b\n\t"
                 : [p0] "+r"(p0), [p1] "+r"(p1), [x] "+r"(x), [w0] "+r"(w0), [w1] "+r"(w1), [t0] "=&r"(t0),
                   [t1] "=&r"(t1), [x0] "=&r"(x0), [x1] "=&r"(x1)
                 : [end] "r"(x_end4)
                 : "cc", "memory");
  }
  if (x != x_end) {
    asm volatile("1:\n\t" XD_ROWS2X1_STEP
                 "cmp %[x], %[end]\n\t"
                 "bne 1b\n\t"
                 : [p0] "+r"(p0), [p1] "+r"(p1), [x] "+r"(x), [w0] "+r"(w0), [w1] "+r"(w1), [t0] "=&r"(t0),
                   [t1] "=&r"(t1), [x0] "=&r"(x0), [x1] "=&r"(x1)
                 : [end] "r"(x_end)
                 : "cc", "memory");
  }
  acc[0] = p0;
  acc[1] = p1;
}
#undef XD_ROWS2X1_STEP

__attribute__((always_inline)) inline void rows_dot_batch1(const int8_t* w, const uint32_t* xs, int32_t steps,
                                                           int32_t* acc) {
  int32_t p = *acc;
  uint32_t t0, t1, x0, x1;
  const uint32_t* x = xs;
  const uint32_t* const x_end4 = xs + 2 * (steps / 4 * 4);
  const uint32_t* const x_end = xs + 2 * steps;
  asm volatile(
      "cmp %[x], %[x_end4]\n\t"
      "beq 2f\n\t"
      "1:\n\t" XD_ROWS1_STEP XD_ROWS1_STEP XD_ROWS1_STEP XD_ROWS1_STEP
      "cmp %[x], %[x_end4]\n\t"
      "bne 1b\n\t"
      "2:\n\t"
      "cmp %[x], %[x_end]\n\t"
      "beq 3f\n\t" XD_ROWS1_STEP
      "b 2b\n\t"
      "3:\n\t"
      : [p] "+r"(p), [x] "+r"(x), [w] "+r"(w), [t0] "=&r"(t0), [t1] "=&r"(t1), [x0] "=&r"(x0), [x1] "=&r"(x1)
      : [x_end4] "r"(x_end4), [x_end] "r"(x_end)
      : "cc", "memory");
  *acc = p;
}
#undef XD_ROWS2_STEP
#undef XD_ROWS1_STEP

void requantize_row(const int32_t* acc, const int32_t* bias, const FcQuant& quant, int32_t out, int8_t* y);

void row_major(const FcDims& dims, const FcQuant& quant, const int8_t* input, const int8_t* weights,
               const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t out = dims.out_features;
  if (in > kMaxRowsFcFeatures || out > kMaxRowsFcFeatures) {
    row_major_wide(dims, quant, input, weights, bias, output);
    return;
  }
  const int32_t steps = in / kStepInputs;
  const int32_t vec_end = steps * kStepInputs;
  alignas(8) uint32_t xs[kMaxRowsFcFeatures / kStepInputs * 4];  // 4 KB: two rows' widened inputs
  alignas(8) int32_t acc[2][kMaxRowsFcFeatures];                 // 8 KB: their accumulators
  const bool profiled = xd_stage_profile_on() != 0;
  for (int32_t b = 0; b < dims.batches; b += 2) {
    const bool pair = b + 1 < dims.batches;
    const int8_t* x = input + static_cast<size_t>(b) * in;
    int8_t* y = output + static_cast<size_t>(b) * out;
    if (pair) {
      widen_pairs<2>(x, in, quant.input_offset, xs, 0);
      widen_pairs<2>(x + in, in, quant.input_offset, xs, 1);
    } else {
      widen_pairs<1>(x, in, quant.input_offset, xs, 0);
    }
    asm volatile("" ::: "memory");  // xs is complete before the loops read it
    const int8_t* w = weights;
    int32_t o = 0;
    for (; pair && o + 2 <= out; o += 2, w += 2 * in) {  // two weight rows share each input load
      int32_t r[4];
      rows2_dot_batch2(w, w + in, xs, steps, r);
      for (int32_t i = vec_end; i < in; ++i) {  // the in % 4 tail
        const int32_t xi = x[i] + quant.input_offset, zi = x[in + i] + quant.input_offset;
        r[0] += w[i] * xi;
        r[1] += w[in + i] * xi;
        r[2] += w[i] * zi;
        r[3] += w[in + i] * zi;
      }
      acc[0][o] = r[0];
      acc[0][o + 1] = r[1];
      acc[1][o] = r[2];
      acc[1][o + 1] = r[3];
    }
    for (; !pair && o + 2 <= out; o += 2, w += 2 * in) {
      int32_t r[2];
      rows2_dot_batch1(w, w + in, xs, steps, r);
      for (int32_t i = vec_end; i < in; ++i) {  // the in % 4 tail
        const int32_t xi = x[i] + quant.input_offset;
        r[0] += w[i] * xi;
        r[1] += w[in + i] * xi;
      }
      acc[0][o] = r[0];
      acc[0][o + 1] = r[1];
    }
    for (; o < out; ++o, w += in) {  // an odd last row
      int32_t a = 0, z = 0;
      if (pair) {
        rows_dot_batch2(w, xs, steps, &a, &z);
      } else {
        rows_dot_batch1(w, xs, steps, &a);
      }
      for (int32_t i = vec_end; i < in; ++i) {  // the in % 4 tail
        a += w[i] * (x[i] + quant.input_offset);
        if (pair) z += w[i] * (x[in + i] + quant.input_offset);
      }
      acc[0][o] = a;
      acc[1][o] = z;
    }
    const uint64_t mark = profiled ? xd_stage_profile_begin() : 0;
    requantize_row(acc[0], bias, quant, out, y);
    if (pair) requantize_row(acc[1], bias, quant, out, y + out);
    if (profiled) xd_stage_profile_end(XD_PROFILE_REQUANTIZE, mark);
  }
}

// ---- packed int16 weights ---------------------------------------------------------------

// Packed layout: groups of 4 rows (out padded to a multiple of 4), steps of 4 inputs (in
// padded to a multiple of 16 with zeros, so that the loops below run whole 4-step rounds); per
// group and step 16 int16: row 0's 4 weights, row 1's, 2's, 3's.
constexpr int32_t kGroupRows = 4;
constexpr int32_t kUnrollSteps = 4;
constexpr int32_t kBlockWeights = kGroupRows * kStepInputs;

int32_t padded_steps(int32_t in) {
  const int32_t round = kStepInputs * kUnrollSteps;
  return (in + round - 1) / round * kUnrollSteps;
}
int32_t padded_groups(int32_t out) { return (out + kGroupRows - 1) / kGroupRows; }

// x + offset as int16, zero-padded to steps * 4 (so padded weights meet zeros, never garbage);
// input i lands at xs[(i / 4) * kStride + i % 4] (stride 8 interleaves two batch rows per
// step). Per 4 inputs: LDR, SXTAB16 twice (the second with ROR 8), PKHBT/PKHTB back into
// input order, one STRD.
template <int32_t kStride>
void widen_input(const int8_t* x, int32_t in, int32_t offset, int32_t steps, int16_t* xs) {
  const uint32_t off16 = static_cast<uint16_t>(static_cast<int16_t>(offset));
  const uint32_t offset_pair = off16 | (off16 << 16);
  int16_t* dst = xs;
  const int8_t* const x_end = x + in / kStepInputs * kStepInputs;
  for (const int8_t* p = x; p != x_end; p += kStepInputs, dst += kStride) {
    const uint32_t v = load_word(p);
    uint32_t even, odd, lo, hi;
    asm("sxtab16 %[e], %[o16], %[v]\n\t"          // x0, x2
        "sxtab16 %[d], %[o16], %[v], ror #8\n\t"  // x1, x3
        "pkhbt %[lo], %[e], %[d], lsl #16\n\t"    // x0, x1
        "pkhtb %[hi], %[d], %[e], asr #16\n\t"    // x2, x3
        : [e] "=&r"(even), [d] "=&r"(odd), [lo] "=&r"(lo), [hi] "=&r"(hi)
        : [o16] "r"(offset_pair), [v] "r"(v));
    const uint32_t pair[2] = {lo, hi};
    memcpy(dst, pair, sizeof(pair));
  }
  for (int32_t i = in / kStepInputs * kStepInputs; i < steps * kStepInputs; ++i) {
    xs[(i / kStepInputs) * kStride + i % kStepInputs] = i < in ? static_cast<int16_t>(x[i] + offset) : 0;
  }
}

// The two inner loops are written in assembly: GCC splits 64-bit loads into two LDRs on the M7
// and never forms LDM, which loads four weight words (two rows of a step) in one instruction.
// Both read only buffers complete before the loop (the asm has a memory input and clobber).
// Per step of 4 inputs (16 multiply-adds), 3 loads and 8 SMLADs; the loop test runs once per
// 8 steps, then one round of 4 when left (padded_steps() is a multiple of 4): about 90
// instructions per 128 multiply-adds.
#define XD_BATCH1_STEP                  \
  "ldrd %[x0], %[x1], [%[x]], #8\n\t"   \
  "ldmia %[w]!, {r8, r9, r10, r11}\n\t" \
  "smlad %[a0], r8, %[x0], %[a0]\n\t"   \
  "smlad %[a0], r9, %[x1], %[a0]\n\t"   \
  "smlad %[a1], r10, %[x0], %[a1]\n\t"  \
  "smlad %[a1], r11, %[x1], %[a1]\n\t"  \
  "ldmia %[w]!, {r8, r9, r10, r11}\n\t" \
  "smlad %[a2], r8, %[x0], %[a2]\n\t"   \
  "smlad %[a2], r9, %[x1], %[a2]\n\t"   \
  "smlad %[a3], r10, %[x0], %[a3]\n\t"  \
  "smlad %[a3], r11, %[x1], %[a3]\n\t"

// acc[r] for the 4 rows of each group, one batch row: each activation load feeds 8 SMLADs.
void packed_batch1(const int16_t* packed, int32_t groups, int32_t steps, const int16_t* xs, int32_t* acc) {
  const int16_t* w = packed;
  const int16_t* const x_end = xs + steps * kStepInputs;
  const int16_t* const x_end8 = xs + steps / 8 * 8 * kStepInputs;  // 8 steps per round, then 4
  int32_t* const acc_end = acc + groups * kGroupRows;
  for (; acc != acc_end; acc += kGroupRows) {
    int32_t a0 = 0, a1 = 0, a2 = 0, a3 = 0;
    const int16_t* x = xs;
    uint32_t x0, x1;
    asm volatile(
        "cmp %[x], %[x_end8]\n\t"
        "beq 2f\n\t"
        "1:\n\t" XD_BATCH1_STEP XD_BATCH1_STEP XD_BATCH1_STEP XD_BATCH1_STEP XD_BATCH1_STEP XD_BATCH1_STEP
            XD_BATCH1_STEP XD_BATCH1_STEP
        "cmp %[x], %[x_end8]\n\t"
        "bne 1b\n\t"
        "2:\n\t"
        "cmp %[x], %[x_end]\n\t"
        "beq 3f\n\t" XD_BATCH1_STEP XD_BATCH1_STEP XD_BATCH1_STEP XD_BATCH1_STEP "3:\n\t"
        : [a0] "+r"(a0), [a1] "+r"(a1), [a2] "+r"(a2), [a3] "+r"(a3), [x] "+r"(x), [w] "+r"(w),
          [x0] "=&r"(x0), [x1] "=&r"(x1)
        : [x_end] "r"(x_end), [x_end8] "r"(x_end8)
        : "r8", "r9", "r10", "r11", "cc", "memory");
    acc[0] = a0;
    acc[1] = a1;
    acc[2] = a2;
    acc[3] = a3;
  }
}
#undef XD_BATCH1_STEP

#define XD_BATCH2_STEP                  \
  "ldmia %[x]!, {r8, r9, r10, r11}\n\t" \
  "ldrd %[w0], %[w1], [%[w], #32]!\n\t" \
  "smlad %[p0], %[w0], r8, %[p0]\n\t"   \
  "smlad %[p0], %[w1], r9, %[p0]\n\t"   \
  "smlad %[q0], %[w0], r10, %[q0]\n\t"  \
  "smlad %[q0], %[w1], r11, %[q0]\n\t"  \
  "ldrd %[w0], %[w1], [%[w], #8]\n\t"   \
  "smlad %[p1], %[w0], r8, %[p1]\n\t"   \
  "smlad %[p1], %[w1], r9, %[p1]\n\t"   \
  "smlad %[q1], %[w0], r10, %[q1]\n\t"  \
  "smlad %[q1], %[w1], r11, %[q1]\n\t"

// Two batch rows, interleaved per step in xs (x's 4 lanes, then z's): 2 rows of a group per
// pass, each weight load feeds 4 SMLADs.
void packed_batch2(const int16_t* packed, int32_t groups, int32_t steps, const int16_t* xs, int32_t* acc0,
                   int32_t* acc1) {
  const int32_t group_weights = steps * kBlockWeights;
  const int16_t* const x_end = xs + 2 * steps * kStepInputs;
  const int16_t* const x_end8 = xs + 2 * (steps / 8 * 8) * kStepInputs;  // 8 steps per round, then 4
  for (int32_t r = 0; r < groups * kGroupRows; r += 2) {
    // One block before this pass's first row pair: the pre-indexed load steps onto it.
    const int16_t* w = packed + static_cast<ptrdiff_t>(r / kGroupRows) * group_weights +
                       (r % kGroupRows) * 4 - kBlockWeights;
    int32_t p0 = 0, p1 = 0, q0 = 0, q1 = 0;  // p: batch row 0, q: batch row 1; rows r, r + 1
    const int16_t* x = xs;
    uint32_t w0, w1;
    asm volatile(
        "cmp %[x], %[x_end8]\n\t"
        "beq 2f\n\t"
        "1:\n\t" XD_BATCH2_STEP XD_BATCH2_STEP XD_BATCH2_STEP XD_BATCH2_STEP XD_BATCH2_STEP XD_BATCH2_STEP
            XD_BATCH2_STEP XD_BATCH2_STEP
        "cmp %[x], %[x_end8]\n\t"
        "bne 1b\n\t"
        "2:\n\t"
        "cmp %[x], %[x_end]\n\t"
        "beq 3f\n\t" XD_BATCH2_STEP XD_BATCH2_STEP XD_BATCH2_STEP XD_BATCH2_STEP "3:\n\t"
        : [p0] "+r"(p0), [p1] "+r"(p1), [q0] "+r"(q0), [q1] "+r"(q1), [x] "+r"(x), [w] "+r"(w),
          [w0] "=&r"(w0), [w1] "=&r"(w1)
        : [x_end] "r"(x_end), [x_end8] "r"(x_end8)
        : "r8", "r9", "r10", "r11", "cc", "memory");
    acc0[r] = p0;
    acc0[r + 1] = p1;
    acc1[r] = q0;
    acc1[r + 1] = q1;
  }
}
#undef XD_BATCH2_STEP

// Every output of the shipped layers takes quantization.h's requantize_right_small (right
// shifts, |acc| < 2^29); anything else the reference code, out of line.
inline bool fast_requantize_case(int32_t a, int32_t shift) { return requantize_right_small_fits(a, shift); }
inline int32_t requantize_fast(int32_t a, int32_t multiplier, int32_t right) {
  return requantize_right_small(a, multiplier, right);
}
__attribute__((noinline)) int32_t requantize_other(int32_t a, int32_t multiplier, int32_t shift) {
  return requantize(a, multiplier, shift);
}

enum class Clamp : uint8_t { kNone, kRelu, kGeneral };  // [-128, 127], [zp, 127], anything else

template <bool kHasBias, Clamp kClamp>
void requantize_row(const int32_t* acc, const int32_t* bias, const FcQuant& quant, int32_t out, int8_t* y) {
  // Locals: the int8 stores below may alias anything, so fields would be reloaded per output.
  const int32_t* const multiplier = quant.multiplier;
  const int32_t* const shift = quant.shift;
  const int32_t output_offset = quant.output_offset;
  const int32_t lo = quant.activation_min, hi = quant.activation_max;
  for (int32_t o = 0; o < out; ++o) {
    const int32_t a = kHasBias ? acc[o] + bias[o] : acc[o];
    const int32_t sh = shift[o];
    int32_t v = __builtin_expect(fast_requantize_case(a, sh), 1) ? requantize_fast(a, multiplier[o], -sh)
                                                                 : requantize_other(a, multiplier[o], sh);
    v = __ssat(v + output_offset, 8);  // exact: the clamp below is inside [-128, 127] anyway
    if (kClamp != Clamp::kNone) v = v < lo ? lo : v;
    if (kClamp == Clamp::kGeneral) v = v > hi ? hi : v;
    y[o] = static_cast<int8_t>(v);
  }
}

template <bool kHasBias>
void requantize_row(const int32_t* acc, const int32_t* bias, const FcQuant& quant, int32_t out, int8_t* y) {
  if (quant.activation_max != 127) {
    requantize_row<kHasBias, Clamp::kGeneral>(acc, bias, quant, out, y);
  } else if (quant.activation_min != -128) {
    requantize_row<kHasBias, Clamp::kRelu>(acc, bias, quant, out, y);
  } else {
    requantize_row<kHasBias, Clamp::kNone>(acc, bias, quant, out, y);
  }
}

void requantize_row(const int32_t* acc, const int32_t* bias, const FcQuant& quant, int32_t out, int8_t* y) {
  if (bias != nullptr) {
    requantize_row<true>(acc, bias, quant, out, y);
  } else {
    requantize_row<false>(acc, bias, quant, out, y);
  }
}

void packed(const FcDims& dims, const FcQuant& quant, const int8_t* input, const int16_t* weights,
            const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t out = dims.out_features;
  const int32_t steps = padded_steps(in);
  const int32_t groups = padded_groups(out);
  alignas(8) int16_t xs[2 * kMaxPackedFcFeatures];
  alignas(8) int32_t acc[2][kMaxPackedFcFeatures];
  const bool profiled = xd_stage_profile_on() != 0;
  for (int32_t b = 0; b < dims.batches; b += 2) {
    const bool pair = b + 1 < dims.batches;
    const int8_t* x = input + static_cast<size_t>(b) * in;
    int8_t* y = output + static_cast<size_t>(b) * out;
    uint64_t mark = 0;
    if (pair) {
      widen_input<2 * kStepInputs>(x, in, quant.input_offset, steps, xs);
      widen_input<2 * kStepInputs>(x + in, in, quant.input_offset, steps, xs + kStepInputs);
    } else {
      widen_input<kStepInputs>(x, in, quant.input_offset, steps, xs);
    }
    asm volatile("" ::: "memory");  // xs is complete before the LDRD loops read it
    if (pair) {
      packed_batch2(weights, groups, steps, xs, acc[0], acc[1]);
    } else {
      packed_batch1(weights, groups, steps, xs, acc[0]);
    }
    if (profiled) mark = xd_stage_profile_begin();
    requantize_row(acc[0], bias, quant, out, y);
    if (pair) requantize_row(acc[1], bias, quant, out, y + out);
    if (profiled) xd_stage_profile_end(XD_PROFILE_REQUANTIZE, mark);
  }
}

}  // namespace

bool cpu_has_arm_dsp() { return true; }

size_t fc_packed_weights_bytes_arm_dsp(int32_t out, int32_t in) {
  if (out < 1 || in < 1 || out > kMaxPackedFcFeatures || in > kMaxPackedFcFeatures) return 0;
  return sizeof(int16_t) * static_cast<size_t>(padded_groups(out)) * padded_steps(in) * kBlockWeights;
}

void fc_pack_weights_arm_dsp(const int8_t* weights, int32_t out, int32_t in, int16_t* dst) {
  const int32_t steps = padded_steps(in);
  for (int32_t g = 0; g < padded_groups(out); ++g) {
    for (int32_t s = 0; s < steps; ++s) {
      int16_t* block = dst + (static_cast<size_t>(g) * steps + s) * kBlockWeights;
      for (int32_t r = 0; r < kGroupRows; ++r) {
        for (int32_t t = 0; t < kStepInputs; ++t) {
          const int32_t o = g * kGroupRows + r, i = s * kStepInputs + t;
          block[r * kStepInputs + t] = o < out && i < in ? weights[static_cast<size_t>(o) * in + i] : 0;
        }
      }
    }
  }
}

void fully_connected_s8_arm_dsp_cmsis(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                      const int8_t* weights, const int32_t* bias, int8_t* output) {
  row_major_wide(dims, quant, input, weights, bias, output);
}

void fully_connected_s8_arm_dsp(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output) {
  if (quant.packed_weights != nullptr) {
    packed(dims, quant, input, quant.packed_weights, bias, output);
  } else {
    row_major(dims, quant, input, weights, bias, output);
  }
}

}  // namespace xd::nn::detail

#else

namespace xd::nn::detail {

bool cpu_has_arm_dsp() { return false; }
size_t fc_packed_weights_bytes_arm_dsp(int32_t, int32_t) { return 0; }
void fc_pack_weights_arm_dsp(const int8_t*, int32_t, int32_t, int16_t*) {}
void fully_connected_s8_arm_dsp(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output) {
  fully_connected_s8_reference(dims, quant, input, weights, bias, output);
}
void fully_connected_s8_arm_dsp_cmsis(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                      const int8_t* weights, const int32_t* bias, int8_t* output) {
  fully_connected_s8_reference(dims, quant, input, weights, bias, output);
}

}  // namespace xd::nn::detail

#endif
