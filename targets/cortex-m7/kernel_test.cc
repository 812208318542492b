// Firmware test image: the DSP-extension int8 kernel (kArmDsp, from int8 rows and from packed
// int16 weights) against the portable reference, bit for bit, on the Cortex-M7 under QEMU.
// Random shapes (odd and non-multiple-of-4 widths, unaligned rows, batches), offsets,
// per-channel multipliers and activation ranges, plus the accumulator's extreme cases; then an
// instruction-count benchmark (QEMU -icount: deterministic) of the three kernels on the
// planner's layer shapes at batch 1 and 2, in multiply-adds per instruction. Exit code 0 only
// when every case matched.
#include <stdint.h>
#include <string.h>

#include "instruction_clock.h"
#include "plan_tasks.h"
#include "semihosting.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/nn/quantization.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/stage_profile.h"
// Private to rtcore: the previous DSP loop, the benchmark's baseline.
#include "fully_connected_internal.h"

namespace {

using namespace xd;
using namespace xd::nn;

constexpr int32_t kMaxIn = 4096, kMaxOut = 72, kMaxBatch = 4;
int8_t g_weights[kMaxIn * kMaxOut];
int8_t g_input[kMaxIn * kMaxBatch + 3];
constexpr int32_t kBenchWidth = 256;  // the widest layer of the shipped networks
int8_t g_ref[kBenchWidth * kMaxBatch], g_dsp[kBenchWidth * kMaxBatch];
int32_t g_bias[kBenchWidth], g_mult[kBenchWidth], g_shift[kBenchWidth];
alignas(8) int16_t g_packed[kBenchWidth * kBenchWidth];

void say(const char* what, unsigned long long value) {
  char line[128];
  size_t pos = 0;
  xd_append_text(line, sizeof(line), &pos, what);
  xd_append_u64(line, sizeof(line), &pos, value);
  xd_append_text(line, sizeof(line), &pos, "\n");
  xd_semihost_write0(line);
}

int8_t random_s8(Pcg32& rng) { return static_cast<int8_t>(static_cast<int32_t>(rng.bounded(256)) - 128); }

// One case: the DSP path on int8 rows and (when packable) on packed weights, each against the
// reference on the same data; the number of paths whose outputs differ (0, 1 or 2).
uint32_t mismatching_paths(const FcDims& dims, const FcQuant& q, const int8_t* x) {
  const size_t n = static_cast<size_t>(dims.batches) * dims.out_features;
  memset(g_ref, 0x11, sizeof(g_ref));
  if (fully_connected_s8(dims, q, x, g_weights, g_bias, g_ref, KernelPath::kReference) != Status::kOk)
    return 2;
  uint32_t bad = 0;
  memset(g_dsp, 0x22, sizeof(g_dsp));
  if (fully_connected_s8(dims, q, x, g_weights, g_bias, g_dsp, KernelPath::kArmDsp) != Status::kOk ||
      memcmp(g_ref, g_dsp, n) != 0) {
    ++bad;
  }
  const size_t packed_bytes = fc_packed_weights_bytes(dims.out_features, dims.in_features);
  if (packed_bytes == 0) return bad;  // wider than the packed path takes
  FcQuant qp = q;
  qp.packed_weights = g_packed;
  memset(g_dsp, 0x33, sizeof(g_dsp));
  if (packed_bytes > sizeof(g_packed) ||
      fc_pack_weights_s8(g_weights, dims.out_features, dims.in_features, g_packed, sizeof(g_packed)) !=
          Status::kOk ||
      fully_connected_s8(dims, qp, x, g_weights, g_bias, g_dsp, KernelPath::kArmDsp) != Status::kOk ||
      memcmp(g_ref, g_dsp, n) != 0) {
    ++bad;
  }
  return bad;
}

// "0.371": value / 1000 with three decimals.
void say_milli(const char* what, uint64_t milli) {
  char line[160];
  size_t pos = 0;
  xd_append_text(line, sizeof(line), &pos, what);
  xd_append_u64(line, sizeof(line), &pos, milli / 1000);
  xd_append_text(line, sizeof(line), &pos, ".");
  const uint64_t frac = milli % 1000;
  if (frac < 100) xd_append_text(line, sizeof(line), &pos, "0");
  if (frac < 10) xd_append_text(line, sizeof(line), &pos, "0");
  xd_append_u64(line, sizeof(line), &pos, frac);
  xd_append_text(line, sizeof(line), &pos, "\n");
  xd_semihost_write0(line);
}

// Requantization multipliers: `mixed` draws shifts of every kind (left, zero, right) for the
// bit-identity cases; otherwise the shipped layers' kind (in_scale * w_scale / out_scale, all
// well below 0.5: right shifts), for the benchmark.
FcQuant quant_for(Pcg32& rng, int32_t out, bool mixed = true) {
  FcQuant q;
  q.input_offset = static_cast<int32_t>(rng.bounded(256)) - 127;
  q.output_offset = static_cast<int32_t>(rng.bounded(256)) - 128;
  q.activation_min = rng.bounded(2) == 0 ? -128 : q.output_offset;
  q.activation_max = 127;
  for (int32_t o = 0; o < out; ++o) {
    // Mixed: one row in eight shifts left (saturating), the rest right or not at all.
    const double real = !mixed                ? rng.uniform(1e-4, 0.05)
                        : rng.bounded(8) == 0 ? rng.uniform(1.0, 300.0)
                                              : rng.uniform(1e-5, 0.9);
    (void)quantize_multiplier(real, &g_mult[o], &g_shift[o]);
    g_bias[o] = static_cast<int32_t>(rng.bounded(1u << 20)) - (1 << 19);
  }
  q.multiplier = g_mult;
  q.shift = g_shift;
  return q;
}

// Instructions of one call of each kernel on an [out][in] layer at this batch, and the
// multiply-adds per instruction, one line per kernel, plus the speedups over the previous
// kernel (int8 rows through the CMSIS-NN loop) measured in the same run.
void bench(Pcg32& rng, int32_t in, int32_t out, int32_t batch) {
  FcDims dims{batch, in, out};
  for (int32_t i = 0; i < in * out; ++i) g_weights[i] = random_s8(rng);
  for (int32_t i = 0; i < in * batch; ++i) g_input[i] = random_s8(rng);
  const FcQuant q = quant_for(rng, out, false);
  FcQuant qp = q;
  qp.packed_weights = g_packed;
  (void)fc_pack_weights_s8(g_weights, out, in, g_packed, sizeof(g_packed));
  // The previous kernel (CMSIS-NN loop) first, then the reference and the two paths now in use.
  const char* names[4] = {"arm_dsp_before", "reference", "arm_dsp_rows", "arm_dsp_packed"};
  uint64_t counts[4];
  for (int p = 0; p < 4; ++p) {
    const uint64_t t0 = xd_instruction_clock_now(nullptr);
    if (p == 0) {
      detail::fully_connected_s8_arm_dsp_cmsis(dims, q, g_input, g_weights, g_bias, g_ref);
    } else {
      (void)fully_connected_s8(dims, p == 3 ? qp : q, g_input, g_weights, g_bias, g_ref,
                               p == 1 ? KernelPath::kReference : KernelPath::kArmDsp);
    }
    counts[p] = xd_instruction_clock_now(nullptr) - t0;
  }
  // The packed call once more with the stage profile on: its requantization share.
  xd_stage_profile_enable(xd_instruction_clock_now, nullptr);
  const uint64_t t0 = xd_instruction_clock_now(nullptr);
  (void)fully_connected_s8(dims, qp, g_input, g_weights, g_bias, g_ref, KernelPath::kArmDsp);
  const uint64_t profiled_call = xd_instruction_clock_now(nullptr) - t0;
  xd_stage_profile_totals split;
  xd_stage_profile_read(&split);
  xd_stage_profile_enable(nullptr, nullptr);
  const uint64_t macs = static_cast<uint64_t>(batch) * in * out;
  for (int p = 0; p < 4; ++p) {
    char what[128];
    size_t pos = 0;
    xd_append_text(what, sizeof(what), &pos, "xd-kernel-bench layer=");
    xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(in));
    xd_append_text(what, sizeof(what), &pos, "x");
    xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(out));
    xd_append_text(what, sizeof(what), &pos, " batch=");
    xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(batch));
    xd_append_text(what, sizeof(what), &pos, " kernel=");
    xd_append_text(what, sizeof(what), &pos, names[p]);
    xd_append_text(what, sizeof(what), &pos, " macs=");
    xd_append_u64(what, sizeof(what), &pos, macs);
    xd_append_text(what, sizeof(what), &pos, " instructions=");
    xd_append_u64(what, sizeof(what), &pos, counts[p]);
    xd_append_text(what, sizeof(what), &pos, " mac_per_instruction=");
    say_milli(what, counts[p] != 0 ? macs * 1000 / counts[p] : 0);
  }
  char what[128];
  size_t pos = 0;
  xd_append_text(what, sizeof(what), &pos, "xd-kernel-bench layer=");
  xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(in));
  xd_append_text(what, sizeof(what), &pos, "x");
  xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(out));
  xd_append_text(what, sizeof(what), &pos, " batch=");
  xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(batch));
  xd_append_text(what, sizeof(what), &pos, " packed_without_requantize=");
  xd_append_u64(what, sizeof(what), &pos, profiled_call - split.ticks[XD_PROFILE_REQUANTIZE]);
  xd_append_text(what, sizeof(what), &pos, " packed_requantize=");
  xd_append_u64(what, sizeof(what), &pos, split.ticks[XD_PROFILE_REQUANTIZE]);
  xd_append_text(what, sizeof(what), &pos, " speedup_over_before rows=");
  say_milli(what, counts[2] != 0 ? counts[0] * 1000 / counts[2] : 0);
  pos = 0;
  xd_append_text(what, sizeof(what), &pos, "xd-kernel-bench layer=");
  xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(in));
  xd_append_text(what, sizeof(what), &pos, "x");
  xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(out));
  xd_append_text(what, sizeof(what), &pos, " batch=");
  xd_append_u64(what, sizeof(what), &pos, static_cast<uint64_t>(batch));
  xd_append_text(what, sizeof(what), &pos, " speedup_over_before packed=");
  say_milli(what, counts[3] != 0 ? counts[0] * 1000 / counts[3] : 0);
}

}  // namespace

extern "C" int main(void) {
  xd_instruction_clock_start();
  if (best_kernel_path() != KernelPath::kArmDsp) {
    xd_semihost_write0("xd-error kAuto does not pick the DSP path on this core\n");
    return 1;
  }
  Pcg32 rng(12, 0xd5b);
  uint32_t cases = 0, mismatches = 0;
  for (int c = 0; c < 300; ++c) {
    FcDims dims;
    dims.batches = 1 + static_cast<int32_t>(rng.bounded(kMaxBatch));
    dims.in_features = 1 + static_cast<int32_t>(rng.bounded(300));
    dims.out_features = 1 + static_cast<int32_t>(rng.bounded(kMaxOut));
    for (int32_t i = 0; i < dims.in_features * dims.out_features; ++i) g_weights[i] = random_s8(rng);
    const int32_t misalign = static_cast<int32_t>(rng.bounded(4));  // rows start anywhere
    for (int32_t i = 0; i < dims.in_features * dims.batches; ++i) g_input[misalign + i] = random_s8(rng);
    const FcQuant q = quant_for(rng, dims.out_features);
    cases += 2;
    mismatches += mismatching_paths(dims, q, g_input + misalign);
  }
  // The accumulator's extremes: inputs of 127 with offset 128, or of -128 with offset -127,
  // against weights all -128 or all 127; 4096 inputs (rows only) and 1024 (the packed limit).
  for (int c = 0; c < 8; ++c) {
    FcDims dims{c < 4 ? 1 : 2, c < 4 ? kMaxIn : kMaxPackedFcFeatures, 3};
    const bool high_input = c % 4 < 2;
    for (int32_t i = 0; i < dims.in_features * dims.out_features; ++i) g_weights[i] = c % 2 == 0 ? -128 : 127;
    for (int32_t i = 0; i < dims.in_features * dims.batches; ++i) g_input[i] = high_input ? 127 : -128;
    FcQuant q = quant_for(rng, dims.out_features);
    q.input_offset = high_input ? 128 : -127;
    // Biases at the contract's edge (|bias| <= 2^30): the packed path's requantization leaves
    // its 32-bit fast form for the reference code there.
    if (c >= 4) {
      for (int32_t o = 0; o < dims.out_features; ++o) g_bias[o] = (o % 2 == 0 ? 1 : -1) * ((1 << 30) - o);
    }
    cases += fc_packed_weights_bytes(dims.out_features, dims.in_features) != 0 ? 2 : 1;
    mismatches += mismatching_paths(dims, q, g_input);
  }
  say("xd-kernel-test cases=", cases);
  say("xd-kernel-test mismatches=", mismatches);

  // The planner's layer shapes: the denoiser (174 x 256, 256 x 256, 256 x 80) and the TDR
  // encoder's 256 x 32, at batch 1 (one row, a folded-guidance student) and 2 (the CFG pair).
  const int32_t shapes[4][2] = {{174, 256}, {256, 256}, {256, 80}, {256, 32}};
  for (const auto& shape : shapes) {
    for (int32_t batch = 1; batch <= 2; ++batch) bench(rng, shape[0], shape[1], batch);
  }
  if (mismatches != 0) return 1;
  xd_semihost_write0("xd-kernel-test pass\n");
  return 0;
}
