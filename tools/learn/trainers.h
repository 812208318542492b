// The LibTorch trainers (the only code that includes torch; see trainers.cc). Both run on
// the CPU with torch::set_num_threads(1) (OpenBLAS uses the cores), write a checkpoint every
// `checkpoint_every` steps into out_dir, resume from it when asked, and print a progress line.
// The result is a FloatNet (plus LibTorch golden rows) that the exporter quantizes.
#pragma once
#include <cstdint>
#include <string>

#include "float_net.h"
#include "learn_data.h"
#include "xd/sim/dataset.h"

namespace xd::learn {

struct TrainCommon {
  uint32_t steps = 20000;
  uint32_t batch = 512;
  float learning_rate = 3e-4f;
  uint64_t seed = 1;
  std::string out_dir = ".";      // checkpoint: <out_dir>/<name>.ckpt
  bool resume = false;
  uint32_t checkpoint_every = 2000;
  uint32_t progress_every = 500;
  bool quiet = false;
  uint32_t threads = 1;  // LibTorch intra-op threads
  // Learning-rate schedule: linear warm-up over warmup_steps, then cosine decay from
  // learning_rate to learning_rate * lr_final_ratio at `steps` (1 = constant, the old default).
  // The rate is a function of the step index, so a resumed run follows the same curve.
  uint32_t warmup_steps = 0;
  float lr_final_ratio = 1.0f;
};

// HILP/GAS temporal distance: phi MLP state -> R^dim, V(s, g) = -||phi(s) - phi(g)||, two
// heads with Polyak target networks, IQL expectile loss, geometric goal sampling.
struct TdrTrainOptions {
  TrainCommon common;
  uint32_t width = 256, depth = 3, dim = 32;
  double gamma = 0.99;      // 0.995 for giant mazes (GAS)
  double expectile = 0.95;  // HILP default
  double polyak = 0.005;
  double holdout_share = 0.05;
  uint32_t n_step_max = 1;  // n-step targets, n uniform in [1, n_step_max] (learn_data.h)
};
std::string train_tdr(const sim::Dataset& data, const TdrTrainOptions& options, FloatNet* phi);

// Compositional segment denoiser: residual MLP over the layout of denoiser_layout.h, x0
// prediction, MSE with inpainted knots masked, cosine schedule, EMA weights exported.
struct DenoiserTrainOptions {
  TrainCommon common;
  uint32_t width = 256, blocks = 3;
  double ema = 0.995;
  const FloatNet* init = nullptr;  // when set and not resuming: start from these weights
};
std::string train_denoiser(const sim::Dataset& data, const DenoiserTrainOptions& options, FloatNet* denoiser);

}  // namespace xd::learn
