// The LibTorch trainers (with data_parallel.cc the only code that includes torch). Both run on
// the CPU with torch::set_num_threads(1) (OpenBLAS uses the cores), write a checkpoint every
// `checkpoint_every` steps into out_dir, resume from it when asked, and print a progress line.
// The result is a FloatNet (plus LibTorch golden rows) that the exporter quantizes.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "data_parallel.h"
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
  bool stage_times = false;  // print wall and CPU time per step of each loop stage at the end
  uint32_t threads = 1;  // LibTorch intra-op threads
  // Learning-rate schedule: linear warm-up over warmup_steps, then cosine decay from
  // learning_rate to learning_rate * lr_final_ratio at `steps` (1 = constant, the old default).
  // The rate is a function of the step index, so a resumed run follows the same curve.
  uint32_t warmup_steps = 0;
  float lr_final_ratio = 1.0f;
  // Train in pieces: when non-zero (and below `steps`), stop after step stop_at_step with a
  // checkpoint; the schedule still runs to `steps`, so resumed pieces follow the one curve
  // (xdtool make-pack trains so, to watch its time budget between pieces). The result's
  // train_steps is the step reached.
  uint32_t stop_at_step = 0;
  // Data-parallel over several processes (data_parallel.h): `batch` is the global batch, each
  // rank computes its shard. Only rank 0 checkpoints; the caller writes outputs on rank 0 only.
  DataParallelOptions parallel;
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
//
// Quantization-aware fine-tuning (quant_aware.enabled): the loss is computed on the forward
// pass the exporter's int8 network approximates: weights fake-quantized symmetric per output
// channel (max |w| / 127, levels -127 .. 127), activations asymmetric per tensor
// (activation_quant) at the points QuantizedMlp requantizes: the input, every layer's output
// (after its ReLU) and every residual sum. Their ranges follow the exporter's rule (input and
// last layer min/max, hidden tensors [100 - p, p] percentiles, FloatNet::Trace) on the
// exporter's calibration rows (denoiser_calibration_rows), re-measured on the online weights
// every range_every steps; gradients pass straight through inside the ranges (zero outside).
// The loss is the masked x0 MSE of the fake-quantized forward (or, with `teacher`, its mean
// squared difference from the starting net's float output) plus `consistency` x the mean
// squared difference, over all outputs, between it and the forward with the weights
// fake-quantized only (the int8 parity check compares int8 with float on every output,
// inpainted knots too). At the end the EMA weights are snapped to their int8 grid
// (snap_weights_to_int8_grid), so the returned float net and its golden rows differ from the
// int8 export by the activation quantization alone; the ranges are measured on snapped weights
// too. The ranges are saved in the checkpoint, so a resumed run repeats an unbroken one. Every
// range_every steps (rank 0, unless quiet) a line reports the snapped EMA weights' int8 error
// (the export's quantization at p, run by QuantizedMlp) on the 16 golden rows and on 256 rows
// of another stream (the golden max over 16 rows is a noisy figure: watch the others too).
struct QuantAwareOptions {
  bool enabled = false;
  double activation_percentile = 99.999;  // the exporter's default; use the export's p
  uint32_t range_every = 500;
  float consistency = 0.0f;
  // The target of the fake-quantized forward: the starting net's (init, required) float output
  // on every output instead of the data's x0 on the free knots, so the int8 net learns to do
  // what the float net it starts from did (a resumed run needs the same init again).
  bool teacher = false;
};

struct DenoiserTrainOptions {
  TrainCommon common;
  uint32_t width = 256, blocks = 3;
  double ema = 0.995;
  const FloatNet* init = nullptr;  // when set and not resuming: start from these weights
  QuantAwareOptions quant_aware;
  // The loss weight of each state dimension (empty: all 1), e.g. the car's heading and speed
  // channels below its position (learn_data.h: weight_channels).
  std::vector<float> channel_weights;
};
std::string train_denoiser(const sim::Dataset& data, const DenoiserTrainOptions& options, FloatNet* denoiser);

// The fake-quantized forward of quantization-aware training on `net` (LibTorch, float): ranges
// from `calibration` (calibration_rows x input_dim) at percentile p, then rows x input_dim ->
// *output (rows x output_dim). For tests and reports; "" or the error.
std::string fake_quant_forward(const FloatNet& net, const std::vector<float>& calibration,
                               uint32_t calibration_rows, double percentile, const std::vector<float>& input,
                               uint32_t rows, std::vector<float>* output);

// Progressive distillation (Salimans & Ho 2022) of a pack's denoiser into a few-step student
// for the compositional sampler's own schedule, with the classifier-free guidance mix folded in
// (Meng et al. 2023): round r's student takes one DDIM step where its teacher (the pack's
// denoiser with the guidance pair in round 1, the previous round's student after) takes two.
// The teacher's steps run the sampler's update exactly (guidance mix, clip to [-1, 1], start and
// goal inpainted, DDIM eta = 0) on windows of the data noised to the student's level, with
// the neighbours' overlap chunks re-noised with the same noise at each level; the student's
// target is the x0 whose single DDIM step lands where the teacher's steps did. The student
// starts from the teacher's weights each round. Each round halves the step count (an odd
// count leaves one step of the pair unmerged), the last round stops at `target_steps`.
// Checkpoint <out_dir>/distill.ckpt every checkpoint_every steps and at every round's end
// (round, step, teacher, student, EMA, optimiser); resume continues it. common.stop_at_step
// counts over all rounds (round r's step s is r x common.steps + s): the run stops there with a
// checkpoint and returns finished = false. Data-parallel (common.parallel, data_parallel.h):
// every rank draws the global batch of common.batch windows, runs the teacher and the student on
// its shard only and the gradients are summed (the machinery of train_denoiser); only rank 0
// writes checkpoints, every rank resumes from the same file (refused when their rounds or steps
// differ) and returns the same student.
struct DistillOptions {
  TrainCommon common;                       // common.steps: training steps per round
  uint32_t target_steps = 4;                // the student's DDIM steps, 1 .. teacher_timesteps.size()
  std::vector<uint32_t> teacher_timesteps;  // the teacher's schedule, decreasing (pack's sampler)
  bool teacher_folded = false;              // the teacher already is a folded student (one row per step)
  float cfg_weight = 2.0f;                  // the guidance weight folded in (the pack's cfg_weight)
  double ema = 0.995;
  double p_neighbour = 0.6;  // per side: a neighbour's chunk, else the inpainted end
  uint32_t calibration_rows = 2048;
};
struct DistillResult {
  FloatNet student;                 // EMA weights, golden rows from the student's input rows
  std::vector<uint32_t> timesteps;  // its schedule, target_steps entries
  std::vector<float> calibration;   // calibration_rows x input_dim, rows the sampler feeds it
  std::vector<float> holdout;       // as many other such rows (the calibration search's)
  double seconds = 0.0;
  // false: stopped at common.stop_at_step before the last round's end, with a checkpoint at
  // round stopped_round (0-based), step stopped_step; the fields above are then empty.
  bool finished = true;
  uint32_t stopped_round = 0, stopped_step = 0;
};
// The schedule of each round, from the teacher's (rounds.front()) to the student's (back()).
std::vector<std::vector<uint32_t>> distill_schedules(const std::vector<uint32_t>& teacher,
                                                     uint32_t target_steps);
std::string distill_denoiser(const sim::Dataset& data, const FloatNet& teacher, const DistillOptions& options,
                             DistillResult* out);

}  // namespace xd::learn

namespace xd::sim {
class MazeLayout;
}

namespace xd::learn {

// Architecture probe (host research tool, not part of a pack): trains one denoiser architecture
// from scratch (the MLP also from given weights, `init`) for a wall-clock budget, on the
// batches, loss, optimiser and EMA of
// train_denoiser, and at fixed intervals measures what the maze map says about the EMA model's
// segments. The map is the evaluator's, never the learner's. Two architectures:
//   mlp: the shipped residual MLP (width, blocks);
//   tcn: a temporal convolution net over the 40 knots: input channels x_t, the previous and
//        next chunks placed at the knots they overlap, their masks and the inpaint masks
//        (3 D + 4); conv (kernel) to `channels`; `tcn_blocks` pre-activation residual blocks
//        [ReLU, conv dilated 2^b, + per-channel bias from (flags, noise levels, time
//        embedding), ReLU, conv]; ReLU, 1x1 conv to D. With groups > 0 the blocks are
//        Diffuser's instead: [conv, GroupNorm, Mish, + bias, conv, GroupNorm, Mish], + skip.
// The measurement per interval (one TSV row): elapsed seconds, steps, the loss on a fixed
// batch of 2048 rows, and `probe_pairs` single segments sampled with 20 DDIM steps from pairs
// of real states 156 env steps apart in one episode (start and goal inpainted, no chunks):
// the share of sampled segments whose knot polyline (checked every 0.1 m; the state's first two
// dimensions as the position: the point maze's point, the car's rear axle) enters a wall box,
// over all pairs and over the "corner" pairs whose straight line enters a wall, and the same
// share for the data's own segments (the metric's floor).
struct DenoiserProbeOptions {
  TrainCommon common;  // common.steps caps the steps
  std::string arch = "mlp";
  uint32_t width = 256, blocks = 3;
  uint32_t channels = 32, tcn_blocks = 4, kernel = 5;
  uint32_t groups = 0;  // tcn: 0 = ReLU blocks; else Diffuser's conv-GroupNorm(groups)-Mish blocks
  double ema = 0.995;
  double seconds = 900.0;
  double eval_every_s = 150.0;
  uint32_t probe_pairs = 256;
  const sim::MazeLayout* maze = nullptr;
  std::string out_tsv;
  const FloatNet* init = nullptr;  // mlp only: start from these weights (e.g. a pack's, dequantized)
  std::vector<float> channel_weights;  // as DenoiserTrainOptions'
};
std::string probe_denoiser(const sim::Dataset& data, const DenoiserProbeOptions& options);

}  // namespace xd::learn
