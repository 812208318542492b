#include "pack_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "schedule.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/planners/pack_format.h"
#include "xd/rtcore/random.h"

namespace xd::learn {

namespace dl = planners::denoiser;

namespace {

// Calibration: 4096 normalised states for phi, then 2048 training-distribution rows for the
// denoiser, from one fixed stream. *gauss_state ends in the state the export's held-out rows continue
// from (its spare normal), so the pack bytes stay what they were before this was shared.
void calibration_rows(const sim::Dataset& data, const Limits& lim, const std::vector<float>& alphas_cumprod,
                      const std::vector<float>& time_embedding, std::vector<float>* tdr_rows,
                      std::vector<float>* denoiser_rows, Gaussian* gauss_state) {
  Pcg32 rng(2024, 5);
  Gaussian& gauss = *gauss_state;
  tdr_rows->resize(4096ull * data.observation_dim);
  for (uint32_t r = 0; r < 4096; ++r) {
    const uint32_t row = rng.bounded(static_cast<uint32_t>(data.rows()));
    normalize_row(lim, data.observation(row), &(*tdr_rows)[static_cast<size_t>(r) * data.observation_dim]);
  }
  DenoiserBatch batch;
  sample_denoiser_batch(data, lim, static_cast<uint32_t>(data.episodes()), alphas_cumprod, time_embedding,
                        2048, rng, gauss, &batch);
  *denoiser_rows = std::move(batch.input);
}

}  // namespace

double tdr_distance(const FloatNet& phi, const Limits& lim, const float* a, const float* b) {
  const size_t dim = lim.min.size();
  std::vector<float> rows(2 * dim), z(2 * static_cast<size_t>(phi.output_dim()));
  normalize_row(lim, a, &rows[0]);
  normalize_row(lim, b, &rows[dim]);
  phi.forward(rows.data(), 2, z.data());
  double d2 = 0;
  for (uint32_t k = 0; k < phi.output_dim(); ++k) d2 += std::pow(z[k] - z[phi.output_dim() + k], 2);
  return std::sqrt(d2);
}

double heldout_rank_correlation(const sim::Dataset& data, const FloatNet& phi, double holdout,
                                uint32_t max_gap) {
  const Limits lim = compute_limits(data);
  const uint32_t first = train_episode_count(data, holdout);
  Pcg32 rng(99, 3);
  std::vector<double> tdr, gap;
  for (int n = 0; n < 4000 && first < data.episodes(); ++n) {
    const uint32_t ep = first + rng.bounded(static_cast<uint32_t>(data.episodes() - first));
    const uint32_t b = data.episode_begin(ep), e = data.episode_end(ep);
    if (e - b < 2) continue;
    const uint32_t i = b + rng.bounded(e - b - 1);
    const uint32_t j = i + 1 + rng.bounded(std::min(max_gap, e - i - 1));
    tdr.push_back(tdr_distance(phi, lim, data.observation(i), data.observation(j)));
    gap.push_back(j - i);
  }
  return tdr.size() > 2 ? spearman(tdr, gap) : 0.0;
}

Paces measured_paces(const sim::Dataset& data, const FloatNet& phi, double direct_quantile) {
  const Limits lim = compute_limits(data);
  Pcg32 rng(77, 9);
  auto quantile = [&](uint32_t min_gap, uint32_t gap_range, double q) {
    std::vector<double> ratio;
    for (int n = 0; n < 20000 && ratio.size() < 4000; ++n) {
      const uint32_t ep = rng.bounded(static_cast<uint32_t>(data.episodes()));
      const uint32_t b = data.episode_begin(ep), e = data.episode_end(ep);
      const uint32_t gap = min_gap + rng.bounded(gap_range);
      if (e - b <= gap) continue;
      const uint32_t i = b + rng.bounded(e - b - gap);
      const double d = tdr_distance(phi, lim, data.observation(i), data.observation(i + gap));
      if (d > 1e-3) ratio.push_back(gap / d);
    }
    if (ratio.empty()) return 0.0f;
    const size_t k = static_cast<size_t>(q * static_cast<double>(ratio.size()));
    std::nth_element(ratio.begin(), ratio.begin() + static_cast<std::ptrdiff_t>(k), ratio.end());
    return ratio[k] > 0.0 && ratio[k] <= 100.0 ? static_cast<float>(ratio[k]) : 0.0f;
  };
  Paces p;
  p.direct = quantile(8, 41, direct_quantile);
  p.segment = quantile(dl::kStrideEnvSteps, 1, 0.5);
  return p;
}

std::vector<float> denoiser_calibration_rows(const sim::Dataset& data) {
  std::vector<float> tdr_rows, denoiser_rows;
  if (data.rows() == 0 || data.episodes() == 0) return denoiser_rows;
  Gaussian gauss;
  calibration_rows(data, compute_limits(data), cosine_alphas_cumprod(dl::kDiffusionSteps),
                   sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim), &tdr_rows,
                   &denoiser_rows, &gauss);
  return denoiser_rows;
}

float parity_bound(const FloatNet& net) {
  float scale = 1.0f;
  for (float v : net.golden_output) scale = std::max(scale, std::fabs(v));
  return 0.05f * scale;
}

std::string export_pack(const sim::Dataset& data, const FloatNet& tdr, const FloatNet& denoiser,
                        const Graph& graph, const ExportSettings& settings, std::vector<uint8_t>* pack,
                        PackReport* report, planners::PackMeta* meta) {
  const std::string& env = settings.env;
  if (env.empty() || env.size() >= planners::kEnvNameBytes) {
    return "env name must be 1.." + std::to_string(planners::kEnvNameBytes - 1) + " characters";
  }
  if (data.observation_dim > planners::kMaxStateDim) {
    return "state dim over " + std::to_string(planners::kMaxStateDim);
  }
  if (data.rows() == 0 || data.episodes() == 0) return "empty dataset";
  PackInputs in;
  in.tdr = tdr;
  in.denoiser = denoiser;
  in.graph = graph;
  const Limits lim = compute_limits(data);
  planners::PackMeta& m = in.meta;
  std::memcpy(m.env, env.c_str(), env.size() + 1);
  m.state_dim = data.observation_dim;
  m.action_dim = data.action_dim;
  m.tdr_dim = in.tdr.output_dim();
  m.segment_env_steps = dl::kSegmentEnvSteps;
  m.overlap_env_steps = dl::kOverlapEnvSteps;
  m.knot_stride_env_steps = dl::kKnotStrideEnvSteps;
  m.segment_knots = dl::kSegmentKnots;
  m.overlap_knots = dl::kOverlapKnots;
  uint32_t k_default = 8;
  if (env.find("medium") != std::string::npos) k_default = 3;
  if (env.find("large") != std::string::npos) k_default = 6;
  m.default_segments_k = settings.segments_k != 0 ? settings.segments_k : k_default;
  m.diffusion_steps_t = dl::kDiffusionSteps;
  m.default_ddim_steps = settings.ddim_steps;
  m.time_embed_dim = dl::kTimeEmbedDim;
  m.graph_k = in.graph.knn_k;
  m.graph_alpha = in.graph.alpha;
  m.cfg_weight = dl::kCfgWeight;
  m.tdr_train_steps = in.tdr.train_steps;
  m.denoiser_train_steps = in.denoiser.train_steps;
  const Paces paces = measured_paces(data, in.tdr, std::clamp(settings.pace_percentile, 0.0, 50.0) / 100.0);
  m.env_steps_per_tdr_unit = paces.direct;
  m.segment_env_steps_per_tdr_unit = paces.segment;
  for (uint32_t d = 0; d < m.state_dim; ++d) {
    m.norm_min[d] = lim.min[d];
    m.norm_max[d] = lim.max[d];
  }
  in.alphas_cumprod = cosine_alphas_cumprod(dl::kDiffusionSteps);
  in.time_embedding = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
  Gaussian gauss;
  calibration_rows(data, lim, in.alphas_cumprod, in.time_embedding, &in.tdr_calibration,
                   &in.denoiser_calibration, &gauss);
  if (settings.calibration_search) {
    // Held-out rows from another stream: neither the calibration rows nor the golden rows.
    Pcg32 holdout_rng(2024, 6);
    in.tdr_holdout.resize(2048ull * data.observation_dim);
    for (uint32_t r = 0; r < 2048; ++r) {
      const uint32_t row = holdout_rng.bounded(static_cast<uint32_t>(data.rows()));
      normalize_row(lim, data.observation(row),
                    &in.tdr_holdout[static_cast<size_t>(r) * data.observation_dim]);
    }
    DenoiserBatch holdout;
    sample_denoiser_batch(data, lim, static_cast<uint32_t>(data.episodes()), in.alphas_cumprod,
                          in.time_embedding, 2048, holdout_rng, gauss, &holdout);
    in.denoiser_holdout = holdout.input;
  }
  in.float_weights = settings.float_weights;
  in.activation_percentile = settings.activation_percentile;
  if (meta != nullptr) *meta = m;
  return build_pack(in, pack, report);
}

}  // namespace xd::learn
