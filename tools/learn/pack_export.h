// The exporter's recipe, shared by `xdtool export` and `xdtool make-pack`: from a dataset and
// the trained pieces (phi, denoiser, graph) to a planner pack's bytes. It fills the META section
// (dims, schedule constants, the normalizer from the data, the plans' paces measured on the data
// with phi), draws the calibration rows (and, when asked, held-out rows for the per-tensor
// percentile search) from fixed seeds, and calls build_pack (pack_writer.h). The maze map is
// never used. Host only (allocates). Deterministic: the same inputs give the same bytes.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "float_net.h"
#include "graph_builder.h"
#include "learn_data.h"
#include "pack_writer.h"
#include "xd/sim/dataset.h"

namespace xd::learn {

struct ExportSettings {
  std::string env;             // the pack's env name, 1 .. kEnvNameBytes - 1 characters
  uint32_t segments_k = 0;     // default segments K; 0: by env name (medium 3, large 6, else 8)
  uint32_t ddim_steps = 20;    // default DDIM steps
  bool float_weights = false;  // also store float weights (~4x the int8)
  double activation_percentile = 99.999;
  bool calibration_search = false;  // per-tensor percentile search on held-out rows
  double pace_percentile = 2.0;     // the direct pace's percentile, 0 .. 50
};

// "" and *pack (and *report; *meta when not null) or the reason (env name, state dim, build).
std::string export_pack(const sim::Dataset& data, const FloatNet& tdr, const FloatNet& denoiser,
                        const Graph& graph, const ExportSettings& settings, std::vector<uint8_t>* pack,
                        PackReport* report, planners::PackMeta* meta = nullptr);

// The denoiser calibration rows export_pack quantizes with (2048 x the layout's input_dim,
// from a fixed seed): quantization-aware training measures its ranges on the same rows.
std::vector<float> denoiser_calibration_rows(const sim::Dataset& data);

// The int8 parity bound of a network on its golden rows: 0.05 max(1, max |float output|).
float parity_bound(const FloatNet& net);

// ||phi(a) - phi(b)|| for two raw dataset rows.
double tdr_distance(const FloatNet& phi, const Limits& lim, const float* a, const float* b);

// Rank correlation of TDR distance with in-episode step gaps (1 .. max_gap) on the held-out
// episodes (the last holdout share of them); no map. 4000 pairs from a fixed seed.
double heldout_rank_correlation(const sim::Dataset& data, const FloatNet& phi, double holdout,
                                uint32_t max_gap);

// The paces of plans in env steps per TDR unit, from data and phi only (no map), over
// in-episode state pairs: `direct` is a low percentile (direct_quantile, e.g. 0.02) of step
// gap over TDR distance for gaps of 8..48 steps (the scale of graph edges). The TDR learns the
// shortest temporal distance the data supports (expectile), so the data's most direct motions
// show how many env steps one TDR unit takes at full speed: the execution pace. `segment` is
// the median of stride over TDR distance for pairs one segment stride (104 steps) apart: how
// fast the data, and so the denoiser trained on it, crosses a segment; the adaptive horizon
// sizes K with it.
struct Paces {
  float direct = 0.0f, segment = 0.0f;
};
Paces measured_paces(const sim::Dataset& data, const FloatNet& phi, double direct_quantile);

}  // namespace xd::learn
