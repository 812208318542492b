// Firmware test image: the DSP-extension int8 kernel (kArmDsp) against the portable reference,
// bit for bit, on the Cortex-M7 under QEMU. Random shapes (odd and non-multiple-of-4 widths,
// unaligned rows, batches), offsets, per-channel multipliers and activation ranges, plus the
// accumulator's extreme case; then the instruction counts of both paths on the denoiser's
// 256 x 256 layer at batch 2. Exit code 0 only when every case matched.
#include <stdint.h>
#include <string.h>

#include "instruction_clock.h"
#include "plan_tasks.h"
#include "semihosting.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/nn/quantization.h"
#include "xd/rtcore/random.h"

namespace {

using namespace xd;
using namespace xd::nn;

constexpr int32_t kMaxIn = 4096, kMaxOut = 72, kMaxBatch = 4;
int8_t g_weights[kMaxIn * kMaxOut];
int8_t g_input[kMaxIn * kMaxBatch + 3];
int8_t g_ref[kMaxOut * kMaxBatch], g_dsp[kMaxOut * kMaxBatch];
int32_t g_bias[kMaxOut], g_mult[kMaxOut], g_shift[kMaxOut];

void say(const char* what, unsigned long long value) {
  char line[128];
  size_t pos = 0;
  xd_append_text(line, sizeof(line), &pos, what);
  xd_append_u64(line, sizeof(line), &pos, value);
  xd_append_text(line, sizeof(line), &pos, "\n");
  xd_semihost_write0(line);
}

int8_t random_s8(Pcg32& rng) { return static_cast<int8_t>(static_cast<int32_t>(rng.bounded(256)) - 128); }

// One case: both paths on the same data; true when the outputs are identical.
bool same_output(const FcDims& dims, const FcQuant& q, const int8_t* x) {
  const size_t n = static_cast<size_t>(dims.batches) * dims.out_features;
  memset(g_ref, 0x11, sizeof(g_ref));
  memset(g_dsp, 0x22, sizeof(g_dsp));
  if (fully_connected_s8(dims, q, x, g_weights, g_bias, g_ref, KernelPath::kReference) != Status::kOk)
    return false;
  if (fully_connected_s8(dims, q, x, g_weights, g_bias, g_dsp, KernelPath::kArmDsp) != Status::kOk)
    return false;
  return memcmp(g_ref, g_dsp, n) == 0;
}

FcQuant quant_for(Pcg32& rng, int32_t out) {
  FcQuant q;
  q.input_offset = static_cast<int32_t>(rng.bounded(256)) - 127;
  q.output_offset = static_cast<int32_t>(rng.bounded(256)) - 128;
  q.activation_min = rng.bounded(2) == 0 ? -128 : q.output_offset;
  q.activation_max = 127;
  for (int32_t o = 0; o < out; ++o) {
    (void)quantize_multiplier(rng.uniform(1e-5, 0.9), &g_mult[o], &g_shift[o]);
    g_bias[o] = static_cast<int32_t>(rng.bounded(1u << 20)) - (1 << 19);
  }
  q.multiplier = g_mult;
  q.shift = g_shift;
  return q;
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
    ++cases;
    if (!same_output(dims, q, g_input + misalign)) ++mismatches;
  }
  // The accumulator's extremes: 4096 inputs of 127 with offset 128, or of -128 with offset
  // -127, against weights all -128 or all 127.
  for (int c = 0; c < 4; ++c) {
    FcDims dims{1, kMaxIn, 3};
    const bool high_input = c < 2;
    for (int32_t i = 0; i < dims.in_features * dims.out_features; ++i) g_weights[i] = c % 2 == 0 ? -128 : 127;
    for (int32_t i = 0; i < dims.in_features; ++i) g_input[i] = high_input ? 127 : -128;
    FcQuant q = quant_for(rng, dims.out_features);
    q.input_offset = high_input ? 128 : -127;
    ++cases;
    if (!same_output(dims, q, g_input)) ++mismatches;
  }
  say("xd-kernel-test cases=", cases);
  say("xd-kernel-test mismatches=", mismatches);

  // Instructions of one 256 x 256 layer at batch 2 (the denoiser's hidden layers, CFG pair).
  FcDims dims{2, 256, 64};  // 64 outputs per call x 4 = the 256-wide layer, within g_weights
  const FcQuant q = quant_for(rng, dims.out_features);
  uint64_t counts[2];
  const KernelPath paths[2] = {KernelPath::kReference, KernelPath::kArmDsp};
  for (int p = 0; p < 2; ++p) {
    const uint64_t t0 = xd_instruction_clock_now(nullptr);
    for (int part = 0; part < 4; ++part) {
      (void)fully_connected_s8(dims, q, g_input, g_weights, g_bias, g_ref, paths[p]);
    }
    counts[p] = xd_instruction_clock_now(nullptr) - t0;
  }
  say("xd-kernel-bench fc_s8 256x256 batch 2 instructions reference=", counts[0]);
  say("xd-kernel-bench fc_s8 256x256 batch 2 instructions arm_dsp=", counts[1]);
  if (mismatches != 0) return 1;
  xd_semihost_write0("xd-kernel-test pass\n");
  return 0;
}
