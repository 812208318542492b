#include "xd/planners/compositional_sampler.h"

#include "numeric.h"
#include <string.h>

#include "xd/planners/denoiser_layout.h"
#include "xd/rtcore/det_math.h"
#include "xd/rtcore/random.h"

namespace xd::planners {
namespace {

namespace L = denoiser;

float clip1(float v) { return v < -1.0f ? -1.0f : (v > 1.0f ? 1.0f : v); }
using detail::is_finite;

}  // namespace

uint32_t CompositionalSampler::plan_knots(const PackMeta& meta, uint32_t segments) {
  if (segments == 0) return 0;
  return (segments - 1) * (meta.segment_knots - meta.overlap_knots) + meta.segment_knots;
}

uint32_t CompositionalSampler::denoiser_batch(uint32_t max_segments, uint32_t max_candidates,
                                              bool batch_segments) {
  return 2 * max_candidates * (batch_segments ? max_segments : 1);
}

size_t CompositionalSampler::arena_bytes(const PackMeta& meta, uint32_t max_segments, uint32_t max_candidates,
                                         bool batch_segments) {
  const size_t knot_floats = size_t{meta.segment_knots} * meta.state_dim;
  const size_t per_plan = size_t{max_candidates} * max_segments * knot_floats;
  const size_t rows = denoiser_batch(max_segments, max_candidates, batch_segments);
  const size_t floats = 2 * per_plan + size_t{max_candidates} * knot_floats +
                        rows * (L::layout_for(meta.state_dim).input_dim + knot_floats) + meta.overlap_knots;
  return floats * sizeof(float) + 6 * alignof(float);
}

Status CompositionalSampler::configure(const PlannerPack& pack, QuantizedMlp* denoiser, Arena& arena,
                                       uint32_t max_segments, uint32_t max_candidates, bool batch_segments) {
  configured_ = false;
  if (!pack.is_open() || denoiser == nullptr || !denoiser->configured()) return Status::kInvalidArgument;
  const PackMeta& m = pack.meta();
  if (max_segments == 0 || max_segments > kMaxSegments || max_candidates == 0 ||
      denoiser->max_batch() < denoiser_batch(max_segments, max_candidates, batch_segments)) {
    return Status::kInvalidArgument;
  }
  // PlannerPack::open checked the pack against layout_for(state_dim); the network handed in
  // must be that pack's denoiser (or one of the same shape).
  const L::Layout layout = L::layout_for(m.state_dim);
  if (denoiser->input_dim() != layout.input_dim || denoiser->output_dim() != layout.output_dim ||
      pack.time_embedding().size() != size_t{m.diffusion_steps_t} * m.time_embed_dim) {
    return Status::kInvalidArgument;
  }
  pack_ = &pack;
  denoiser_ = denoiser;
  max_segments_ = max_segments;
  max_candidates_ = max_candidates;
  batch_segments_ = batch_segments;
  dim_ = m.state_dim;
  knots_ = m.segment_knots;
  overlap_knots_ = m.overlap_knots;
  stride_knots_ = m.segment_knots - m.overlap_knots;
  knot_env_steps_ = m.knot_stride_env_steps;
  layout_ = layout;
  input_dim_ = layout.input_dim;
  embed_dim_ = m.time_embed_dim;
  rows_per_candidate_ = pack.sampler().guidance_folded ? 1 : 2;

  const size_t per_plan = size_t{max_candidates} * max_segments * knots_ * dim_;
  Span<float> x, x0, x_before, rows_in, rows_out, blend;
  XD_RETURN_IF_ERROR(arena.persistent_array(per_plan, &x));
  XD_RETURN_IF_ERROR(arena.persistent_array(per_plan, &x0));
  XD_RETURN_IF_ERROR(arena.persistent_array(size_t{max_candidates} * knots_ * dim_, &x_before));
  const size_t rows = denoiser_batch(max_segments, max_candidates, batch_segments);
  XD_RETURN_IF_ERROR(arena.persistent_array(rows * input_dim_, &rows_in));
  XD_RETURN_IF_ERROR(arena.persistent_array(rows * knots_ * dim_, &rows_out));
  XD_RETURN_IF_ERROR(arena.persistent_array(overlap_knots_, &blend));
  x_ = x.data();
  x0_ = x0.data();
  x_before_ = x_before.data();
  rows_in_ = rows_in.data();
  rows_out_ = rows_out.data();
  blend_ = blend.data();
  // CompDiffuser's overlap blend (beta = 2): w(i) = (e^{-2i/(O-1)} - e^{-2}) / (1 - e^{-2}).
  const double e2 = det_exp(-2.0);
  for (uint32_t i = 0; i < overlap_knots_; ++i) {
    const double u = overlap_knots_ > 1 ? static_cast<double>(i) / (overlap_knots_ - 1) : 0.0;
    blend_[i] = static_cast<float>((det_exp(-2.0 * u) - e2) / (1.0 - e2));
  }
  configured_ = true;
  return Status::kOk;
}

float* CompositionalSampler::segment(uint32_t candidate, uint32_t k) const {
  return x_ + (size_t{candidate} * max_segments_ + k) * knots_ * dim_;
}
float* CompositionalSampler::estimate(uint32_t candidate, uint32_t k) const {
  return x0_ + (size_t{candidate} * max_segments_ + k) * knots_ * dim_;
}

// rows_per_candidate_ rows per candidate from `rows`: conditional (row 2c) and unconditional
// (row 2c + 1), or with folded guidance the conditional row alone (row c).
void CompositionalSampler::build_rows(float* rows, uint32_t k, uint32_t K, uint32_t t, float level_prev,
                                      float level_next, const float* start, const float* goal,
                                      uint32_t candidates, bool prev_updated) {
  const bool has_prev = k > 0, has_next = k + 1 < K;
  const bool start_inpaint = k == 0, goal_inpaint = k + 1 == K;
  const float* temb = pack_->time_embedding().data() + size_t{t} * embed_dim_;
  for (uint32_t c = 0; c < candidates; ++c) {
    float* cond = rows + size_t{rows_per_candidate_ * c} * input_dim_;
    memset(cond, 0, sizeof(float) * input_dim_);
    memcpy(cond + layout_.segment_offset, segment(c, k), sizeof(float) * knots_ * dim_);
    if (start_inpaint) memcpy(cond + layout_.segment_offset, start, sizeof(float) * dim_);
    if (goal_inpaint) memcpy(cond + layout_.segment_offset + (knots_ - 1) * dim_, goal, sizeof(float) * dim_);
    cond[layout_.flag_start_inpaint] = start_inpaint ? 1.0f : 0.0f;
    cond[layout_.flag_goal_inpaint] = goal_inpaint ? 1.0f : 0.0f;
    memcpy(cond + layout_.time_embed_offset, temb, sizeof(float) * embed_dim_);
    if (rows_per_candidate_ == 2) {
      float* uncond = cond + input_dim_;
      memcpy(uncond, cond, sizeof(float) * input_dim_);  // no chunks, no has_* flags, no levels
    }
    if (has_prev) {
      const float* prev = prev_updated ? segment(c, k - 1) : x_before_ + size_t{c} * knots_ * dim_;
      memcpy(cond + layout_.prev_chunk_offset, prev + stride_knots_ * dim_,
             sizeof(float) * overlap_knots_ * dim_);
      cond[layout_.flag_has_prev] = 1.0f;
      cond[layout_.noise_level_prev] = level_prev;
    }
    if (has_next) {
      memcpy(cond + layout_.next_chunk_offset, segment(c, k + 1), sizeof(float) * overlap_knots_ * dim_);
      cond[layout_.flag_has_next] = 1.0f;
      cond[layout_.noise_level_next] = level_next;
    }
  }
}

void CompositionalSampler::apply_guidance(uint32_t k, float* x0, Span<const Waypoint> waypoints, float eta,
                                          float radius) const {
  // dE/dx_t = 2 sum_m lambda_m(t) (x_t - w_m). The step is normalised by 2 max(1, sum lambda):
  // eta = 1 moves a knot onto the lambda-weighted mean of the waypoints around its time, any
  // eta in (0, 1] moves it part of the way and can never overshoot.
  //
  // Only waypoints within the radius of this segment's knot times have lambda > 0. When the
  // waypoints are in time order (make_waypoints writes them so), the loop visits just that
  // window, widened by half a radius so that float rounding cannot drop one with lambda > 0:
  // the skipped ones would have been skipped by `lambda <= 0` anyway, so the bits are the same.
  size_t begin = 0, end = waypoints.size();
  bool sorted = true;
  for (size_t m = 1; m < waypoints.size() && sorted; ++m) {
    sorted = waypoints[m - 1].time_env_steps <= waypoints[m].time_env_steps;
  }
  if (sorted) {
    const float t_first = static_cast<float>(k * stride_knots_ * knot_env_steps_);
    const float t_last = static_cast<float>((k * stride_knots_ + knots_ - 1) * knot_env_steps_);
    while (begin < end && waypoints[begin].time_env_steps < t_first - 1.5f * radius) ++begin;
    while (end > begin && waypoints[end - 1].time_env_steps > t_last + 1.5f * radius) --end;
  }
  for (uint32_t j = 0; j < knots_; ++j) {
    const float t_env = static_cast<float>((k * stride_knots_ + j) * knot_env_steps_);
    float grad[kMaxWaypointStateDim] = {};
    float lambda_sum = 0.0f;
    for (size_t m = begin; m < end; ++m) {
      const float gap = t_env - waypoints[m].time_env_steps;
      const float lambda = 1.0f - (gap < 0 ? -gap : gap) / radius;
      if (lambda <= 0.0f) continue;
      lambda_sum += lambda;
      for (uint32_t d = 0; d < dim_; ++d)
        grad[d] += 2.0f * lambda * (x0[j * dim_ + d] - waypoints[m].state[d]);
    }
    if (lambda_sum <= 0.0f) continue;
    const float step = eta / (2.0f * (lambda_sum > 1.0f ? lambda_sum : 1.0f));
    for (uint32_t d = 0; d < dim_; ++d) x0[j * dim_ + d] = clip1(x0[j * dim_ + d] - step * grad[d]);
  }
}

float CompositionalSampler::overlap_mse(uint32_t candidate, uint32_t K) const {
  double sum = 0.0;
  for (uint32_t k = 0; k + 1 < K; ++k) {
    const float* a = estimate(candidate, k) + stride_knots_ * dim_;
    const float* b = estimate(candidate, k + 1);
    double pair = 0.0;
    for (uint32_t i = 0; i < overlap_knots_ * dim_; ++i) pair += double{a[i] - b[i]} * (a[i] - b[i]);
    sum += pair / (overlap_knots_ * dim_);
  }
  return static_cast<float>(sum);
}

void CompositionalSampler::merge(uint32_t candidate, uint32_t K, Span<float> out) const {
  for (uint32_t k = 0; k < K; ++k) {
    const float* seg = estimate(candidate, k);
    const uint32_t base = k * stride_knots_;
    for (uint32_t j = 0; j < knots_; ++j) {
      float* o = out.data() + size_t{base + j} * dim_;
      if (k > 0 && j < overlap_knots_) {
        // Already written by segment k-1: blend, earlier segment weighted by blend_[j].
        const float w = blend_[j];
        for (uint32_t d = 0; d < dim_; ++d) o[d] = w * o[d] + (1.0f - w) * seg[j * dim_ + d];
      } else {
        for (uint32_t d = 0; d < dim_; ++d) o[d] = seg[j * dim_ + d];
      }
    }
  }
}

void CompositionalSampler::update_segment(uint32_t c, uint32_t k, uint32_t K, const float* cond,
                                          const float* start, const float* goal,
                                          Span<const Waypoint> waypoints, const SamplerParams& p,
                                          const double* coefficients) {
  const double sqrt_abar_t = coefficients[0], sqrt_one_minus_t = coefficients[1];
  const double sqrt_abar_prev = coefficients[2], sqrt_one_minus_prev = coefficients[3];
  const uint32_t row_floats = knots_ * dim_;
  float* x0 = estimate(c, k);
  if (rows_per_candidate_ == 2) {
    const float* uncond = cond + row_floats;
    for (uint32_t i = 0; i < row_floats; ++i) x0[i] = clip1(uncond[i] + p.cfg_weight * (cond[i] - uncond[i]));
  } else {
    for (uint32_t i = 0; i < row_floats; ++i) x0[i] = clip1(cond[i]);  // the mix is the network's output
  }
  if (p.guidance_scale > 0.0f)
    apply_guidance(k, x0, waypoints, p.guidance_scale, p.guidance_radius_env_steps);
  if (k == 0) memcpy(x0, start, sizeof(float) * dim_);
  if (k + 1 == K) memcpy(x0 + (knots_ - 1) * dim_, goal, sizeof(float) * dim_);
  // DDIM (eta = 0): x_prev = sqrt(abar_prev) x0 + sqrt(1 - abar_prev) eps(x_t, x0).
  float* x = segment(c, k);
  for (uint32_t i = 0; i < row_floats; ++i) {
    const double eps = sqrt_one_minus_t > 0 ? (x[i] - sqrt_abar_t * x0[i]) / sqrt_one_minus_t : 0.0;
    x[i] = static_cast<float>(sqrt_abar_prev * x0[i] + sqrt_one_minus_prev * eps);
  }
}

Status CompositionalSampler::sample(const float* start, const float* goal, Span<const Waypoint> waypoints,
                                    const SamplerParams& p, Precision precision, const Budget& budget,
                                    Span<float> out_knots, SampleStats* stats) {
  if (!configured_) return Status::kNotConfigured;
  if (start == nullptr || goal == nullptr || stats == nullptr) return Status::kInvalidArgument;
  const PackMeta& m = pack_->meta();
  const uint32_t K = p.segments, N = p.candidates, T = m.diffusion_steps_t;
  if (K == 0 || K > max_segments_ || N == 0 || N > max_candidates_ || p.ddim_steps == 0 || p.ddim_steps > T ||
      !is_finite(p.cfg_weight) || !is_finite(p.guidance_scale) || p.guidance_scale < 0.0f ||
      !(p.guidance_radius_env_steps > 0.0f) || out_knots.size() < size_t{plan_knots(m, K)} * dim_ ||
      (p.batch_segments && (!batch_segments_ || p.prev_chunk_updated))) {
    return Status::kInvalidArgument;
  }
  // A distilled student runs the schedule it was trained for and nothing else.
  const PackSampler& schedule = pack_->sampler();
  if (schedule.fixed_schedule() && p.ddim_steps != schedule.step_count) return Status::kInvalidArgument;
  for (uint32_t d = 0; d < dim_; ++d) {
    if (!is_finite(start[d]) || !is_finite(goal[d])) return Status::kInvalidArgument;
  }
  *stats = SampleStats{};
  const Span<const float> abar = pack_->alphas_cumprod();
  const uint32_t row_floats = knots_ * dim_;

  // x_T ~ N(0, I), one stream for all candidates so that candidate c does not depend on N.
  Pcg32 rng(p.seed, 0x5eed);
  Gaussian gauss;
  for (uint32_t c = 0; c < N; ++c) {
    for (uint32_t k = 0; k < K; ++k) {
      float* s = segment(c, k);
      for (uint32_t i = 0; i < row_floats; ++i) s[i] = gauss.next_f(rng);
    }
  }

  BudgetMeter meter(budget);
  const uint32_t ratio = T / p.ddim_steps;
  for (uint32_t step = p.ddim_steps; step-- > 0;) {
    if (stats->ddim_steps_done > 0) {
      const Status stop = meter.poll();
      if (stop == Status::kDeadlineExceeded || stop == Status::kCancelled) break;
    }
    // Uniform: t = step x ratio. Fixed: the pack's timesteps, visited in order.
    const uint32_t at = p.ddim_steps - 1 - step;
    const uint32_t t = schedule.fixed_schedule() ? schedule.timesteps[at] : step * ratio;
    const uint32_t t_prev =
        step == 0 ? 0 : (schedule.fixed_schedule() ? schedule.timesteps[at + 1] : (step - 1) * ratio);
    const double abar_t = abar[t];
    const double abar_prev = step == 0 ? 1.0 : abar[t_prev];
    const float level_t = static_cast<float>(det_sqrt(abar_t));
    const float level_prev = static_cast<float>(det_sqrt(abar_prev));
    const double sqrt_abar_t = det_sqrt(abar_t), sqrt_one_minus_t = det_sqrt(1.0 - abar_t);
    const double sqrt_abar_prev = det_sqrt(abar_prev), sqrt_one_minus_prev = det_sqrt(1.0 - abar_prev);

    const double coefficients[4] = {sqrt_abar_t, sqrt_one_minus_t, sqrt_abar_prev, sqrt_one_minus_prev};
    if (p.batch_segments) {
      // Every segment from this step's x_t, both chunks at level t (what the default order
      // feeds too, see SamplerParams): one call for all K segments.
      const size_t rows_per_segment = size_t{rows_per_candidate_} * N;
      for (uint32_t k = 0; k < K; ++k) {
        build_rows(rows_in_ + k * rows_per_segment * input_dim_, k, K, t, level_t, level_t, start, goal, N,
                   true);
      }
      XD_RETURN_IF_ERROR(
          denoiser_->run(rows_in_, rows_out_, static_cast<uint32_t>(K * rows_per_segment), precision));
      ++stats->network_calls;
      for (uint32_t k = 0; k < K; ++k) {
        for (uint32_t c = 0; c < N; ++c) {
          const float* cond = rows_out_ + (k * rows_per_segment + rows_per_candidate_ * c) * row_floats;
          update_segment(c, k, K, cond, start, goal, waypoints, p, coefficients);
        }
      }
    } else {
      for (uint32_t k = 0; k < K; ++k) {
        // Segment by segment: k-1 was just updated to t_prev, k+1 is still at t. By default k-1's
        // chunk is its x_t from before that update (the level it was trained on).
        build_rows(rows_in_, k, K, t, p.prev_chunk_updated ? level_prev : level_t, level_t, start, goal, N,
                   p.prev_chunk_updated);
        XD_RETURN_IF_ERROR(denoiser_->run(rows_in_, rows_out_, rows_per_candidate_ * N, precision));
        ++stats->network_calls;
        for (uint32_t c = 0; c < N; ++c) {
          // Segment k+1 reads k's chunk from before this update.
          memcpy(x_before_ + size_t{c} * row_floats, segment(c, k), sizeof(float) * row_floats);
          update_segment(c, k, K, rows_out_ + size_t{rows_per_candidate_ * c} * row_floats, start, goal,
                         waypoints, p, coefficients);
        }
      }
    }
    ++stats->ddim_steps_done;
  }

  uint32_t best = 0;
  float best_mse = overlap_mse(0, K);
  for (uint32_t c = 1; c < N; ++c) {
    const float mse = overlap_mse(c, K);
    if (mse < best_mse) {
      best_mse = mse;
      best = c;
    }
  }
  stats->chosen_candidate = best;
  stats->overlap_mse = best_mse;
  merge(best, K, out_knots);
  return Status::kOk;
}

}  // namespace xd::planners
