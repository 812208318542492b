// Shared helpers of the learn tests: a complete planner pack built from untrained nets on the
// synthetic corridor (no LibTorch), aligned byte buffers, re-sealing after a deliberate edit.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "float_net.h"
#include "graph_builder.h"
#include "learn_data.h"
#include "pack_writer.h"
#include "schedule.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/planners/pack_format.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"

namespace xd::learn::test {

// A pack file kept 4-byte aligned, as PlannerPack requires.
struct AlignedBytes {
  std::vector<uint32_t> words;
  size_t size = 0;
  explicit AlignedBytes(const std::vector<uint8_t>& b) : words((b.size() + 3) / 4), size(b.size()) {
    std::memcpy(words.data(), b.data(), b.size());
  }
  uint8_t* data() { return reinterpret_cast<uint8_t*>(words.data()); }
  ByteSpan span(size_t n) const { return ByteSpan(reinterpret_cast<const uint8_t*>(words.data()), n); }
  ByteSpan span() const { return span(size); }
};

inline void randomize(FloatNet* net, uint64_t seed, float scale) {
  Pcg32 rng(seed, 1);
  for (FloatLayer& L : net->layers) {
    const float s = scale / std::sqrt(static_cast<float>(L.in));
    for (float& w : L.weights) w = s * (2.0f * rng.uniform_f() - 1.0f);
    for (float& b : L.bias) b = 0.1f * (2.0f * rng.uniform_f() - 1.0f);
  }
}

// Golden rows from the float forward (the LibTorch role, for tests that run without torch).
inline void set_float_golden(FloatNet* net, const std::vector<float>& rows, uint32_t count) {
  net->golden_batch = count;
  net->golden_input.assign(rows.begin(), rows.begin() + static_cast<size_t>(count) * net->input_dim());
  net->golden_output.resize(static_cast<size_t>(count) * net->output_dim());
  net->forward(net->golden_input.data(), count, net->golden_output.data());
}

inline PackInputs make_pack_inputs(const sim::Dataset& data, uint64_t seed, bool float_weights) {
  namespace dl = planners::denoiser;
  PackInputs in;
  in.tdr = make_plain_mlp_shape(2, {64, 64}, 16);
  randomize(&in.tdr, seed, 1.5f);
  in.denoiser = make_residual_mlp_shape(dl::layout_for(2).input_dim, 64, 2, dl::layout_for(2).output_dim);
  randomize(&in.denoiser, seed + 1, 1.0f);
  const Limits lim = compute_limits(data);
  in.alphas_cumprod = cosine_alphas_cumprod(dl::kDiffusionSteps);
  in.time_embedding = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
  Pcg32 rng(seed, 2);
  Gaussian gauss;
  in.tdr_calibration.resize(2 * 1024);
  for (uint32_t r = 0; r < 1024; ++r) {
    normalize_row(lim, data.observation(rng.bounded(static_cast<uint32_t>(data.rows()))), &in.tdr_calibration[2 * r]);
  }
  DenoiserBatch batch;
  sample_denoiser_batch(data, lim, static_cast<uint32_t>(data.episodes()), in.alphas_cumprod, in.time_embedding, 512,
                        rng, gauss, &batch);
  in.denoiser_calibration = batch.input;
  set_float_golden(&in.tdr, in.tdr_calibration, 8);
  set_float_golden(&in.denoiser, in.denoiser_calibration, 8);
  GraphOptions go;
  go.vertices_n = 300;
  go.knn_k = 10;
  go.alpha = 1.0f;
  go.auto_alpha = false;
  go.seed = seed;
  build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &in.graph);
  planners::PackMeta& m = in.meta;
  std::strncpy(m.env, "synthetic-corridor", sizeof(m.env) - 1);
  m.state_dim = 2;
  m.action_dim = 2;
  m.tdr_dim = in.tdr.output_dim();
  m.segment_env_steps = dl::kSegmentEnvSteps;
  m.overlap_env_steps = dl::kOverlapEnvSteps;
  m.knot_stride_env_steps = dl::kKnotStrideEnvSteps;
  m.segment_knots = dl::kSegmentKnots;
  m.overlap_knots = dl::kOverlapKnots;
  m.default_segments_k = 3;
  m.diffusion_steps_t = dl::kDiffusionSteps;
  m.default_ddim_steps = 20;
  m.time_embed_dim = dl::kTimeEmbedDim;
  m.graph_k = go.knn_k;
  m.graph_alpha = in.graph.alpha;
  m.cfg_weight = dl::kCfgWeight;
  for (int d = 0; d < 2; ++d) {
    m.norm_min[d] = lim.min[d];
    m.norm_max[d] = lim.max[d];
  }
  in.float_weights = float_weights;
  return in;
}

// Stamps a valid whole-file CRC and section CRCs back on after an edit, so that the checks
// behind the CRCs are reached.
inline void reseal(uint8_t* blob, size_t size) {
  const uint16_t count = load_le16(blob + 6);
  for (uint16_t i = 0; i < count; ++i) {
    uint8_t* e = blob + kBlobHeaderBytes + kBlobSectionEntryBytes * i;
    const uint32_t off = load_le32(e + 4), len = load_le32(e + 8);
    if (static_cast<size_t>(off) + len <= size) store_le32(e + 12, crc32(blob + off, len));
  }
  store_le32(blob + 12, blob_crc(blob, size));
}

// Byte offset of a section's content inside the pack.
inline size_t section_offset(const uint8_t* blob, uint32_t type) {
  const uint16_t count = load_le16(blob + 6);
  for (uint16_t i = 0; i < count; ++i) {
    const uint8_t* e = blob + kBlobHeaderBytes + kBlobSectionEntryBytes * i;
    if (load_le32(e) == type) return load_le32(e + 4);
  }
  return 0;
}

}  // namespace xd::learn::test
