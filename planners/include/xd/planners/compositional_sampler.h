// CompositionalSampler: step 4 of XDiffuser. Guided compositional DDIM (paper §4.3, facts §B.4)
// on the pack's segment denoiser: K overlapping segments, each conditioned on its neighbours'
// noisy overlap chunks, start inpainted in the first and goal in the last, updated in
// Gauss-Seidel order ("interleave") at every DDIM step, with classifier-free guidance on the
// overlap conditions. Optional waypoint guidance pulls the x0 estimate toward timed waypoints
// with triangular windows lambda_m(t) = max(0, 1 - |t - t_m| / r), r = the overlap (56 env
// steps): a gradient step on E = sum_m sum_t lambda_m(t) ||x0_t - w_m||^2, normalised per knot
// so that eta in (0, 1] is the fraction of the way to the lambda-weighted waypoint mean, taken
// in normalised coordinates on the clipped x0 estimate before the DDIM update (the paper
// leaves this choice open; see docs/planner.md). Best-of-N: N candidates are denoised side by side and
// the one whose adjacent segments agree best on their overlaps wins (CompDiffuser's ranking);
// overlaps are then blended with CompDiffuser's exponential weights.
//
// Everything is in the denoiser's normalised state space ([-1, 1] per dimension).
// Memory: configure() takes the buffers for max_segments x max_candidates from the arena;
// sample() allocates nothing. Cost: ddim_steps x K network runs of batch 2N each, or of batch N
// when the pack's student has the guidance folded in (PackSampler).
// Schedule: the pack's sampler (PlannerPack::sampler()): a teacher's uniform DDIM schedule with
// ddim_steps chosen per call, or a distilled student's fixed timesteps (ddim_steps must then be
// their count).
// Determinism: the initial noise comes from Pcg32(seed); the same inputs give the same bits.
#pragma once
#include <stdint.h>

#include "xd/planners/denoiser_layout.h"
#include "xd/planners/planner_pack.h"
#include "xd/planners/quantized_mlp.h"
#include "xd/planners/waypoints.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

constexpr uint32_t kMaxSegments = 16;

struct SamplerParams {
  uint32_t segments = 8;                    // K, 1 .. configured max_segments
  uint32_t ddim_steps = 10;                 // 1 .. T; a fixed-schedule pack: its step count
  float cfg_weight = 2.0f;                  // classifier-free guidance w on the overlap conditions
  float guidance_scale = 0.0f;              // eta in [0, 1]; 0 switches waypoint guidance off
  float guidance_radius_env_steps = 56.0f;  // r
  uint32_t candidates = 1;                  // N, 1 .. configured max_candidates
  uint64_t seed = 0;
  // Where the previous neighbour's chunk comes from. false: its x_t from before this step's
  // update (the level t the denoiser was trained on, facts §B.3: t or t-1). true: its already
  // updated x_{t_prev} (CompDiffuser's Gauss-Seidel order), fed with its own noise level.
  bool prev_chunk_updated = false;
  // With prev_chunk_updated = false every segment is conditioned on its neighbours' x_t from
  // before this step's updates: the K segments do not depend on each other within a step. Then
  // batch_segments runs them in ONE network call of 2NK rows per DDIM step instead of K calls of
  // 2N rows, with bit-identical results (rows are independent in every kernel). Needs
  // configure(batch_segments = true); refused (kInvalidArgument) with prev_chunk_updated.
  bool batch_segments = false;
};

struct SampleStats {
  uint32_t network_calls = 0;    // QuantizedMlp::run calls
  uint32_t ddim_steps_done = 0;  // < ddim_steps when the budget's deadline cut the sampling short
  uint32_t chosen_candidate = 0;
  float overlap_mse = 0.0f;  // the chosen candidate's overlap disagreement (normalised units)
};

class CompositionalSampler {
 public:
  // Knots of a K-segment plan: (K - 1) * stride_knots + segment_knots.
  static uint32_t plan_knots(const PackMeta& meta, uint32_t segments);

  // Arena bytes configure() takes (including alignment slack).
  static size_t arena_bytes(const PackMeta& meta, uint32_t max_segments, uint32_t max_candidates,
                            bool batch_segments = false);
  // The denoiser batch the sampler needs: 2N rows, or 2NK with batch_segments.
  // (Sized for the guidance pair, so it holds a folded student's N rows too.)
  static uint32_t denoiser_batch(uint32_t max_segments, uint32_t max_candidates, bool batch_segments);
  // Network rows per candidate and segment in one DDIM step: 2 (guidance pair) or 1 (folded).
  uint32_t rows_per_candidate() const { return rows_per_candidate_; }

  // The pack and the configured denoiser (max_batch >= denoiser_batch(...)) must outlive the
  // sampler. batch_segments: room for one call of 2NK rows per DDIM step (SamplerParams).
  // Errors: kInvalidArgument (sizes, a denoiser whose dims do not match the layout),
  // kArenaFull, kArenaSealed.
  Status configure(const PlannerPack& pack, QuantizedMlp* denoiser, Arena& arena, uint32_t max_segments,
                   uint32_t max_candidates, bool batch_segments = false);

  // start/goal: normalised states (state_dim floats). waypoints: normalised states with
  // time_env_steps on the plan's time axis (0 = start). out_knots: plan_knots(K) x state_dim.
  // The budget's deadline (or cancel flag) is polled once per DDIM step; when it fires, the
  // current x0 estimates are returned (stats->ddim_steps_done tells how far it got).
  // Errors: kNotConfigured, kInvalidArgument (params out of range, NaN inputs, small output,
  // ddim_steps other than a fixed schedule's count).
  Status sample(const float* start, const float* goal, Span<const Waypoint> waypoints,
                const SamplerParams& params, Precision precision, const Budget& budget, Span<float> out_knots,
                SampleStats* stats);

 private:
  float* segment(uint32_t candidate, uint32_t k) const;
  float* estimate(uint32_t candidate, uint32_t k) const;
  void build_rows(float* rows, uint32_t k, uint32_t K, uint32_t t, float chunk_level_prev,
                  float chunk_level_next, const float* start, const float* goal, uint32_t candidates,
                  bool prev_updated);
  // CFG mix, guidance, inpainting and the DDIM update of segment k of candidate c from its
  // network outputs (cond row, uncond row next to it).
  void update_segment(uint32_t c, uint32_t k, uint32_t K, const float* cond, const float* start,
                      const float* goal, Span<const Waypoint> waypoints, const SamplerParams& p,
                      const double* coefficients);
  void apply_guidance(uint32_t k, float* x0, Span<const Waypoint> waypoints, float eta, float radius) const;
  float overlap_mse(uint32_t candidate, uint32_t K) const;
  void merge(uint32_t candidate, uint32_t K, Span<float> out) const;

  const PlannerPack* pack_ = nullptr;
  QuantizedMlp* denoiser_ = nullptr;
  uint32_t max_segments_ = 0, max_candidates_ = 0;
  bool batch_segments_ = false;
  uint32_t dim_ = 0, knots_ = 0, overlap_knots_ = 0, stride_knots_ = 0, knot_env_steps_ = 0;
  denoiser::Layout layout_{};  // row offsets for the pack's state_dim
  uint32_t input_dim_ = 0, embed_dim_ = 0;
  uint32_t rows_per_candidate_ = 2;
  float* x_ = nullptr;         // candidates x K x knots x dim: the current noisy samples
  float* x0_ = nullptr;        // candidates x K x knots x dim: the latest x0 estimates
  float* x_before_ = nullptr;  // candidates x knots x dim: segment k-1's x_t before its update
  float* rows_in_ = nullptr;   // 2 x candidates (x K with batch_segments) x input_dim
  float* rows_out_ = nullptr;  // the same rows x knots x dim
  float* blend_ = nullptr;     // overlap_knots: weight of the earlier segment
  bool configured_ = false;
};

}  // namespace xd::planners
