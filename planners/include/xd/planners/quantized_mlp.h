// QuantizedMlp: the onboard executor of a pack network section (format in pack_format.h):
// fully connected layers with ReLU and residual skips, int8 inside (rtcore fully_connected_s8
// with per-channel requantization, add_s8 for the skips), float at the edges.
//
// Phases (TFLM style): configure() validates the whole section, then takes its persistent
// tables (per-channel multipliers, layer table) and its activation buffers from the arena;
// run() touches no memory but those, never allocates and is safe to call after Arena::seal().
// The section bytes are used in place (zero copy): they must stay alive and unchanged, and be
// 4-byte aligned.
//
// Cost of run(): batch * sum(in * out) multiply-adds in int8 (AVX2 when the CPU has it), plus
// O(batch * width) for quantize/dequantize and skips. Float path: the same in float (Eigen
// GEMV), for speed and accuracy comparisons; it needs the section's optional float weights
// (about 4x the int8 bytes; `xdtool export --float-weights`).
#pragma once
#include <stdint.h>

#include "xd/planners/pack_format.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/nn/elementwise.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

enum class Precision : uint8_t { kInt8, kFloat };

// What a network section declares; filled by QuantizedMlp::validate without any memory.
struct NetworkInfo {
  uint32_t layer_count = 0;
  uint32_t input_dim = 0;
  uint32_t output_dim = 0;
  uint32_t max_width = 0;  // widest layer input or output
  bool has_float_weights = false;
  uint32_t parameter_count = 0;  // weights + biases
  float output_scale = 1.0f;     // quantization of the int8 output
  int32_t output_zero_point = 0;
};

class QuantizedMlp {
 public:
  // Checks a network section in full: header, layer dims chaining, skip pairing, scales and
  // zero points in range (every requantization multiplier representable), biases within the
  // kernel contract, finite floats, exact section length. Errors: kTruncated, kCorrupt,
  // kUnsupportedVersion. O(section bytes). No memory.
  static Status validate(ByteSpan section, NetworkInfo* info);

  // The arena bytes configure() takes for this section and max_batch (for sizing the buffer),
  // with the same packed_weight_bytes_max as configure().
  static Status arena_bytes(ByteSpan section, uint32_t max_batch, size_t* bytes,
                            bool dequantize_float = false, size_t packed_weight_bytes_max = 0);

  // Validates, then carves persistent memory for max_batch rows (1 .. 1024). Errors: those of
  // validate, kInvalidArgument (max_batch, misaligned section), kArenaFull, kArenaSealed.
  // On error the object stays unconfigured (arena memory already taken is not returned).
  // dequantize_float: when the section has no float weights, build them in the arena from the
  // int8 ones (w = q * weight_scale, b = q * in_scale * weight_scale; 4 bytes per parameter),
  // so that kFloat runs the same network in float: the host's fair float / int8 comparison.
  // packed_weight_bytes_max: arena the layers may take for their weights in the kernel's packed
  // form (nn::fc_pack_weights_s8: 2 bytes per weight, about 3x faster on the Cortex-M DSP path);
  // layers are packed in order while the total fits. 0 packs nothing; where no kernel uses
  // packed weights (x86) nothing is packed and no memory taken whatever the cap.
  Status configure(ByteSpan section, Arena& arena, uint32_t max_batch = 1, bool dequantize_float = false,
                   size_t packed_weight_bytes_max = 0);
  // Layers that run from packed weights, and their arena bytes.
  uint32_t packed_layers() const { return packed_layers_; }
  size_t packed_weight_bytes() const { return packed_bytes_; }

  bool configured() const { return configured_; }
  uint32_t input_dim() const { return info_.input_dim; }
  uint32_t output_dim() const { return info_.output_dim; }
  uint32_t max_batch() const { return max_batch_; }
  const NetworkInfo& info() const { return info_; }
  // kFloat is available: float weights in the section, or dequantized at configure.
  bool has_float_path() const { return float_path_; }

  // input: batch x input_dim floats, row-major; output: batch x output_dim floats. batch in
  // 1 .. max_batch. Int8: inputs are quantized with the section's input scale (values outside
  // its calibrated range saturate). Errors: kNotConfigured, kInvalidArgument (null, batch),
  // kUnsupported (kFloat without a float path). Output untouched on error.
  Status run(const float* input, float* output, uint32_t batch, Precision precision = Precision::kInt8);

  // Picks the int8 kernel path (kAuto by default; kReference for bit-exact cross-checks).
  void set_kernel_path(nn::KernelPath path) { kernel_path_ = path; }
  // Books this network's runs in the stage profile (xd/rtcore/stage_profile.h) when that is on;
  // the planner sets it for the denoiser, so that the profile covers the denoise stage only.
  void set_stage_profiled(bool on) { stage_profiled_ = on; }

 private:
  struct Layer {
    uint32_t in = 0, out = 0;
    NetActivation activation = NetActivation::kNone;
    NetSkip skip = NetSkip::kNone;
    float in_scale = 1.0f;
    int32_t in_zero_point = 0;
    float out_scale = 1.0f;
    int32_t out_zero_point = 0;
    float sum_scale = 1.0f;
    int32_t sum_zero_point = 0;
    const int8_t* weights = nullptr;
    const int32_t* bias = nullptr;
    const float* weight_scale = nullptr;
    const float* float_weights = nullptr;
    const float* float_bias = nullptr;
    int32_t* multiplier = nullptr;
    int32_t* shift = nullptr;
    int32_t* weight_sums = nullptr;  // per output channel, for the VNNI kernel
    const int16_t* packed_weights = nullptr;  // the kernel's packed form, when it got the arena
    nn::AddQuant add;                // the skip add (skip == kAdd), filled at configure
  };

  // One pass over the section. layers == nullptr: validate only; else fill layers[] (their
  // multiplier/shift arrays are set later by configure).
  static Status parse(ByteSpan section, NetworkInfo* info, Layer* layers);
  // Bytes of layer (in, out) packed, or 0 when it is not packed under the running total/cap.
  static size_t packed_bytes_for(uint32_t in, uint32_t out, size_t used, size_t cap);
  Status run_int8(const float* input, float* output, uint32_t batch);
  Status run_float(const float* input, float* output, uint32_t batch);

  NetworkInfo info_;
  Layer* layers_ = nullptr;
  int8_t* q_buffers_[3] = {};  // ping, pong, skip
  float* f_buffers_[3] = {};
  float input_scale_ = 1.0f;
  int32_t input_zero_point_ = 0;
  uint32_t max_batch_ = 0;
  uint32_t packed_layers_ = 0;
  size_t packed_bytes_ = 0;
  nn::KernelPath kernel_path_ = nn::KernelPath::kAuto;
  bool float_path_ = false;
  bool stage_profiled_ = false;
  bool configured_ = false;
};

}  // namespace xd::planners
