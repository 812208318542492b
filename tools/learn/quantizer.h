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

// The int8 quantization of one activation tensor with calibration range r: asymmetric, the
// range widened to contain 0 (so 0 is exact), scale = (hi - lo) / 255, zero point in
// [-128, 127]. The exporter writes these; quantization-aware training fakes the same.
struct ActivationQuant {
  float scale = 1.0f;
  int32_t zero_point = 0;
};
ActivationQuant activation_quant(FloatNet::Range r);

// The calibration ranges the exporter quantizes with: `net` run on `rows` calibration rows,
// each activation's range taken at `percentile` (FloatNet::Trace). Quantization-aware training
// re-measures its fake-quantization points with this same function.
FloatNet::Trace calibration_trace(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                                  double percentile);

// Every layer's weights onto their int8 grid: w <- round(w / s) s, s = max(max |w| / 127, 1e-7)
// per output channel (the exporter's weight quantization, which then gives back the same int8
// weights and scales). Biases stay float. Quantization-aware training ends with it, so the float
// net its golden rows come from carries no weight-rounding error (as a dequantized pack's).
void snap_weights_to_int8_grid(FloatNet* net);

// calibration: rows x net.input_dim(). Returns an error message, or "" and the section bytes.
std::string quantize_net(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                         const QuantizeOptions& options, std::vector<uint8_t>* section);

// Per-tensor percentile search. One p for every hidden tensor suits a short-trained net; a net
// trained longer has a few tensors whose rare large activations must stay in range (p = 100)
// and others whose outliers stretch the scale (p < 100). This starts from every tensor at
// options.activation_percentile, then visits the hidden tensors in order (each layer's output,
// then its residual sum) and gives each the candidate p (kSearchPercentiles) with the smallest
// max |int8 - float| over the held-out rows (which are not the calibration rows, and not the
// pack's golden rows that the parity bound is checked on), by the 95th percentile of the rows'
// max |int8 - float| (the parity bound is a max over 16 golden rows, about that quantile of
// the rows); ties keep the earlier choice. Cost:
// one float forward per candidate over the calibration rows, then tensors x candidates int8
// runs over the held-out rows (the denoiser: 10 x 5 runs of 2048 rows, seconds).
inline constexpr double kSearchPercentiles[] = {99.9, 99.99, 99.999, 99.9999, 100.0};

struct CalibrationReport {
  std::vector<double> out_percentile, sum_percentile;  // per layer; 0 where not a hidden tensor
  float holdout_error_start = 0.0f;  // p95 row error, every tensor at options.activation_percentile
  float holdout_error = 0.0f;        // p95 row error after the search
  float holdout_max_error = 0.0f;    // max row error after the search
};

std::string quantize_net_searched(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                                  const std::vector<float>& holdout, uint32_t holdout_rows,
                                  const QuantizeOptions& options, std::vector<uint8_t>* section,
                                  CalibrationReport* report);

// "out0=99.999 out1=100 sum2=99.99 ...": the report's choices, for logs.
std::string describe_calibration(const CalibrationReport& report);

// Max |int8(section, input) - expected| over the rows (per row: int8_row_errors), run by the
// onboard executor (QuantizedMlp) itself, in batches of at most 1024 rows.
std::string int8_row_errors(const std::vector<uint8_t>& section, const std::vector<float>& input,
                            uint32_t rows, const std::vector<float>& expected,
                            std::vector<float>* row_errors);
std::string int8_max_abs_error(const std::vector<uint8_t>& section, const std::vector<float>& input,
                               uint32_t rows, const std::vector<float>& expected, float* error);

// The inverse for warm starts: a network section of a pack back to a FloatNet. Weights come
// back as w_q * weight_scale (re-quantizing them gives the same int8 weights: the per-channel
// maximum maps to +-127 again), biases as b_q * input_scale * weight_scale; a section with float
// weights returns those instead. The golden rows are this FloatNet's own outputs (double
// accumulation) on `golden_input` (rows x input_dim), so a re-export measures int8 parity
// against the float model it was made from. train_steps is left 0 for the caller to set.
std::string dequantize_net(const uint8_t* section, size_t bytes, const std::vector<float>& golden_input,
                           uint32_t golden_rows, FloatNet* net);

}  // namespace xd::learn
