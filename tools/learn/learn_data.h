// Torch-free data plumbing of the learners: the normalizer, TDR and denoiser training batches
// (HILP/GAS goal sampling; CompDiffuser windows and neighbour conditioning), and a synthetic
// corridor dataset for tests. Everything is drawn from a caller's Pcg32, so the same seed
// gives the same batches. The learners see only the Dataset: no maze map.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "xd/rtcore/random.h"
#include "xd/sim/dataset.h"

namespace xd::learn {

// Per-dimension min/max of all observations (CompDiffuser's LimitsNormalizer, from data).
struct Limits {
  std::vector<float> min, max;
};
Limits compute_limits(const sim::Dataset& data);
void normalize_row(const Limits& lim, const float* raw, float* out);

// Episodes [0, train_episodes) train, the rest are held out for evaluation.
uint32_t train_episode_count(const sim::Dataset& data, double holdout_share);

// ---- TDR (HILP with n-step targets): rows s, s_n = the state n steps later in the same
// episode, and a goal g. The target of V(s, g) is reward + discount * V(s_n, g) with
// reward = -(1 - gamma^m) / (1 - gamma), m = min(n, k) where k is the goal's step offset when g
// lies ahead in the same episode (then the discounted distance is known exactly, discount = 0),
// else m = n and discount = gamma^n. n = 1 is HILP's one-step target; a larger n carries
// distance n steps per bootstrap, so long distances are learned in far fewer updates.
struct TdrBatchOptions {
  double gamma = 0.99;
  double p_traj = 0.625;    // geometric future goal in the same episode, else uniform random row
  uint32_t n_step_max = 1;  // n is drawn uniformly from [1, n_step_max] per row
};
struct TdrBatch {
  std::vector<float> s, s_n, g;       // batch x dim, normalised
  std::vector<float> reward, discount;  // batch
};
// Draws from episodes [0, episodes_used). Episodes shorter than 2 rows are skipped.
void sample_tdr_batch(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used,
                      const TdrBatchOptions& options, uint32_t batch, Pcg32& rng, Gaussian& gauss, TdrBatch* out);

// ---- Denoiser (layout of planners/denoiser_layout.h).
// Widths follow denoiser::layout_for(data.observation_dim).
struct DenoiserBatch {
  std::vector<float> input;       // batch x input_dim
  std::vector<float> target;      // batch x output_dim: clean x0 of the window
  std::vector<float> weight;      // batch x output_dim: 0 on inpainted knots, else 1
  std::vector<float> scratch_x0;  // one window's clean knots, reused across calls
};
// Multiplies the loss weight of every knot's dimension k by per_dim[k] (per_dim empty: no
// change; else one weight per state dimension). The fixed-loss and parity rows keep weight 1.
void weight_channels(const std::vector<float>& per_dim, uint32_t state_dim, DenoiserBatch* batch);

// The same episodes with each state cut to its first `dims` dimensions (<= observation_dim);
// actions are kept as they are. For probes that ask what the other channels cost.
sim::Dataset first_state_dims(const sim::Dataset& data, uint32_t dims);

void sample_denoiser_batch(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used,
                           const std::vector<float>& alphas_cumprod, const std::vector<float>& time_embedding,
                           uint32_t batch, Pcg32& rng, Gaussian& gauss, DenoiserBatch* out);

// One clean training window (segment_knots x dim, normalised) of a random episode: 160 env
// steps at stride 4 over [64 copies of the first state] + the episode (CompDiffuser's).
void sample_window(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used, Pcg32& rng,
                   float* x0);

// ---- Distillation (trainers.h: distill_denoiser): clean windows with the noise that puts them
// at any level (x_t = sqrt(abar) x0 + sqrt(1 - abar) noise, the same noise at every level, as
// a DDIM trajectory keeps it), chunk noise for the neighbours' overlap conditions, and the
// sampler's conditions per side: a neighbour's chunk (p_neighbour) or the inpainted end (a
// plan's first / last segment). Never "none": the sampler's conditional rows always have one.
struct DistillWindows {
  std::vector<float> x0, noise;                                        // batch x segment_floats
  std::vector<float> prev_noise, next_noise;                           // batch x chunk_floats
  std::vector<float> has_prev, has_next, start_inpaint, goal_inpaint;  // batch, 0 or 1
  std::vector<uint32_t> step;  // batch: the student step, uniform in [0, steps)
};
void sample_distill_windows(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used,
                            uint32_t batch, uint32_t student_steps, double p_neighbour, Pcg32& rng,
                            Gaussian& gauss, DistillWindows* out);

// ---- Synthetic world for tests: a U-shaped corridor (up x = 0, across y = 4, down x = 4) of
// arc length 12 m. A wall separates the two legs at the bottom: (0, 0) and (4, 0) are 4 m
// apart in the plane but 12 m apart along the corridor. Episodes are noisy walks of
// `episode_rows` rows along the arc at ~0.2 m/step, stitch-like (random start, random
// direction, bounce at the ends).
sim::Dataset make_corridor_dataset(uint32_t episodes, uint32_t episode_rows, uint64_t seed);
// Arc-length position (m) of the corridor point nearest to (x, y) (tests only).
float corridor_arc_m(float x, float y);

// Spearman rank correlation of two equal-length series (ties get average ranks).
double spearman(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace xd::learn
