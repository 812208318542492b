#include "synthetic_pack.h"

#include <cstring>

#include "graph_builder.h"
#include "pack_writer.h"
#include "quantizer.h"
#include "xd/planners/planner_pack.h"
#include "schedule.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/rtcore/random.h"

namespace xd::test {

std::string build_open_box_pack(std::vector<uint8_t>* bytes, uint32_t vertices, uint32_t segments,
                                uint32_t state_dim, uint32_t diffusion_steps, BoxPackSize size) {
  namespace L = planners::denoiser;
  constexpr uint32_t kTdrDim = 8;
  const uint32_t kSteps = diffusion_steps;
  if (state_dim < 2 || state_dim > kTdrDim) return "state_dim must be 2..8";
  if (size.golden_rows == 0 || size.golden_rows > 16) return "golden_rows must be 1..16";
  const uint32_t position_dims = state_dim < 3 ? state_dim : 3;
  const L::Layout layout = L::layout_for(state_dim);
  // Positions span [0, 10] m; further dimensions are velocity-like, normalised over [-1, 1]
  // and near 0 in the data (a hovering drone's (p, v), say).
  float norm_min[kTdrDim], norm_max[kTdrDim];
  for (uint32_t d = 0; d < state_dim; ++d) {
    norm_min[d] = d < position_dims ? 0.0f : -1.0f;
    norm_max[d] = d < position_dims ? 10.0f : 1.0f;
  }

  // "Dataset": states spread over the box.
  sim::Dataset data;
  data.env = state_dim == 2 ? "test-open-square" : "test-open-box";
  data.observation_dim = state_dim;
  Pcg32 rng(17);
  for (uint32_t i = 0; i < 4000; ++i) {
    for (uint32_t d = 0; d < state_dim; ++d) {
      data.observations.push_back(d < position_dims ? static_cast<float>(rng.uniform(0.2, 9.8))
                                                    : static_cast<float>(rng.uniform(-0.05, 0.05)));
    }
    data.actions.push_back(0.0f);
    data.actions.push_back(0.0f);
  }
  data.episode_ends.push_back(4000);

  learn::PackInputs in;
  // phi(s) = 5 * normalised(s) on the positions: normalised spans 2 per 10 m, so TDR distance =
  // metres; the velocity-like dimensions count 1 per unit.
  in.tdr = learn::make_plain_mlp_shape(state_dim, {}, kTdrDim);
  for (uint32_t d = 0; d < state_dim; ++d)
    in.tdr.layers[0].weights[d * state_dim + d] = d < position_dims ? 5.0f : 1.0f;
  // The denoiser: x0 = tiny constant bias (int8 needs a non-empty output range).
  if (size.denoiser_hidden == 0) {
    in.denoiser = learn::make_plain_mlp_shape(layout.input_dim, {}, layout.output_dim);
  } else {
    // The hidden layer gets small weights so that its int8 range is not empty; the output
    // layer's weights stay zero, so x0 is still the bias below.
    in.denoiser = learn::make_plain_mlp_shape(layout.input_dim, {size.denoiser_hidden}, layout.output_dim);
    for (float& w : in.denoiser.layers[0].weights) w = static_cast<float>(rng.uniform(-0.1, 0.1));
  }
  learn::FloatLayer& out_layer = in.denoiser.layers.back();
  for (uint32_t o = 0; o < layout.output_dim; ++o) out_layer.bias[o] = (o % 2 ? 0.01f : -0.01f);

  for (learn::FloatNet* net : {&in.tdr, &in.denoiser}) {
    const uint32_t rows = 16;
    std::vector<float>& calibration = net == &in.tdr ? in.tdr_calibration : in.denoiser_calibration;
    for (uint32_t i = 0; i < rows * net->input_dim(); ++i) calibration.push_back(static_cast<float>(rng.uniform(-1, 1)));
    net->golden_batch = size.golden_rows;
    net->golden_input.assign(calibration.begin(),
                             calibration.begin() + size_t{size.golden_rows} * net->input_dim());
    net->golden_output.resize(size_t{size.golden_rows} * net->output_dim());
    net->forward(net->golden_input.data(), size.golden_rows, net->golden_output.data());
  }

  learn::GraphOptions options;
  options.vertices_n = vertices;
  options.knn_k = vertices > 12 ? 12 : vertices - 1;  // a seed of a handful of vertices links them all
  options.alpha = position_dims == 2 ? 1.5f : 3.0f;  // 3-D spacing of the same vertex count is wider
  options.seed = 3;
  std::string err = learn::build_graph(data, in.tdr, norm_min, norm_max, options, &in.graph);
  if (!err.empty()) return err;

  in.alphas_cumprod = learn::cosine_alphas_cumprod(kSteps);
  in.time_embedding = learn::sinusoidal_time_embedding(kSteps, L::kTimeEmbedDim);
  planners::PackMeta& m = in.meta;
  std::strncpy(m.env, data.env.c_str(), sizeof(m.env) - 1);
  m.state_dim = state_dim;
  m.action_dim = 2;
  m.tdr_dim = kTdrDim;
  m.segment_env_steps = L::kSegmentEnvSteps;
  m.overlap_env_steps = L::kOverlapEnvSteps;
  m.knot_stride_env_steps = L::kKnotStrideEnvSteps;
  m.segment_knots = L::kSegmentKnots;
  m.overlap_knots = L::kOverlapKnots;
  m.default_segments_k = segments;
  m.diffusion_steps_t = kSteps;
  m.default_ddim_steps = kSteps < 10 ? kSteps : 10;
  m.time_embed_dim = L::kTimeEmbedDim;
  m.graph_k = in.graph.knn_k;
  m.graph_alpha = in.graph.alpha;
  m.cfg_weight = L::kCfgWeight;
  for (uint32_t d = 0; d < state_dim; ++d) {
    m.norm_min[d] = norm_min[d];
    m.norm_max[d] = norm_max[d];
  }
  learn::PackReport report;
  return learn::build_pack(in, bytes, &report);
}

std::string build_open_square_pack(std::vector<uint8_t>* bytes, uint32_t vertices, uint32_t segments) {
  return build_open_box_pack(bytes, vertices, segments, 2);
}

std::string build_open_square_student_pack(std::vector<uint8_t>* bytes,
                                           const std::vector<uint32_t>& timesteps, uint32_t vertices) {
  std::vector<uint8_t> teacher;
  const std::string err = build_open_square_pack(&teacher, vertices);
  if (!err.empty()) return err;
  return build_student_pack_from(teacher, bytes, timesteps);
}

std::string build_student_pack_from(const std::vector<uint8_t>& teacher, std::vector<uint8_t>* bytes,
                                    const std::vector<uint32_t>& timesteps) {
  planners::PlannerPack pack;
  if (pack.open(ByteSpan(teacher.data(), teacher.size())) != Status::kOk) return pack.error();
  planners::GoldenRecord g;
  std::vector<float> golden;
  uint32_t rows = 0;
  for (uint32_t i = 0; i < pack.golden_count(); ++i) {
    if (pack.golden(i, &g) == Status::kOk && g.network == planners::kSectionDenoiser) {
      golden.assign(g.input.begin(), g.input.end());
      rows = g.batch;
    }
  }
  learn::StudentPackInputs in;
  in.source = &teacher;
  std::string err = learn::dequantize_net(pack.denoiser_network().data(), pack.denoiser_network().size(),
                                          golden, rows, &in.student);
  if (!err.empty()) return err;
  in.calibration = golden;
  in.timesteps = timesteps;
  learn::PackReport report;
  return learn::build_student_pack(in, bytes, &report);
}

}  // namespace xd::test
