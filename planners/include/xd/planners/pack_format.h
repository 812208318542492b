// The planner pack file format: one rtcore blob (xd/rtcore/blob.h: header, section table,
// per-section and whole-file CRC32), magic 'XDPK', version kPackVersion. Written by
// `xdtool export` (tools/learn/pack_writer), read zero-copy by PlannerPack. Little-endian;
// every field is 4 bytes wide so that each array inside a section is 4-byte aligned (sections
// themselves start on 16-byte boundaries).
//
// Sections (type fourcc: content):
//  'META' meta and normalizer (PackMeta, kMetaBytes fixed):
//      char env[48] (NUL-padded, e.g. "pointmaze-giant-stitch"); u32 state_dim, action_dim,
//      tdr_dim, segment_env_steps, overlap_env_steps, knot_stride_env_steps, segment_knots,
//      overlap_knots, default_segments_k, diffusion_steps_t, default_ddim_steps,
//      time_embed_dim, graph_k; f32 graph_alpha, cfg_weight; u32 tdr_train_steps,
//      denoiser_train_steps; f32 env_steps_per_tdr_unit, segment_env_steps_per_tdr_unit (0 = not
//      calibrated); reserved[1];
//      f32 norm_min[8], norm_max[8] (first state_dim used).
//  'TDRN' TDR encoder phi: a network section (below), input = normalised state, output = R^d.
//  'GRPH' graph: u32 vertex_count, state_dim, embed_dim, edge_count; f32 states[V*state_dim]
//      (raw, un-normalised); f32 embeddings[V*embed_dim]; u32 row_offsets[V+1];
//      u32 neighbors[E]; f32 costs[E]. Undirected, both directions stored.
//  'DNSN' denoiser: a network section, layout of xd/planners/denoiser_layout.h.
//  'SCHD' schedule: u32 steps_t, embed_dim; f32 alphas_cumprod[T]; f32 time_embedding[T*E].
//  'SMPL' the sampler (version 2 packs only; a version 1 pack has none and means the free
//      schedule with a guidance pair): u32 format (kSamplerFormat), flags (bit 0
//      kSamplerFlagGuidanceFolded: the denoiser's output already is the classifier-free guidance
//      mix at the pack's cfg_weight, so one network run per segment and step replaces the
//      conditional/unconditional pair), step_count S, f32 guidance_scale (the waypoint
//      guidance eta the schedule was tuned for, in (0, 1]; 0: none, the planner's 0.8, which
//      the 20-step teachers were tuned at; a request's kPackGuidance takes it); u32 timesteps[S].
//      S = 0: the uniform DDIM schedule, steps chosen per plan (1 .. T; META default_ddim_steps
//      by default); a teacher pack. S > 0: the fixed schedule of a distilled student: the plan
//      visits timesteps[0] > timesteps[1] > ... > timesteps[S-1] (each < T), stepping from each
//      to the next and from the last to the clean sample; META default_ddim_steps == S.
//  'GOLD' golden vectors: u32 record_count; per record: u32 network (fourcc of TDRN/DNSN),
//      batch, in_dim, out_dim; f32 input[batch*in_dim]; f32 float_output[batch*out_dim] (from
//      the float LibTorch model); f32 int8_max_abs_error (measured at export).
//
// Network section ("QMLP", executed by QuantizedMlp): a chain of fully connected layers with
// optional ReLU and residual skips, quantized per output channel.
//   header (kNetHeaderBytes): u32 format (kNetFormat), layer_count, input_dim, output_dim,
//      flags (bit 0: float weights present); f32 input_scale; i32 input_zero_point; u32 0.
//   per layer: u32 in_features, out_features, activation (NetActivation), skip (NetSkip);
//      f32 out_scale; i32 out_zero_point; f32 sum_scale; i32 sum_zero_point (after the skip add;
//      0/0 unless skip == kAdd); i8 weights[out*in] padded with zeros to a multiple of 4;
//      i32 bias[out] (scale input_scale * weight_scale[o]); f32 weight_scale[out];
//      when flags bit 0: f32 float_weights[out*in]; f32 float_bias[out].
//   Semantics: y = act(W x + b); skip kSave keeps this layer's input, skip kAdd adds the kept
//   tensor after the activation (a residual block: h + W2 relu(W1 h)). The output of the last
//   layer (its sum when it adds) is dequantized as the network output.
#pragma once
#include <stdint.h>

#include "xd/rtcore/blob.h"

namespace xd::planners {

constexpr uint32_t kPackMagic = fourcc("XDPK");
// 2: adds the SMPL section. The reader also accepts kPackVersionNoSampler (1).
constexpr uint16_t kPackVersion = 2;
constexpr uint16_t kPackVersionNoSampler = 1;

constexpr uint32_t kSectionMeta = fourcc("META");
constexpr uint32_t kSectionTdr = fourcc("TDRN");
constexpr uint32_t kSectionGraph = fourcc("GRPH");
constexpr uint32_t kSectionDenoiser = fourcc("DNSN");
constexpr uint32_t kSectionSchedule = fourcc("SCHD");
constexpr uint32_t kSectionGolden = fourcc("GOLD");
constexpr uint32_t kSectionSampler = fourcc("SMPL");

constexpr uint32_t kSamplerFormat = 1;
constexpr uint32_t kSamplerHeaderBytes = 16;
constexpr uint32_t kSamplerFlagGuidanceFolded = 1u;
constexpr uint32_t kMaxSamplerSteps = 64;  // a fixed schedule's length

constexpr uint32_t kEnvNameBytes = 48;
constexpr uint32_t kMaxStateDim = 8;
constexpr uint32_t kMetaBytes = kEnvNameBytes + 13 * 4 + 2 * 4 + 5 * 4 + 2 * kMaxStateDim * 4;  // 192

constexpr uint32_t kNetFormat = 1;
constexpr uint32_t kNetHeaderBytes = 32;
constexpr uint32_t kNetLayerHeaderBytes = 32;
constexpr uint32_t kNetFlagFloatWeights = 1u;
constexpr uint32_t kMaxNetLayers = 16;
constexpr uint32_t kMaxNetFeatures = 1024;

enum class NetActivation : uint32_t { kNone = 0, kRelu = 1 };
enum class NetSkip : uint32_t { kNone = 0, kSave = 1, kAdd = 2 };

// Limits the reader enforces (a pack over them is refused as kCorrupt).
constexpr uint32_t kMaxGraphVertices = 1u << 20;
constexpr uint32_t kMaxGraphEdges = 1u << 26;
constexpr uint32_t kMaxDiffusionSteps = 4096;
constexpr uint32_t kMaxTimeEmbedDim = 256;
constexpr uint32_t kMaxGoldenRecords = 16;

}  // namespace xd::planners
