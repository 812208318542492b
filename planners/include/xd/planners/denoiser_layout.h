// The input/output layout of the compositional segment denoiser (CompDiffuser-style, facts
// §B), shared by the trainer (tools/learn), the exporter and the onboard sampler.
//
// A segment spans kSegmentEnvSteps = 160 env steps; neighbours overlap by 56 env steps
// (stride 104), so CompDiffuser's per-maze segment counts K apply (giant 8, large 6,
// medium 3). To keep the network small the segment is represented by knots every
// kKnotStrideEnvSteps = 4 env steps: 40 knots at env steps 0, 4, ..., 156 of the segment;
// neighbours share 14 knots (segment k's knots 26..39 are segment k+1's knots 0..13). The
// sampler interpolates linearly between knots for the controller. The goal is inpainted at
// knot 39, i.e. env step 156 of the last segment. Total plan length for K segments:
// (K - 1) * 104 + 157 env steps.
//
// States have the pack's state_dim D (2 for the point maze's (x, y), 6 for the drone's (p, v)),
// normalised per dimension to [-1, 1] with the dataset's own min/max (the pack's normalizer,
// computed from the data, never from a map). The temporal layout above is the same for every
// D; only the widths below scale with it (`layout_for(D)`).
//
// Network input, one row of input_dim floats, in this order:
//   [segment_offset,  +segment_floats)   x_t of the segment, knot-major (x0, y0, x1, y1, ...):
//                                        noisy; knot 0 replaced by the clean start when
//                                        start_inpaint = 1, knot 39 by the clean goal when
//                                        goal_inpaint = 1
//   [prev_chunk_offset, +chunk_floats)   previous segment's last 14 knots (noisy), zeros if absent
//   [next_chunk_offset, +chunk_floats)   next segment's first 14 knots (noisy), zeros if absent
//   flag_has_prev .. flag_goal_inpaint   has_prev, has_next, start_inpaint, goal_inpaint in {0, 1}
//   noise_level_prev, noise_level_next   sqrt(alpha_bar) of the prev / next chunk's level, 0 if absent
//   [time_embed_offset, +kTimeEmbedDim)  row t of the pack's time-embedding table (sinusoidal)
// Output: output_dim = segment_floats floats, the x0 prediction of the segment (normalised, knot-major).
//
// Diffusion: cosine schedule (Diffuser variant, s = 0.008), kDiffusionSteps = 512,
// x0-prediction, MSE loss with weight 0 on inpainted knots. Classifier-free guidance
// (kCfgWeight = 2) on the overlap conditions: the unconditional row zeroes both chunks,
// has_prev/has_next and both noise levels; the inpaint flags and inpainted knots stay.
#pragma once
#include <stdint.h>

namespace xd::planners::denoiser {

constexpr uint32_t kSegmentEnvSteps = 160;
constexpr uint32_t kOverlapEnvSteps = 56;
constexpr uint32_t kStrideEnvSteps = kSegmentEnvSteps - kOverlapEnvSteps;  // 104
constexpr uint32_t kKnotStrideEnvSteps = 4;
constexpr uint32_t kSegmentKnots = kSegmentEnvSteps / kKnotStrideEnvSteps;  // 40
constexpr uint32_t kOverlapKnots = kOverlapEnvSteps / kKnotStrideEnvSteps;  // 14
constexpr uint32_t kStrideKnots = kSegmentKnots - kOverlapKnots;            // 26
constexpr uint32_t kTimeEmbedDim = 32;
constexpr uint32_t kDiffusionSteps = 512;
constexpr float kCfgWeight = 2.0f;
constexpr uint32_t kPadFirstEnvSteps = 64;  // training windows: 64 copies of the first state

constexpr uint32_t kFlagCount = 4;
constexpr uint32_t kNoiseLevelCount = 2;

static_assert(kSegmentKnots * kKnotStrideEnvSteps == kSegmentEnvSteps, "knots tile the segment");
static_assert(kOverlapKnots * kKnotStrideEnvSteps == kOverlapEnvSteps, "knots tile the overlap");

// Offsets and widths of one network row for states of dimension state_dim. Pure arithmetic,
// constexpr: the trainer, the exporter, the pack reader and the sampler all derive the row from
// this one function, so they cannot disagree.
struct Layout {
  uint32_t state_dim;
  uint32_t segment_floats;  // kSegmentKnots * state_dim
  uint32_t chunk_floats;    // kOverlapKnots * state_dim
  uint32_t segment_offset;
  uint32_t prev_chunk_offset;
  uint32_t next_chunk_offset;
  uint32_t flag_has_prev, flag_has_next, flag_start_inpaint, flag_goal_inpaint;
  uint32_t noise_level_prev, noise_level_next;
  uint32_t time_embed_offset;
  uint32_t input_dim;
  uint32_t output_dim;
};

constexpr Layout layout_for(uint32_t state_dim) {
  Layout l{};
  l.state_dim = state_dim;
  l.segment_floats = kSegmentKnots * state_dim;
  l.chunk_floats = kOverlapKnots * state_dim;
  l.segment_offset = 0;
  l.prev_chunk_offset = l.segment_offset + l.segment_floats;
  l.next_chunk_offset = l.prev_chunk_offset + l.chunk_floats;
  const uint32_t flags = l.next_chunk_offset + l.chunk_floats;
  l.flag_has_prev = flags + 0;
  l.flag_has_next = flags + 1;
  l.flag_start_inpaint = flags + 2;
  l.flag_goal_inpaint = flags + 3;
  const uint32_t levels = flags + kFlagCount;
  l.noise_level_prev = levels + 0;
  l.noise_level_next = levels + 1;
  l.time_embed_offset = levels + kNoiseLevelCount;
  l.input_dim = l.time_embed_offset + kTimeEmbedDim;
  l.output_dim = l.segment_floats;
  return l;
}

// The shipped packs' widths; a change breaks every pack, so it has to be deliberate.
static_assert(layout_for(2).input_dim == 174 && layout_for(2).output_dim == 80, "point-maze layout changed");
static_assert(layout_for(6).input_dim == 446 && layout_for(6).output_dim == 240, "drone layout changed");

}  // namespace xd::planners::denoiser
