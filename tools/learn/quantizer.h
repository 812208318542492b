// Post-training quantization of a FloatNet into a pack network section (format in
// planners/pack_format.h), the bytes QuantizedMlp executes.
//
// Scheme: weights symmetric int8 per output channel (scale = max|w| / 127); activations
// asymmetric int8 per tensor, range [min(0, lo), max(0, hi)] of the float activations over the
// calibration rows: the input's and the last layer's min/max, the hidden layers' [100 - p, p]
// percentiles (FloatNet::Trace); biases int32 at scale input_scale * weight_scale.
// Requantization multipliers are derived onboard from the stored scales with rtcore's
// quantize_multiplier, so host and target agree bit for bit. Host only (allocates).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "float_net.h"

namespace xd::learn {

struct QuantizeOptions {
  bool float_weights = false;  // also store the float weights (for the onboard float path)
  // Hidden activations are calibrated to their [100 - p, p] percentiles; 100 = plain min/max.
  // Measured on the medium-stitch denoiser (max |int8 - float| on the golden rows, bound 0.05):
  // p = 100: 0.025, 99.999: 0.027, 99.99: 0.048, 99.9: 0.104. Clipping more than ~1e-5 of a
  // tensor moves the rare rows with large activations too far (docs/learning.md).
  double activation_percentile = 99.999;
};

// calibration: rows x net.input_dim(). Returns an error message, or "" and the section bytes.
std::string quantize_net(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                         const QuantizeOptions& options, std::vector<uint8_t>* section);

// The inverse for warm starts: a network section of a pack back to a FloatNet. Weights come
// back as w_q * weight_scale (re-quantizing them gives the same int8 weights: the per-channel
// maximum maps to +-127 again), biases as b_q * input_scale * weight_scale; a section with float
// weights returns those instead. The golden rows are this FloatNet's own outputs (double
// accumulation) on `golden_input` (rows x input_dim), so a re-export measures int8 parity
// against the float model it was made from. train_steps is left 0 for the caller to set.
std::string dequantize_net(const uint8_t* section, size_t bytes, const std::vector<float>& golden_input,
                           uint32_t golden_rows, FloatNet* net);

}  // namespace xd::learn
