// Assembles a planner pack (planners/pack_format.h) from the trained pieces, and measures the
// int8-vs-float error on the golden rows with the onboard executor itself. Host only.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "float_net.h"
#include "graph_builder.h"
#include "xd/planners/planner_pack.h"

namespace xd::learn {

struct PackInputs {
  planners::PackMeta meta;
  FloatNet tdr, denoiser;  // golden rows inside come from LibTorch
  std::vector<float> tdr_calibration, denoiser_calibration;  // rows x input_dim
  Graph graph;
  std::vector<float> alphas_cumprod, time_embedding;
  bool float_weights = false;
  double activation_percentile = 99.999;  // hidden-activation calibration (quantizer.h)
};

struct PackReport {
  size_t total_bytes = 0;
  size_t tdr_bytes = 0, graph_bytes = 0, denoiser_bytes = 0, schedule_bytes = 0, golden_bytes = 0;
  float tdr_max_abs_error = 0.0f, denoiser_max_abs_error = 0.0f;  // int8 vs LibTorch float, golden rows
};

// "" and the file bytes, or an error message.
std::string build_pack(const PackInputs& in, std::vector<uint8_t>* pack, PackReport* report);

// Max |int8(section, input) - expected| over the rows, via QuantizedMlp.
std::string int8_max_abs_error(const std::vector<uint8_t>& section, const std::vector<float>& input, uint32_t rows,
                               const std::vector<float>& expected, float* error);

}  // namespace xd::learn
