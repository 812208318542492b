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
// States are (x, y) normalised per dimension to [-1, 1] with the dataset's own min/max (the
// pack's normalizer, computed from the data, never from a map).
//
// Network input, one row of kInputDim floats, in this order:
//   [kSegmentOffset,  +kSegmentFloats)  x_t of the segment, knot-major (x0, y0, x1, y1, ...):
//                                       noisy; knot 0 replaced by the clean start when
//                                       start_inpaint = 1, knot 39 by the clean goal when
//                                       goal_inpaint = 1
//   [kPrevChunkOffset, +kChunkFloats)   previous segment's last 14 knots (noisy), zeros if absent
//   [kNextChunkOffset, +kChunkFloats)   next segment's first 14 knots (noisy), zeros if absent
//   kFlagsOffset + 0..3                 has_prev, has_next, start_inpaint, goal_inpaint in {0, 1}
//   kNoiseLevelOffset + 0..1            sqrt(alpha_bar) of the prev / next chunk's level, 0 if absent
//   [kTimeEmbedOffset, +kTimeEmbedDim)  row t of the pack's time-embedding table (sinusoidal)
// Output: kOutputDim floats, the x0 prediction of the segment (normalised, knot-major).
//
// Diffusion: cosine schedule (Diffuser variant, s = 0.008), kDiffusionSteps = 512,
// x0-prediction, MSE loss with weight 0 on inpainted knots. Classifier-free guidance
// (kCfgWeight = 2) on the overlap conditions: the unconditional row zeroes both chunks,
// has_prev/has_next and both noise levels; the inpaint flags and inpainted knots stay.
#pragma once
#include <stdint.h>

namespace xd::planners::denoiser {

constexpr uint32_t kStateDim = 2;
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

constexpr uint32_t kSegmentFloats = kSegmentKnots * kStateDim;  // 80
constexpr uint32_t kChunkFloats = kOverlapKnots * kStateDim;    // 28
constexpr uint32_t kSegmentOffset = 0;
constexpr uint32_t kPrevChunkOffset = kSegmentOffset + kSegmentFloats;
constexpr uint32_t kNextChunkOffset = kPrevChunkOffset + kChunkFloats;
constexpr uint32_t kFlagsOffset = kNextChunkOffset + kChunkFloats;
constexpr uint32_t kFlagHasPrev = kFlagsOffset + 0;
constexpr uint32_t kFlagHasNext = kFlagsOffset + 1;
constexpr uint32_t kFlagStartInpaint = kFlagsOffset + 2;
constexpr uint32_t kFlagGoalInpaint = kFlagsOffset + 3;
constexpr uint32_t kNoiseLevelOffset = kFlagsOffset + 4;
constexpr uint32_t kNoiseLevelPrev = kNoiseLevelOffset + 0;
constexpr uint32_t kNoiseLevelNext = kNoiseLevelOffset + 1;
constexpr uint32_t kTimeEmbedOffset = kNoiseLevelOffset + 2;
constexpr uint32_t kInputDim = kTimeEmbedOffset + kTimeEmbedDim;  // 174
constexpr uint32_t kOutputDim = kSegmentFloats;                   // 80

static_assert(kSegmentKnots * kKnotStrideEnvSteps == kSegmentEnvSteps, "knots tile the segment");
static_assert(kOverlapKnots * kKnotStrideEnvSteps == kOverlapEnvSteps, "knots tile the overlap");
static_assert(kInputDim == 174, "layout changed: update the trainer, exporter and sampler");

}  // namespace xd::planners::denoiser
