// FloatNet: the host-side float description of a pack network (the shape QuantizedMlp runs):
// fully connected layers with optional ReLU and residual skips. The trainers fill it from
// their LibTorch modules; graph building, calibration and the exporter use it without torch.
// Saved as a small blob file ('XDFN') with the LibTorch golden input/output rows alongside, so
// the exporter can prove int8 parity against the real float model. Host only (allocates).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "xd/planners/pack_format.h"

namespace xd::learn {

struct FloatLayer {
  uint32_t in = 0, out = 0;
  planners::NetActivation activation = planners::NetActivation::kNone;
  planners::NetSkip skip = planners::NetSkip::kNone;
  std::vector<float> weights;  // out x in, row-major
  std::vector<float> bias;     // out
};

struct FloatNet {
  std::vector<FloatLayer> layers;
  // Rows computed by LibTorch when the net was saved: golden_batch x input_dim / output_dim.
  uint32_t golden_batch = 0;
  std::vector<float> golden_input;
  std::vector<float> golden_output;
  uint32_t train_steps = 0;  // optimiser steps behind these weights

  uint32_t input_dim() const { return layers.empty() ? 0 : layers.front().in; }
  uint32_t output_dim() const { return layers.empty() ? 0 : layers.back().out; }
  // Empty string when the layers chain and skips pair up; else what is wrong.
  std::string check() const;
  // rows x input_dim -> rows x output_dim, in float (double accumulation). When `trace` is not
  // null it receives the calibration ranges: the input's min/max, and per layer the range of its
  // output and of its residual sum. Hidden layers use the [100 - p, p] percentiles of their
  // values (p = trace->percentile; 100 = plain min/max), so a few outliers do not stretch the
  // int8 scale of a whole tensor; the last layer's output keeps its min/max (the x0 range).
  struct Range {
    float lo = 0.0f, hi = 0.0f;
  };
  struct Trace {
    double percentile = 100.0;  // in (50, 100]
    Range input;
    std::vector<Range> out, sum;
  };
  void forward(const float* input, uint32_t rows, float* output, Trace* trace = nullptr) const;
};

// A residual MLP: in -> width (ReLU) -> blocks x [width -> width (ReLU) -> width, + skip] -> out.
// Weights zero; the trainer fills them. blocks = 0 and hidden > 1 gives a plain MLP (see below).
FloatNet make_residual_mlp_shape(uint32_t in, uint32_t width, uint32_t blocks, uint32_t out);
// A plain MLP: in -> hidden[0] (ReLU) -> ... -> out (linear).
FloatNet make_plain_mlp_shape(uint32_t in, const std::vector<uint32_t>& hidden, uint32_t out);

// File I/O. Errors come back as a message (empty = ok).
std::string save_float_net(const std::string& path, const FloatNet& net);
std::string load_float_net(const std::string& path, FloatNet* net);

}  // namespace xd::learn
