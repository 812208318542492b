// Post-training quantization of a FloatNet into a pack network section (format in
// planners/pack_format.h), the bytes QuantizedMlp executes.
//
// Scheme: weights symmetric int8 per output channel (scale = max|w| / 127); activations
// asymmetric int8 per tensor, range [min(0, lo), max(0, hi)] of the float activations over the
// calibration rows (the input too); biases int32 at scale input_scale * weight_scale.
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
};

// calibration: rows x net.input_dim(). Returns an error message, or "" and the section bytes.
std::string quantize_net(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                         const QuantizeOptions& options, std::vector<uint8_t>* section);

}  // namespace xd::learn
