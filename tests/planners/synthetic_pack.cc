#include "synthetic_pack.h"

#include <cstring>

#include "graph_builder.h"
#include "pack_writer.h"
#include "schedule.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/rtcore/random.h"

namespace xd::test {

std::string build_open_square_pack(std::vector<uint8_t>* bytes, uint32_t vertices, uint32_t segments) {
  namespace L = planners::denoiser;
  constexpr uint32_t kTdrDim = 8;
  constexpr uint32_t kSteps = 512;
  const float norm_min[2] = {0.0f, 0.0f}, norm_max[2] = {10.0f, 10.0f};

  // "Dataset": states spread over the square.
  sim::Dataset data;
  data.env = "test-open-square";
  Pcg32 rng(17);
  for (uint32_t i = 0; i < 4000; ++i) {
    data.observations.push_back(static_cast<float>(rng.uniform(0.2, 9.8)));
    data.observations.push_back(static_cast<float>(rng.uniform(0.2, 9.8)));
    data.actions.push_back(0.0f);
    data.actions.push_back(0.0f);
  }
  data.episode_ends.push_back(4000);

  learn::PackInputs in;
  // phi(s) = 5 * normalised(s): normalised spans 2 per 10 m, so TDR distance = metres.
  in.tdr = learn::make_plain_mlp_shape(2, {}, kTdrDim);
  in.tdr.layers[0].weights[0 * 2 + 0] = 5.0f;
  in.tdr.layers[0].weights[1 * 2 + 1] = 5.0f;
  // The denoiser: x0 = tiny constant bias (int8 needs a non-empty output range).
  in.denoiser = learn::make_plain_mlp_shape(L::kInputDim, {}, L::kOutputDim);
  for (uint32_t o = 0; o < L::kOutputDim; ++o) in.denoiser.layers[0].bias[o] = (o % 2 ? 0.01f : -0.01f);

  for (learn::FloatNet* net : {&in.tdr, &in.denoiser}) {
    const uint32_t rows = 16;
    std::vector<float>& calibration = net == &in.tdr ? in.tdr_calibration : in.denoiser_calibration;
    for (uint32_t i = 0; i < rows * net->input_dim(); ++i) calibration.push_back(static_cast<float>(rng.uniform(-1, 1)));
    net->golden_batch = rows;
    net->golden_input = calibration;
    net->golden_output.resize(size_t{rows} * net->output_dim());
    net->forward(net->golden_input.data(), rows, net->golden_output.data());
  }

  learn::GraphOptions options;
  options.vertices_n = vertices;
  options.knn_k = 12;
  options.alpha = 1.5f;
  options.seed = 3;
  std::string err = learn::build_graph(data, in.tdr, norm_min, norm_max, options, &in.graph);
  if (!err.empty()) return err;

  in.alphas_cumprod = learn::cosine_alphas_cumprod(kSteps);
  in.time_embedding = learn::sinusoidal_time_embedding(kSteps, L::kTimeEmbedDim);
  planners::PackMeta& m = in.meta;
  std::strncpy(m.env, "test-open-square", sizeof(m.env) - 1);
  m.state_dim = 2;
  m.action_dim = 2;
  m.tdr_dim = kTdrDim;
  m.segment_env_steps = L::kSegmentEnvSteps;
  m.overlap_env_steps = L::kOverlapEnvSteps;
  m.knot_stride_env_steps = L::kKnotStrideEnvSteps;
  m.segment_knots = L::kSegmentKnots;
  m.overlap_knots = L::kOverlapKnots;
  m.default_segments_k = segments;
  m.diffusion_steps_t = kSteps;
  m.default_ddim_steps = 10;
  m.time_embed_dim = L::kTimeEmbedDim;
  m.graph_k = in.graph.knn_k;
  m.graph_alpha = in.graph.alpha;
  m.cfg_weight = L::kCfgWeight;
  m.norm_min[0] = norm_min[0];
  m.norm_min[1] = norm_min[1];
  m.norm_max[0] = norm_max[0];
  m.norm_max[1] = norm_max[1];
  learn::PackReport report;
  return learn::build_pack(in, bytes, &report);
}

}  // namespace xd::test
