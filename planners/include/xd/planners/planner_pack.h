// PlannerPack: zero-copy, fully validated view of a planner pack (format: pack_format.h).
//
// open() checks the blob envelope (magic 'XDPK', version, sizes, every CRC) and then every
// section's inside: meta ranges and a NUL-terminated env name, finite normalizer with
// min < max, network sections (QuantizedMlp::validate: shapes chain, scales, biases), graph
// counts, CSR offsets monotonic from 0 to E, neighbor indices < V and != self, finite
// non-negative costs, finite states and embeddings, schedule monotonic in (0, 1], golden
// record shapes matching their networks, and (version 2) the sampler section: format, flags,
// a fixed schedule strictly decreasing below T whose length is META's default_ddim_steps.
// Nothing is read before it is checked. Version 1 packs (no SMPL) open as before, with the
// free schedule and the guidance pair (PackSampler's defaults).
//
// The buffer stays owned by the caller; it must outlive the pack, stay unchanged and be
// 4-byte aligned (float views point into it). open() never allocates and never crashes on
// any input (fuzzed: tests/fuzz/planner_pack_fuzz.cc). Cost: O(bytes) (CRC + scans).
// Errors: kInvalidArgument (null or misaligned buffer), kTruncated, kBadMagic,
// kUnsupportedVersion, kCorrupt, kNotFound (a required section missing); error() names the
// failed check in a static string.
#pragma once
#include <stdint.h>

#include "xd/planners/graph_view.h"
#include "xd/planners/pack_format.h"
#include "xd/planners/quantized_mlp.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

// The META section, decoded. Lengths in env steps unless named otherwise.
struct PackMeta {
  char env[kEnvNameBytes] = {};  // NUL-terminated, e.g. "pointmaze-giant-stitch"
  uint32_t state_dim = 0;        // 2 for the point maze (x, y in metres)
  uint32_t action_dim = 0;
  uint32_t tdr_dim = 0;          // TDR embedding dimension d
  uint32_t segment_env_steps = 0;      // H = 160
  uint32_t overlap_env_steps = 0;      // O = 56
  uint32_t knot_stride_env_steps = 0;  // S = 4
  uint32_t segment_knots = 0;          // H / S = 40
  uint32_t overlap_knots = 0;          // O / S = 14
  uint32_t default_segments_k = 0;     // K per maze (giant 8, large 6, medium 3)
  uint32_t diffusion_steps_t = 0;      // T = 512
  uint32_t default_ddim_steps = 0;
  uint32_t time_embed_dim = 0;         // E
  uint32_t graph_k = 0;                // kNN k used to build the graph
  float graph_alpha = 0.0f;            // edge threshold, TDR units
  float cfg_weight = 0.0f;             // classifier-free guidance w
  uint32_t tdr_train_steps = 0;        // how long each network trained (honesty in packs)
  uint32_t denoiser_train_steps = 0;
  // The plans' pace: env steps per TDR unit at the data's most direct motions (a low percentile,
  // 10th by default, of step gap over TDR distance on in-episode pairs, measured by `xdtool
  // export`; ~1 when the TDR has learned shortest temporal distances). 0 in packs made before it.
  float env_steps_per_tdr_unit = 0.0f;
  // The data's pace across one segment stride: the median of stride / TDR distance over
  // in-episode pairs one stride apart (`xdtool export`). The adaptive horizon sizes K with it,
  // so the denoiser sees segments as long as those it was trained on. 0 = not calibrated.
  float segment_env_steps_per_tdr_unit = 0.0f;
  float norm_min[kMaxStateDim] = {};   // LimitsNormalizer: x_n = 2 (x - min) / (max - min) - 1
  float norm_max[kMaxStateDim] = {};
};

// The SMPL section, decoded (pack_format.h). The defaults are a version 1 pack's sampler.
struct PackSampler {
  // 0: the uniform DDIM schedule with steps chosen per plan (a teacher). S > 0: exactly these
  // S timesteps, in order (a distilled student); plans must ask for S steps (or the default).
  uint32_t step_count = 0;
  Span<const uint32_t> timesteps;  // step_count entries, strictly decreasing, each < T
  // The denoiser's output is already the guidance mix: one row per segment and step.
  bool guidance_folded = false;
  // The waypoint guidance eta this sampler was tuned for (PlanRequest::guidance_scale =
  // kPackGuidance takes it): a few-step student pulls towards the waypoints only at its few
  // steps and may want more than the teachers' 0.8. In (0, 1].
  float guidance_scale = 0.8f;
  bool fixed_schedule() const { return step_count > 0; }
};

// One golden record: inputs and the float LibTorch outputs for a network.
struct GoldenRecord {
  uint32_t network = 0;  // kSectionTdr or kSectionDenoiser
  uint32_t batch = 0, in_dim = 0, out_dim = 0;
  Span<const float> input;         // batch x in_dim
  Span<const float> float_output;  // batch x out_dim
  float int8_max_abs_error = 0.0f; // as measured by the exporter
};

class PlannerPack {
 public:
  Status open(ByteSpan bytes);
  bool is_open() const { return open_; }
  const char* error() const { return error_; }

  const PackMeta& meta() const { return meta_; }
  // True when meta().env equals `env` (so a pack for another maze is refused by the caller).
  bool is_for_env(const char* env) const;
  const GraphView& graph() const { return graph_; }
  ByteSpan tdr_network() const { return tdr_; }
  ByteSpan denoiser_network() const { return denoiser_; }
  const NetworkInfo& tdr_info() const { return tdr_info_; }
  const NetworkInfo& denoiser_info() const { return denoiser_info_; }
  Span<const float> alphas_cumprod() const { return alphas_cumprod_; }  // length T
  Span<const float> time_embedding() const { return time_embedding_; }  // T x E, row t
  const PackSampler& sampler() const { return sampler_; }
  uint16_t format_version() const { return version_; }  // kPackVersionNoSampler or kPackVersion
  uint32_t golden_count() const { return golden_count_; }
  Status golden(uint32_t index, GoldenRecord* out) const;

  // Normalises / denormalises state_dim values with the pack's normalizer.
  void normalize(const float* state, float* normalized) const;
  void denormalize(const float* normalized, float* state) const;

 private:
  Status fail(Status status, const char* message);
  Status parse_meta(ByteSpan section);
  Status parse_graph(ByteSpan section);
  Status parse_schedule(ByteSpan section);
  Status parse_golden(ByteSpan section);
  Status parse_sampler(ByteSpan section);

  BlobReader blob_;
  PackMeta meta_;
  GraphView graph_;
  ByteSpan tdr_, denoiser_, golden_;
  NetworkInfo tdr_info_, denoiser_info_;
  Span<const float> alphas_cumprod_, time_embedding_;
  uint32_t golden_count_ = 0;
  PackSampler sampler_;
  uint16_t version_ = 0;
  bool open_ = false;
  const char* error_ = "not opened";
};

}  // namespace xd::planners
