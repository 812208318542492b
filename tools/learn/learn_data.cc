#include "learn_data.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "xd/planners/denoiser_layout.h"

namespace xd::learn {

namespace dl = planners::denoiser;

Limits compute_limits(const sim::Dataset& data) {
  Limits lim;
  const uint32_t d = data.observation_dim;
  lim.min.assign(d, INFINITY);
  lim.max.assign(d, -INFINITY);
  for (size_t r = 0; r < data.rows(); ++r) {
    for (uint32_t k = 0; k < d; ++k) {
      lim.min[k] = std::min(lim.min[k], data.observation(r)[k]);
      lim.max[k] = std::max(lim.max[k], data.observation(r)[k]);
    }
  }
  for (uint32_t k = 0; k < d; ++k) {
    if (!(lim.max[k] > lim.min[k])) lim.max[k] = lim.min[k] + 1.0f;  // a constant dimension
  }
  return lim;
}

void normalize_row(const Limits& lim, const float* raw, float* out) {
  for (size_t k = 0; k < lim.min.size(); ++k) out[k] = 2.0f * (raw[k] - lim.min[k]) / (lim.max[k] - lim.min[k]) - 1.0f;
}

uint32_t train_episode_count(const sim::Dataset& data, double holdout_share) {
  const size_t e = data.episodes();
  const size_t held = static_cast<size_t>(std::floor(e * holdout_share));
  return static_cast<uint32_t>(std::max<size_t>(1, e - held));
}

void sample_tdr_batch(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used,
                      const TdrBatchOptions& options, uint32_t batch, Pcg32& rng, Gaussian&, TdrBatch* out) {
  const uint32_t d = data.observation_dim;
  const uint32_t rows_used = data.episode_end(episodes_used - 1);
  out->s.resize(static_cast<size_t>(batch) * d);
  out->s_n.resize(out->s.size());
  out->g.resize(out->s.size());
  out->reward.resize(batch);
  out->discount.resize(batch);
  const double log_gamma = std::log(options.gamma);
  const uint32_t n_max = std::max<uint32_t>(1, options.n_step_max);
  for (uint32_t b = 0; b < batch; ++b) {
    uint32_t ep, row, begin, end;
    do {
      ep = rng.bounded(episodes_used);
      begin = data.episode_begin(ep);
      end = data.episode_end(ep);
    } while (end - begin < 2);
    row = begin + rng.bounded(end - begin - 1);  // s_n = row + n stays inside the episode
    const uint32_t n = std::min(1 + rng.bounded(n_max), end - 1 - row);
    uint32_t goal;
    bool goal_ahead = false;
    if (rng.uniform() < options.p_traj) {
      const double u = rng.uniform();
      const double offset = std::ceil(std::log(1.0 - u) / log_gamma);  // geometric, >= 1
      goal = static_cast<uint32_t>(std::min<double>(row + std::max(1.0, offset), end - 1));
      goal_ahead = true;
    } else {
      goal = rng.bounded(rows_used);
      goal_ahead = goal >= row && goal < end;
    }
    // Steps until the goal when it is reached within the n steps (the target is then exact).
    const bool reached = goal_ahead && goal - row <= n;
    const uint32_t m = reached ? goal - row : n;
    normalize_row(lim, data.observation(row), &out->s[static_cast<size_t>(b) * d]);
    normalize_row(lim, data.observation(row + n), &out->s_n[static_cast<size_t>(b) * d]);
    normalize_row(lim, data.observation(goal), &out->g[static_cast<size_t>(b) * d]);
    const double gm = std::pow(options.gamma, static_cast<double>(m));
    out->reward[b] = static_cast<float>(-(1.0 - gm) / (1.0 - options.gamma));
    out->discount[b] = reached ? 0.0f : static_cast<float>(gm);
  }
}

void sample_window(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used, Pcg32& rng,
                   float* x0) {
  const uint32_t d = data.observation_dim;
  // A window of 160 env steps over [64 copies of the first state] + the episode.
  const uint32_t ep = rng.bounded(episodes_used);
  const uint32_t begin = data.episode_begin(ep), end = data.episode_end(ep);
  const uint32_t padded = dl::kPadFirstEnvSteps + (end - begin);
  const uint32_t span = dl::kSegmentEnvSteps;
  const uint32_t start = padded > span ? rng.bounded(padded - span + 1) : 0;
  for (uint32_t j = 0; j < dl::kSegmentKnots; ++j) {
    const uint32_t p = start + j * dl::kKnotStrideEnvSteps;
    uint32_t row = p < dl::kPadFirstEnvSteps ? begin : begin + (p - dl::kPadFirstEnvSteps);
    if (row >= end) row = end - 1;  // short episodes hold their last state
    normalize_row(lim, data.observation(row), &x0[j * d]);
  }
}

void sample_distill_windows(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used,
                            uint32_t batch, uint32_t student_steps, double p_neighbour, Pcg32& rng,
                            Gaussian& gauss, DistillWindows* out) {
  const dl::Layout L = dl::layout_for(data.observation_dim);
  out->x0.resize(static_cast<size_t>(batch) * L.segment_floats);
  out->noise.resize(out->x0.size());
  out->prev_noise.resize(static_cast<size_t>(batch) * L.chunk_floats);
  out->next_noise.resize(out->prev_noise.size());
  for (auto* v : {&out->has_prev, &out->has_next, &out->start_inpaint, &out->goal_inpaint}) v->resize(batch);
  out->step.resize(batch);
  for (uint32_t b = 0; b < batch; ++b) {
    sample_window(data, lim, episodes_used, rng, &out->x0[static_cast<size_t>(b) * L.segment_floats]);
    for (uint32_t k = 0; k < L.segment_floats; ++k)
      out->noise[size_t{b} * L.segment_floats + k] = gauss.next_f(rng);
    for (uint32_t k = 0; k < L.chunk_floats; ++k) {
      out->prev_noise[size_t{b} * L.chunk_floats + k] = gauss.next_f(rng);
      out->next_noise[size_t{b} * L.chunk_floats + k] = gauss.next_f(rng);
    }
    const bool prev = rng.uniform() < p_neighbour, next = rng.uniform() < p_neighbour;
    out->has_prev[b] = prev ? 1.0f : 0.0f;
    out->start_inpaint[b] = prev ? 0.0f : 1.0f;
    out->has_next[b] = next ? 1.0f : 0.0f;
    out->goal_inpaint[b] = next ? 0.0f : 1.0f;
    out->step[b] = rng.bounded(student_steps);
  }
}

void weight_channels(const std::vector<float>& per_dim, uint32_t state_dim, DenoiserBatch* batch) {
  if (per_dim.empty()) return;
  for (size_t k = 0; k < batch->weight.size(); ++k) batch->weight[k] *= per_dim[k % state_dim];
}

sim::Dataset first_state_dims(const sim::Dataset& data, uint32_t dims) {
  sim::Dataset out = data;
  out.observation_dim = dims;
  out.observations.clear();
  out.observations.reserve(data.rows() * dims);
  for (size_t r = 0; r < data.rows(); ++r) {
    out.observations.insert(out.observations.end(), data.observation(r), data.observation(r) + dims);
  }
  return out;
}

void sample_denoiser_batch(const sim::Dataset& data, const Limits& lim, uint32_t episodes_used,
                           const std::vector<float>& ac, const std::vector<float>& emb, uint32_t batch, Pcg32& rng,
                           Gaussian& gauss, DenoiserBatch* out) {
  const uint32_t T = static_cast<uint32_t>(ac.size());
  const uint32_t d = data.observation_dim;
  const dl::Layout L = dl::layout_for(d);
  out->input.assign(static_cast<size_t>(batch) * L.input_dim, 0.0f);
  out->target.assign(static_cast<size_t>(batch) * L.output_dim, 0.0f);
  out->weight.assign(static_cast<size_t>(batch) * L.output_dim, 1.0f);
  std::vector<float>& x0 = out->scratch_x0;
  x0.resize(L.segment_floats);
  for (uint32_t b = 0; b < batch; ++b) {
    float* in = &out->input[static_cast<size_t>(b) * L.input_dim];
    float* w = &out->weight[static_cast<size_t>(b) * L.output_dim];
    sample_window(data, lim, episodes_used, rng, x0.data());
    std::copy(x0.begin(), x0.end(), &out->target[static_cast<size_t>(b) * L.output_dim]);
    const uint32_t t = rng.bounded(T);
    const float sa = std::sqrt(ac[t]), sn = std::sqrt(1.0f - ac[t]);
    for (uint32_t k = 0; k < L.segment_floats; ++k)
      in[L.segment_offset + k] = sa * x0[k] + sn * gauss.next_f(rng);
    // Each side independently: none (0.2), overlap condition (0.4), inpainting (0.4).
    for (int side = 0; side < 2; ++side) {
      const double u = rng.uniform();
      if (u < 0.2) continue;
      const bool prev = side == 0;
      if (u < 0.6) {
        const uint32_t level = (rng.bounded(2) == 0 || t == 0) ? t : t - 1;
        const float ca = std::sqrt(ac[level]), cn = std::sqrt(1.0f - ac[level]);
        const uint32_t first_knot = prev ? 0 : dl::kSegmentKnots - dl::kOverlapKnots;
        float* chunk = in + (prev ? L.prev_chunk_offset : L.next_chunk_offset);
        for (uint32_t k = 0; k < L.chunk_floats; ++k) {
          chunk[k] = ca * x0[first_knot * d + k] + cn * gauss.next_f(rng);
        }
        in[prev ? L.flag_has_prev : L.flag_has_next] = 1.0f;
        in[prev ? L.noise_level_prev : L.noise_level_next] = ca;
      } else {
        const uint32_t knot = prev ? 0 : dl::kSegmentKnots - 1;
        for (uint32_t k = 0; k < d; ++k) {
          in[L.segment_offset + knot * d + k] = x0[knot * d + k];
          w[knot * d + k] = 0.0f;
        }
        in[prev ? L.flag_start_inpaint : L.flag_goal_inpaint] = 1.0f;
      }
    }
    std::copy(&emb[static_cast<size_t>(t) * dl::kTimeEmbedDim],
              &emb[static_cast<size_t>(t + 1) * dl::kTimeEmbedDim], in + L.time_embed_offset);
  }
}

namespace {

// Corridor polyline: (0,0) -> (0,4) -> (4,4) -> (4,0); arc length 12 m.
void corridor_point(float arc, float* x, float* y) {
  arc = std::clamp(arc, 0.0f, 12.0f);
  if (arc <= 4.0f) {
    *x = 0.0f, *y = arc;
  } else if (arc <= 8.0f) {
    *x = arc - 4.0f, *y = 4.0f;
  } else {
    *x = 4.0f, *y = 12.0f - arc;
  }
}

}  // namespace

sim::Dataset make_corridor_dataset(uint32_t episodes, uint32_t episode_rows, uint64_t seed) {
  sim::Dataset d;
  d.env = "synthetic-corridor";
  Pcg32 rng(seed, 7);
  Gaussian gauss;
  for (uint32_t e = 0; e < episodes; ++e) {
    float arc = static_cast<float>(rng.uniform(0.0, 12.0));
    float dir = rng.bounded(2) == 0 ? 1.0f : -1.0f;
    for (uint32_t r = 0; r < episode_rows; ++r) {
      float x, y;
      corridor_point(arc, &x, &y);
      const float lateral_x = 0.15f * gauss.next_f(rng), lateral_y = 0.15f * gauss.next_f(rng);
      d.observations.push_back(x + lateral_x);
      d.observations.push_back(y + lateral_y);
      const float step = 0.2f * (0.8f + 0.2f * gauss.next_f(rng));
      d.actions.push_back(dir);
      d.actions.push_back(0.0f);
      arc += dir * step;
      if (arc < 0.0f || arc > 12.0f) {
        dir = -dir;
        arc = std::clamp(arc, 0.0f, 12.0f);
      }
    }
    d.episode_ends.push_back(static_cast<uint32_t>(d.observations.size() / 2));
  }
  return d;
}

float corridor_arc_m(float x, float y) {
  float best = 0.0f, best_d = INFINITY;
  for (int i = 0; i <= 1200; ++i) {
    float px, py;
    corridor_point(i * 0.01f, &px, &py);
    const float dd = (px - x) * (px - x) + (py - y) * (py - y);
    if (dd < best_d) best_d = dd, best = i * 0.01f;
  }
  return best;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  auto ranks = [](const std::vector<double>& v) {
    std::vector<size_t> idx(v.size());
    std::iota(idx.begin(), idx.end(), 0u);
    std::sort(idx.begin(), idx.end(), [&](size_t i, size_t j) { return v[i] < v[j]; });
    std::vector<double> r(v.size());
    for (size_t i = 0; i < idx.size();) {
      size_t j = i;
      while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
      for (size_t k = i; k <= j; ++k) r[idx[k]] = 0.5 * (i + j);
      i = j + 1;
    }
    return r;
  };
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n, mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < ra.size(); ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

}  // namespace xd::learn
