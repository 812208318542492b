// The LibTorch code of xdiffuser lives in this translation unit (~13 s and 1.3 GB to compile)
// and data_parallel.cc: the network module, both training loops, checkpoints and golden rows.
#include "trainers.h"

#include <torch/torch.h>

#include <memory>
#include <stdexcept>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <type_traits>

#include "data_parallel_group.h"
#include "pack_export.h"
#include "quantizer.h"
#include "schedule.h"
#include "xd/host/atomic_file.h"
#include "xd/sim/maze_layout.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/planners/pack_format.h"

namespace xd::learn {
namespace {

using planners::NetActivation;
using planners::NetSkip;
namespace dl = planners::denoiser;

// The activation quantization of quantization-aware training at the points QuantizedMlp
// requantizes: [0] the input, [1 + 2 i] layer i's output, [2 + 2 i] its residual sum (unused
// where the layer adds no skip).
struct QuantPoints {
  std::vector<ActivationQuant> points;
  bool empty() const { return points.empty(); }
  // As a [points x 2] double tensor (scale, zero point) for the checkpoint, and back.
  torch::Tensor to_tensor() const {
    torch::Tensor t = torch::zeros({static_cast<int64_t>(points.size()), 2}, torch::kDouble);
    for (size_t k = 0; k < points.size(); ++k) {
      t[static_cast<int64_t>(k)][0] = static_cast<double>(points[k].scale);
      t[static_cast<int64_t>(k)][1] = static_cast<double>(points[k].zero_point);
    }
    return t;
  }
  void from_tensor(const torch::Tensor& t) {
    const torch::Tensor c = t.to(torch::kDouble).contiguous();
    points.assign(static_cast<size_t>(c.size(0)), ActivationQuant());
    const double* v = c.data_ptr<double>();
    for (size_t k = 0; k < points.size(); ++k) {
      points[k].scale = static_cast<float>(v[2 * k]);
      points[k].zero_point = static_cast<int32_t>(v[2 * k + 1]);
    }
  }
};

// The exporter's ranges (quantizer.h: calibration rule of FloatNet::Trace at percentile p) for
// the weights in `net` on the calibration rows.
QuantPoints measure_quant_points(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                                 double percentile) {
  const FloatNet::Trace trace = calibration_trace(net, calibration, rows, percentile);
  QuantPoints q;
  q.points.push_back(activation_quant(trace.input));
  for (size_t li = 0; li < net.layers.size(); ++li) {
    q.points.push_back(activation_quant(trace.out[li]));
    q.points.push_back(net.layers[li].skip == NetSkip::kAdd ? activation_quant(trace.sum[li])
                                                            : ActivationQuant());
  }
  return q;
}

// A torch module with the exact shape of a FloatNet (so weights map one to one).
struct NetImpl : torch::nn::Module {
  explicit NetImpl(const FloatNet& shape) {
    for (size_t i = 0; i < shape.layers.size(); ++i) {
      const FloatLayer& L = shape.layers[i];
      linears.push_back(register_module("fc" + std::to_string(i), torch::nn::Linear(L.in, L.out)));
      relu.push_back(L.activation == NetActivation::kRelu);
      skip.push_back(L.skip);
    }
  }
  torch::Tensor forward(torch::Tensor x) {
    torch::Tensor saved;
    for (size_t i = 0; i < linears.size(); ++i) {
      if (skip[i] == NetSkip::kSave) saved = x;
      x = linears[i]->forward(x);
      if (relu[i]) x = torch::relu(x);
      if (skip[i] == NetSkip::kAdd) x = x + saved;
    }
    return x;
  }
  // The fake-quantized forward (trainers.h: QuantAwareOptions): what the exported int8
  // network computes, up to the int32 bias rounding and the requantization's fixed point.
  // activations = false: the weights fake-quantized only (the float net the export's golden
  // rows come from once the weights are snapped to their grid).
  torch::Tensor forward_quantized(torch::Tensor x, const QuantPoints& q, bool activations = true) {
    auto fake = [&](const torch::Tensor& t, size_t k) {
      if (!activations) return t;
      return torch::fake_quantize_per_tensor_affine(t, q.points[k].scale, q.points[k].zero_point, -128, 127);
    };
    x = fake(x, 0);
    torch::Tensor saved;
    for (size_t i = 0; i < linears.size(); ++i) {
      if (skip[i] == NetSkip::kSave) saved = x;
      const torch::Tensor& w = linears[i]->weight;
      // The exporter's weight scale: max |w| / 127 per output channel, floored at 1e-7.
      const torch::Tensor scale = (w.detach().abs().amax(1) / 127.0f).clamp_min(1e-7f);
      const torch::Tensor zero = torch::zeros({w.size(0)}, torch::kInt);
      const torch::Tensor wq = torch::fake_quantize_per_channel_affine(w, scale, zero, 0, -127, 127);
      x = torch::nn::functional::linear(x, wq, linears[i]->bias);
      if (relu[i]) x = torch::relu(x);
      x = fake(x, 1 + 2 * i);
      if (skip[i] == NetSkip::kAdd) x = fake(x + saved, 2 + 2 * i);
    }
    return x;
  }
  // Throws when the weights do not have the shape of `net` (e.g. a checkpoint of another size).
  void check_shape(const FloatNet& net) {
    for (size_t i = 0; i < linears.size(); ++i) {
      const FloatLayer& L = net.layers[i];
      if (linears[i]->weight.size(0) != L.out || linears[i]->weight.size(1) != L.in ||
          linears[i]->bias.numel() != L.out) {
        throw std::runtime_error("checkpoint layer " + std::to_string(i) + " has another shape than the options ask");
      }
    }
  }
  void copy_from(const FloatNet& net) {
    torch::NoGradGuard ng;
    check_shape(net);
    for (size_t i = 0; i < linears.size(); ++i) {
      const FloatLayer& L = net.layers[i];
      linears[i]->weight.copy_(torch::from_blob(const_cast<float*>(L.weights.data()), {L.out, L.in}));
      linears[i]->bias.copy_(torch::from_blob(const_cast<float*>(L.bias.data()), {L.out}));
    }
  }
  void copy_to(FloatNet* net) {
    torch::NoGradGuard ng;
    check_shape(*net);
    for (size_t i = 0; i < linears.size(); ++i) {
      const torch::Tensor w = linears[i]->weight.contiguous();
      const torch::Tensor b = linears[i]->bias.contiguous();
      FloatLayer& L = net->layers[i];
      std::copy(w.data_ptr<float>(), w.data_ptr<float>() + w.numel(), L.weights.begin());
      std::copy(b.data_ptr<float>(), b.data_ptr<float>() + b.numel(), L.bias.begin());
    }
  }
  std::vector<torch::nn::Linear> linears;
  std::vector<bool> relu;
  std::vector<NetSkip> skip;
};
TORCH_MODULE(Net);

// target <- (1 - tau) target + tau online, parameter by parameter (any module holder: Net, Tcn).
template <typename Model>
void polyak(Model& target, Model& online, double tau) {
  torch::NoGradGuard ng;
  auto tp = target->parameters();
  auto op = online->parameters();
  for (size_t i = 0; i < tp.size(); ++i) tp[i].mul_(1.0 - tau).add_(op[i], tau);
}

void hard_copy(Net& target, Net& online) { polyak(target, online, 1.0); }

double scheduled_lr(const TrainCommon& c, uint32_t step) {
  const double warm = c.warmup_steps > 0 ? std::min(1.0, (step + 1.0) / c.warmup_steps) : 1.0;
  const double progress = c.steps > 0 ? std::min(1.0, static_cast<double>(step) / c.steps) : 1.0;
  const double ratio = c.lr_final_ratio;
  return c.learning_rate * warm * (ratio + (1.0 - ratio) * 0.5 * (1.0 + std::cos(M_PI * progress)));
}

// The step a training call stops after: `steps`, or stop_at_step when it comes first.
uint32_t training_end(const TrainCommon& c) {
  return c.stop_at_step != 0 && c.stop_at_step < c.steps ? c.stop_at_step : c.steps;
}

void set_lr(torch::optim::Adam& adam, double lr) {
  for (auto& group : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
}

torch::Tensor rows_tensor(const std::vector<float>& v, uint32_t rows) {
  const int64_t cols = static_cast<int64_t>(v.size() / rows);
  return torch::from_blob(const_cast<float*>(v.data()), {static_cast<int64_t>(rows), cols}).clone();
}

// Golden rows: the LibTorch float outputs for the first `rows` of a batch.
void set_golden(Net& net, const std::vector<float>& input, uint32_t rows, FloatNet* out) {
  torch::NoGradGuard ng;
  const uint32_t in_dim = out->input_dim();
  out->golden_batch = rows;
  out->golden_input.assign(input.begin(), input.begin() + static_cast<size_t>(rows) * in_dim);
  const torch::Tensor y = net->forward(rows_tensor(out->golden_input, rows)).contiguous();
  out->golden_output.assign(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
}

// Multiply-accumulates of one forward pass of one row.
double macs_per_row(const FloatNet& shape) {
  double macs = 0;
  for (const FloatLayer& L : shape.layers) macs += static_cast<double>(L.in) * L.out;
  return macs;
}

// The progress line: loss, steps/s and the achieved GFLOP/s (2 FLOPs per multiply-accumulate,
// a backward pass counted as twice its forward), so the trainers' use of the CPU is visible.
class Progress {
 public:
  Progress(const char* name, const TrainCommon& c, uint32_t first, double flops_per_step)
      : name_(name), c_(c), first_(first), flops_per_step_(flops_per_step) {
    start_ = std::chrono::steady_clock::now();
  }
  void step(uint32_t step, float loss) {
    if (c_.quiet || (step + 1) % c_.progress_every != 0) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = (step + 1 - first_) / std::max(1e-9, s);
    std::printf("%s: step %u/%u loss %.5f %.1f steps/s %.1f GFLOP/s eta %.0f s\n", name_, step + 1, c_.steps, loss, rate,
                rate * flops_per_step_ * 1e-9, (c_.steps - step - 1) / std::max(1e-9, rate));
    std::fflush(stdout);
  }

 private:
  const char* name_;
  TrainCommon c_;
  uint32_t first_;
  double flops_per_step_;
  std::chrono::steady_clock::time_point start_;
};

// Per-stage times of the training loop (TrainCommon::stage_times): wall seconds and process CPU
// seconds (all threads: OpenBLAS's and Gloo's too) per stage, printed once at the end, so that
// the cost of batch assembly, compute, all-reduce and optimiser is visible on a loaded machine.
class StageTimes {
 public:
  enum Stage { kBatch, kCompute, kReduce, kOptimiser, kCount };
  explicit StageTimes(bool on) : on_(on) {}
  // Ends the running stage (if any) and starts `next` (kCount: none).
  void to(Stage next) {
    if (!on_) return;
    const double wall = wall_s(), cpu = cpu_s();
    if (current_ != kCount) {
      wall_[current_] += wall - wall0_;
      cpu_[current_] += cpu - cpu0_;
    }
    current_ = next;
    wall0_ = wall;
    cpu0_ = cpu;
  }
  void print(const char* name, uint32_t steps) const {
    if (!on_ || steps == 0) return;
    static const char* const kNames[kCount] = {"batch", "compute", "reduce", "optimiser"};
    std::printf("%s: stage times per step (wall ms / process CPU ms):", name);
    for (int i = 0; i < kCount; ++i)
      std::printf(" %s %.3f/%.3f", kNames[i], 1e3 * wall_[i] / steps, 1e3 * cpu_[i] / steps);
    std::printf("\n");
    std::fflush(stdout);
  }

 private:
  static double wall_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  static double cpu_s() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  }
  bool on_;
  Stage current_ = kCount;
  double wall0_ = 0, cpu0_ = 0;
  double wall_[kCount] = {}, cpu_[kCount] = {};
};

struct Checkpoint {
  std::string path;
  // `tensors`: further named state (the quantization-aware ranges), absent by default.
  void save(uint32_t step, std::vector<std::pair<std::string, Net*>> nets, torch::optim::Optimizer& opt,
            const std::vector<std::pair<std::string, torch::Tensor>>& tensors = {}) {
    torch::serialize::OutputArchive ar;
    ar.write("step", torch::tensor(static_cast<int64_t>(step)));
    for (const auto& [name, t] : tensors) ar.write(name, t);
    for (auto& [name, net] : nets) {
      torch::serialize::OutputArchive m;
      (*net)->save(m);
      ar.write(name, m);
    }
    torch::serialize::OutputArchive o;
    opt.save(o);
    ar.write("optimizer", o);
    const std::string tmp = path + ".tmp";
    ar.save_to(tmp);
    std::filesystem::rename(tmp, path);
  }
  // Returns the step to continue from (0 when there is no checkpoint).
  // A named tensor of `tensors` missing from the file is left undefined.
  uint32_t load(const FloatNet& shape, std::vector<std::pair<std::string, Net*>> nets,
                torch::optim::Optimizer& opt,
                const std::vector<std::pair<std::string, torch::Tensor*>>& tensors = {}) {
    if (!std::filesystem::exists(path)) return 0;
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    torch::Tensor step;
    ar.read("step", step);
    for (const auto& [name, t] : tensors) {
      if (!ar.try_read(name, *t)) *t = torch::Tensor();
    }
    for (auto& [name, net] : nets) {
      torch::serialize::InputArchive m;
      ar.read(name, m);
      (*net)->load(m);
      (*net)->check_shape(shape);
    }
    torch::serialize::InputArchive o;
    ar.read("optimizer", o);
    opt.load(o);
    return static_cast<uint32_t>(step.item<int64_t>());
  }
};

// The data-parallel gradient of one step (data_parallel.h), shared by every trainer: zeroes the
// gradients (in the group's flat bucket once it exists, else the optimiser's), runs the backward
// pass of `loss`, this rank's part of the global loss, and sums the gradients of `params` and
// the loss over the ranks. Returns the global loss. Without a group, or with one process, it is
// the plain backward pass. A failed all-reduce (a peer died, timeout) throws its message.
float backward_and_sum(const torch::Tensor& loss, torch::optim::Optimizer& optimiser, GradientGroup* group,
                       const std::vector<torch::Tensor>& params, StageTimes& times) {
  if (group == nullptr || !group->zero_gradients()) optimiser.zero_grad();
  loss.backward();
  float value = loss.item<float>();
  times.to(StageTimes::kReduce);
  if (group != nullptr) {
    const std::string error = group->sum_gradients(params, &value);
    if (!error.empty()) throw std::runtime_error(error);
  }
  return value;
}

// One optimiser step of the denoiser objective (x0 MSE, inpainted knots masked) on a fresh
// batch. train_denoiser and the architecture probe both call it, so they optimise the same thing.
// With a data-parallel group every rank draws the same global batch, computes its shard's part
// of the global loss (normalised by the whole batch's weight) and the ranks' gradients are
// summed before the step (data_parallel.h); a failed all-reduce throws.
template <typename Model>
float denoiser_step(Model& net, torch::optim::Adam& adam, const sim::Dataset& data, const Limits& lim,
                    uint32_t episodes, const std::vector<float>& ac, const std::vector<float>& emb,
                    const TrainCommon& c, uint32_t step, Pcg32& rng, Gaussian& gauss, DenoiserBatch* batch,
                    const std::vector<float>& channel_weights, GradientGroup* group = nullptr,
                    StageTimes* times = nullptr, const QuantPoints* quant = nullptr, float consistency = 0.0f,
                    Model* teacher = nullptr) {
  StageTimes off(false);
  StageTimes& st = times != nullptr ? *times : off;
  st.to(StageTimes::kBatch);
  sample_denoiser_batch(data, lim, episodes, ac, emb, c.batch, rng, gauss, batch);
  weight_channels(channel_weights, data.observation_dim, batch);
  const torch::Tensor x = rows_tensor(batch->input, c.batch);
  const torch::Tensor y = rows_tensor(batch->target, c.batch);
  const torch::Tensor w = rows_tensor(batch->weight, c.batch);
  st.to(StageTimes::kCompute);
  uint32_t first = 0, rows = c.batch;  // one process: the whole batch
  if (group != nullptr) group->options().shard(c.batch, &first, &rows);
  const torch::Tensor ws = w.narrow(0, first, rows);
  torch::Tensor part;
  if constexpr (std::is_same_v<Model, Net>) {
    if (quant != nullptr) {  // quantization-aware (trainers.h: QuantAwareOptions)
      const torch::Tensor xs = x.narrow(0, first, rows);
      const torch::Tensor fq = net->forward_quantized(xs, *quant);
      // Means over the global batch's outputs: this shard's part.
      const double outputs = static_cast<double>(c.batch) * static_cast<double>(fq.size(1));
      if (teacher != nullptr) {  // the starting net's float output on every output
        torch::Tensor target;
        {
          torch::NoGradGuard ng;
          target = (*teacher)->forward(xs);
        }
        part = (fq - target).pow(2).sum() / outputs;
      } else {
        part = (ws * (fq - y.narrow(0, first, rows)).pow(2)).sum() / w.sum();
      }
      if (consistency > 0.0f) {
        part = part + consistency * (fq - net->forward_quantized(xs, *quant, false)).pow(2).sum() / outputs;
      }
    }
  }
  if (!part.defined()) {
    part = (ws * (net->forward(x.narrow(0, first, rows)) - y.narrow(0, first, rows)).pow(2)).sum() / w.sum();
  }
  const float loss_value = backward_and_sum(part, adam, group, net->parameters(), st);
  st.to(StageTimes::kOptimiser);
  set_lr(adam, scheduled_lr(c, step));
  adam.step();
  return loss_value;
}

// Joins the data-parallel group of `c` (a no-op group for one process) and, for several ranks,
// checks that all continue from the same point (`start`, e.g. the step; `start_what` names it in
// the error) and gives them rank 0's parameters.
std::unique_ptr<GradientGroup> join_group(const TrainCommon& c, double start,
                                          const std::vector<torch::Tensor>& params,
                                          const char* start_what = "the step to start from") {
  std::string error = check_data_parallel(c.parallel, c.batch);
  std::unique_ptr<GradientGroup> group;
  if (error.empty() && c.parallel.enabled()) {
    // A rank runs no inter-op work; one inter-op thread keeps N ranks on N cores from
    // oversubscribing them should anything start the pool. Setting it fails once the pool
    // exists (a second training in this process): then it stays as it is.
    try {
      at::set_num_interop_threads(1);
    } catch (const std::exception&) {
    }
  }
  if (error.empty()) error = GradientGroup::open(c.parallel, &group);
  if (error.empty()) error = group->check_same_on_every_rank(start, start_what);
  if (error.empty()) error = group->broadcast_from_rank0(params);
  if (!error.empty()) throw std::runtime_error(error);
  return group;
}

std::vector<torch::Tensor> parameters_of(std::initializer_list<Net*> nets) {
  std::vector<torch::Tensor> all;
  for (Net* n : nets) {
    for (auto& p : (*n)->parameters()) all.push_back(p);
  }
  return all;
}

// The int8 report of quantization-aware training: the exporter's calibration rows, and the
// snapped EMA weights' int8 error (quantize_net at p, run by QuantizedMlp) against their float
// outputs on the 16 golden rows (the stream train_denoiser's golden rows come from) and
// on 256 rows of another stream.
struct QuantAwareMonitor {
  QuantAwareMonitor(const sim::Dataset& data, const Limits& lim, uint32_t episodes,
                    const std::vector<float>& ac, const std::vector<float>& emb, uint64_t seed,
                    double percentile)
      : percentile_(percentile) {
    calibration = denoiser_calibration_rows(data);
    calibration_rows =
        static_cast<uint32_t>(calibration.size() / dl::layout_for(data.observation_dim).input_dim);
    DenoiserBatch b;
    Pcg32 golden_rng(seed, 19);
    Gaussian golden_gauss;
    sample_denoiser_batch(data, lim, episodes, ac, emb, 16, golden_rng, golden_gauss, &b);
    golden_ = b.input;
    Pcg32 other_rng(seed, 23);
    Gaussian other_gauss;
    sample_denoiser_batch(data, lim, episodes, ac, emb, 256, other_rng, other_gauss, &b);
    other_ = b.input;
  }
  void report(uint32_t step, const FloatNet& weights) {
    QuantizeOptions qo;
    qo.activation_percentile = percentile_;
    std::vector<uint8_t> section;
    if (!quantize_net(weights, calibration, calibration_rows, qo, &section).empty()) return;
    float golden_max = 0.0f, other_max = 0.0f, other_p95 = 0.0f, scale = 1.0f;
    auto errors = [&](const std::vector<float>& rows_data, uint32_t rows, float* max_error, float* p95) {
      std::vector<float> expected(static_cast<size_t>(rows) * weights.output_dim());
      weights.forward(rows_data.data(), rows, expected.data());
      if (&rows_data == &golden_) {
        for (float v : expected) scale = std::max(scale, std::fabs(v));
      }
      std::vector<float> row_errors;
      if (!int8_row_errors(section, rows_data, rows, expected, &row_errors).empty()) return;
      *max_error = *std::max_element(row_errors.begin(), row_errors.end());
      if (p95 != nullptr) {
        const size_t q = (row_errors.size() - 1) * 95 / 100;
        std::nth_element(row_errors.begin(), row_errors.begin() + static_cast<std::ptrdiff_t>(q),
                         row_errors.end());
        *p95 = row_errors[q];
      }
    };
    errors(golden_, 16, &golden_max, nullptr);
    errors(other_, 256, &other_max, &other_p95);
    std::printf(
        "train-denoiser: quant-aware step %u: EMA int8 error at p %g: golden max %.4f (bound %.4f), "
        "256 other rows max %.4f p95 %.4f\n",
        step, percentile_, golden_max, 0.05f * scale, other_max, other_p95);
    std::fflush(stdout);
  }
  std::vector<float> calibration;
  uint32_t calibration_rows = 0;

 private:
  double percentile_;
  std::vector<float> golden_, other_;
};

}  // namespace

std::string fake_quant_forward(const FloatNet& net, const std::vector<float>& calibration,
                               uint32_t calibration_rows, double percentile, const std::vector<float>& input,
                               uint32_t rows, std::vector<float>* output) {
  try {
    const std::string problem = net.check();
    if (!problem.empty()) return "fake_quant_forward: " + problem;
    if (calibration_rows == 0 ||
        calibration.size() != static_cast<size_t>(calibration_rows) * net.input_dim() || rows == 0 ||
        input.size() != static_cast<size_t>(rows) * net.input_dim()) {
      return "fake_quant_forward: rows do not match the input dimension";
    }
    torch::NoGradGuard ng;
    Net module(net);
    module->copy_from(net);
    const QuantPoints q = measure_quant_points(net, calibration, calibration_rows, percentile);
    const torch::Tensor y = module->forward_quantized(rows_tensor(input, rows), q).contiguous();
    output->assign(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
    return "";
  } catch (const std::exception& e) {
    return std::string("fake_quant_forward: ") + e.what();
  }
}

std::string train_tdr(const sim::Dataset& data, const TdrTrainOptions& opt, FloatNet* phi_out) {
  try {
    torch::set_num_threads(static_cast<int>(opt.common.threads));
    torch::manual_seed(opt.common.seed);
    const uint32_t dim = data.observation_dim;
    const std::vector<uint32_t> hidden(opt.depth, opt.width);
    FloatNet shape = make_plain_mlp_shape(dim, hidden, opt.dim);
    Net n1(shape), n2(shape), t1(shape), t2(shape);
    hard_copy(t1, n1);
    hard_copy(t2, n2);
    std::vector<torch::Tensor> params = n1->parameters();
    for (auto& p : n2->parameters()) params.push_back(p);
    torch::optim::Adam adam(params, torch::optim::AdamOptions(opt.common.learning_rate));
    Checkpoint ck{opt.common.out_dir + "/tdr.ckpt"};
    uint32_t first = 0;
    if (opt.common.resume) first = ck.load(shape, {{"n1", &n1}, {"n2", &n2}, {"t1", &t1}, {"t2", &t2}}, adam);
    const std::unique_ptr<GradientGroup> group =
        join_group(opt.common, first, parameters_of({&n1, &n2, &t1, &t2}));
    const bool parallel = opt.common.parallel.enabled();
    const bool rank0 = opt.common.parallel.rank == 0;
    uint32_t shard_first = 0, shard_rows = opt.common.batch;
    opt.common.parallel.shard(opt.common.batch, &shard_first, &shard_rows);
    const Limits lim = compute_limits(data);
    const uint32_t train_eps = train_episode_count(data, opt.holdout_share);
    Pcg32 rng(opt.common.seed + 0x51ed * static_cast<uint64_t>(first), 11);
    Gaussian gauss;
    TdrBatchOptions bo;
    bo.gamma = opt.gamma;
    bo.n_step_max = opt.n_step_max;
    TdrBatch batch;
    // Per step: two target nets forward on 3B rows, two online nets forward + backward on 2B.
    const double tdr_flops = 2.0 * macs_per_row(shape) * opt.common.batch * (2 * 3 + 2 * 2 * 3);
    Progress progress("train-tdr", opt.common, first, tdr_flops);
    const float tau = static_cast<float>(opt.expectile);
    const int64_t B = shard_rows;  // this rank's rows of the global batch (all of it for one process)
    auto value = [](const torch::Tensor& a, const torch::Tensor& b) {
      return -torch::sqrt(torch::clamp_min((a - b).pow(2).sum(-1), 1e-6));
    };
    StageTimes times(opt.common.stage_times);
    const uint32_t last = training_end(opt.common);
    for (uint32_t step = first; step < last; ++step) {
      times.to(StageTimes::kBatch);
      sample_tdr_batch(data, lim, train_eps, bo, opt.common.batch, rng, gauss, &batch);
      const torch::Tensor s = rows_tensor(batch.s, opt.common.batch).narrow(0, shard_first, B);
      const torch::Tensor sn = rows_tensor(batch.s_n, opt.common.batch).narrow(0, shard_first, B);
      const torch::Tensor g = rows_tensor(batch.g, opt.common.batch).narrow(0, shard_first, B);
      const torch::Tensor reward = torch::from_blob(batch.reward.data() + shard_first, {B}).clone();
      const torch::Tensor discount = torch::from_blob(batch.discount.data() + shard_first, {B}).clone();
      times.to(StageTimes::kCompute);
      torch::Tensor q1, q2, adv;
      {
        // One stacked forward per target network: rows [s_n; s; g].
        torch::NoGradGuard ng;
        const torch::Tensor stacked = torch::cat({sn, s, g});
        const torch::Tensor z1 = t1->forward(stacked), z2 = t2->forward(stacked);
        const torch::Tensor g1 = z1.slice(0, 2 * B), g2 = z2.slice(0, 2 * B);
        const torch::Tensor nv1 = value(z1.slice(0, 0, B), g1), nv2 = value(z2.slice(0, 0, B), g2);
        const torch::Tensor v1 = value(z1.slice(0, B, 2 * B), g1), v2 = value(z2.slice(0, B, 2 * B), g2);
        q1 = reward + discount * nv1;
        q2 = reward + discount * nv2;
        adv = reward + discount * torch::min(nv1, nv2) - 0.5f * (v1 + v2);
      }
      const torch::Tensor w = torch::where(adv >= 0, torch::full_like(adv, tau), torch::full_like(adv, 1.0f - tau));
      const torch::Tensor sg = torch::cat({s, g});
      const torch::Tensor y1 = n1->forward(sg), y2 = n2->forward(sg);
      const torch::Tensor v1 = value(y1.slice(0, 0, B), y1.slice(0, B));
      const torch::Tensor v2 = value(y2.slice(0, 0, B), y2.slice(0, B));
      // Several ranks: each shard's part of the global mean (divided by the global batch).
      const torch::Tensor loss = parallel ? ((w * (q1 - v1).pow(2)).sum() + (w * (q2 - v2).pow(2)).sum()) /
                                                static_cast<double>(opt.common.batch)
                                          : (w * (q1 - v1).pow(2)).mean() + (w * (q2 - v2).pow(2)).mean();
      const float loss_value = backward_and_sum(loss, adam, group.get(), params, times);
      times.to(StageTimes::kOptimiser);
      set_lr(adam, scheduled_lr(opt.common, step));
      adam.step();
      polyak(t1, n1, opt.polyak);
      polyak(t2, n2, opt.polyak);
      progress.step(step, loss_value);
      if (rank0 && ((step + 1) % opt.common.checkpoint_every == 0 || step + 1 == last)) {
        ck.save(step + 1, {{"n1", &n1}, {"n2", &n2}, {"t1", &t1}, {"t2", &t2}}, adam);
      }
    }
    times.to(StageTimes::kCount);
    times.print("train-tdr", last - std::min(first, last));
    // phi = ensemble member 0 (GAS get_phi); golden rows from a fresh batch of states.
    n1->copy_to(&shape);
    shape.train_steps = std::max(first, last);
    // Golden rows from a stream of their own: the same rows whether the run was resumed or not.
    Pcg32 golden_rng(opt.common.seed, 17);
    Gaussian golden_gauss;
    sample_tdr_batch(data, lim, train_eps, bo, 16, golden_rng, golden_gauss, &batch);
    set_golden(n1, batch.s, 16, &shape);
    *phi_out = std::move(shape);
    return "";
  } catch (const std::exception& e) {
    return std::string("train-tdr: ") + e.what();
  }
}

std::string train_denoiser(const sim::Dataset& data, const DenoiserTrainOptions& opt, FloatNet* out) {
  try {
    torch::set_num_threads(static_cast<int>(opt.common.threads));
    torch::manual_seed(opt.common.seed);
    if (data.observation_dim < 1 || data.observation_dim > planners::kMaxStateDim) {
      return "train-denoiser: states must have 1.." + std::to_string(planners::kMaxStateDim) + " dimensions";
    }
    const dl::Layout layout = dl::layout_for(data.observation_dim);
    FloatNet shape = make_residual_mlp_shape(layout.input_dim, opt.width, opt.blocks, layout.output_dim);
    Net net(shape), ema(shape);
    hard_copy(ema, net);
    torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(opt.common.learning_rate));
    Checkpoint ck{opt.common.out_dir + "/denoiser.ckpt"};
    const QuantAwareOptions& qa = opt.quant_aware;
    torch::Tensor saved_points;  // the quantization-aware ranges of a resumed checkpoint
    std::vector<std::pair<std::string, torch::Tensor*>> ck_in;
    if (qa.enabled) ck_in.push_back({"quant_points", &saved_points});
    uint32_t first = 0;
    if (opt.common.resume) first = ck.load(shape, {{"net", &net}, {"ema", &ema}}, adam, ck_in);
    if (first == 0 && opt.init != nullptr) {  // warm start (fresh optimiser), e.g. from a pack
      if (opt.init->layers.size() != shape.layers.size() || opt.init->input_dim() != shape.input_dim() ||
          opt.init->output_dim() != shape.output_dim()) {
        return "train-denoiser: --init has another shape (layer count or state dimension)";
      }
      net->copy_from(*opt.init);
      hard_copy(ema, net);
    }
    const std::unique_ptr<GradientGroup> group = join_group(opt.common, first, parameters_of({&net, &ema}));
    const bool rank0 = opt.common.parallel.rank == 0;
    const Limits lim = compute_limits(data);
    const uint32_t eps = static_cast<uint32_t>(data.episodes());
    const std::vector<float> ac = cosine_alphas_cumprod(dl::kDiffusionSteps);
    const std::vector<float> emb = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
    Pcg32 rng(opt.common.seed + 0x7a3 * static_cast<uint64_t>(first), 13);
    Gaussian gauss;
    DenoiserBatch batch;
    Progress progress("train-denoiser", opt.common, first, 2.0 * macs_per_row(shape) * opt.common.batch * 3);
    StageTimes times(opt.common.stage_times);
    const uint32_t last = training_end(opt.common);
    QuantPoints quant;
    std::unique_ptr<QuantAwareMonitor> monitor;
    std::unique_ptr<Net> teacher;  // QuantAwareOptions::teacher: the starting weights, frozen
    if (qa.enabled && qa.teacher) {
      if (opt.init == nullptr)
        return "train-denoiser: the quantization-aware teacher is the --init-from-pack net";
      teacher = std::make_unique<Net>(shape);
      (*teacher)->copy_from(*opt.init);
    }
    if (qa.enabled) {
      if (qa.range_every == 0) return "train-denoiser: the quantization-aware range interval must be > 0";
      if (saved_points.defined()) quant.from_tensor(saved_points);
      monitor = std::make_unique<QuantAwareMonitor>(data, lim, eps, ac, emb, opt.common.seed,
                                                    qa.activation_percentile);
    }
    FloatNet scratch = shape;  // the online or EMA weights, for the exporter's calibration rule
    if (qa.enabled && rank0 && !opt.common.quiet && first < last) {  // where the fine-tuning starts
      ema->copy_to(&scratch);
      snap_weights_to_int8_grid(&scratch);
      monitor->report(first, scratch);
    }
    for (uint32_t step = first; step < last; ++step) {
      if (qa.enabled && (quant.empty() || step % qa.range_every == 0)) {
        net->copy_to(&scratch);
        snap_weights_to_int8_grid(&scratch);
        quant = measure_quant_points(scratch, monitor->calibration, monitor->calibration_rows,
                                     qa.activation_percentile);
      }
      const float loss = denoiser_step(net, adam, data, lim, eps, ac, emb, opt.common, step, rng, gauss,
                                       &batch, opt.channel_weights, group.get(), &times,
                                       qa.enabled ? &quant : nullptr, qa.consistency, teacher.get());
      polyak(ema, net, step < 1000 ? 1.0 : 1.0 - opt.ema);  // EMA starts after a warm-up, as Diffuser
      progress.step(step, loss);
      if (qa.enabled && rank0 && !opt.common.quiet &&
          ((step + 1) % qa.range_every == 0 || step + 1 == last)) {
        ema->copy_to(&scratch);
        snap_weights_to_int8_grid(&scratch);
        monitor->report(step + 1, scratch);
      }
      if (rank0 && ((step + 1) % opt.common.checkpoint_every == 0 || step + 1 == last)) {
        if (qa.enabled) {
          ck.save(step + 1, {{"net", &net}, {"ema", &ema}}, adam, {{"quant_points", quant.to_tensor()}});
        } else {
          ck.save(step + 1, {{"net", &net}, {"ema", &ema}}, adam);
        }
      }
    }
    times.to(StageTimes::kCount);
    times.print("train-denoiser", last - std::min(first, last));
    ema->copy_to(&shape);
    if (qa.enabled) {  // the weights the int8 export will hold, so the golden rows are theirs
      snap_weights_to_int8_grid(&shape);
      ema->copy_from(shape);
    }
    shape.train_steps = std::max(first, last) + (opt.init != nullptr ? opt.init->train_steps : 0);
    // Golden rows from a stream of their own: the same rows whether the run was resumed or not.
    Pcg32 golden_rng(opt.common.seed, 19);
    Gaussian golden_gauss;
    sample_denoiser_batch(data, lim, eps, ac, emb, 16, golden_rng, golden_gauss, &batch);
    set_golden(ema, batch.input, 16, &shape);
    *out = std::move(shape);
    return "";
  } catch (const std::exception& e) {
    return std::string("train-denoiser: ") + e.what();
  }
}

// ---- Architecture probe (trainers.h: DenoiserProbeOptions) ----
namespace {

// The temporal convolution denoiser of the probe (layout of trainers.h). Reads the same input
// row as the MLP and writes the same x0 row, so batches, loss and sampling are shared.
struct TcnImpl : torch::nn::Module {
  TcnImpl(const dl::Layout& layout, uint32_t channels, uint32_t blocks, uint32_t kernel, uint32_t groups)
      : L(layout), groups_(groups) {
    namespace nn = torch::nn;
    const int64_t D = L.state_dim, C = channels, k = kernel;
    const int64_t cond = L.input_dim - L.flag_has_prev;  // flags, noise levels, time embedding
    in_conv = register_module("in", nn::Conv1d(nn::Conv1dOptions(3 * D + 4, C, k).padding(k / 2)));
    cond1 = register_module("cond1", nn::Linear(cond, C));
    cond2 = register_module("cond2", nn::Linear(C, C * blocks));
    for (uint32_t b = 0; b < blocks; ++b) {
      const int64_t dil = int64_t{1} << b;
      conv_a.push_back(
          register_module("a" + std::to_string(b),
                          nn::Conv1d(nn::Conv1dOptions(C, C, k).dilation(dil).padding((k / 2) * dil))));
      conv_b.push_back(
          register_module("b" + std::to_string(b), nn::Conv1d(nn::Conv1dOptions(C, C, k).padding(k / 2))));
      if (groups_ > 0) {
        norm_a.push_back(
            register_module("na" + std::to_string(b), nn::GroupNorm(nn::GroupNormOptions(groups_, C))));
        norm_b.push_back(
            register_module("nb" + std::to_string(b), nn::GroupNorm(nn::GroupNormOptions(groups_, C))));
      }
    }
    out_conv = register_module("out", nn::Conv1d(nn::Conv1dOptions(C, D, 1)));
    channels_ = C;
  }
  torch::Tensor forward(torch::Tensor x) {
    const int64_t B = x.size(0), D = L.state_dim, K = dl::kSegmentKnots, O = dl::kOverlapKnots;
    auto cols = [&](uint32_t at, uint32_t n) { return x.slice(1, at, at + n); };
    const torch::Tensor seg = cols(L.segment_offset, L.segment_floats).view({B, K, D});
    const torch::Tensor zeros = torch::zeros({B, K - O, D});
    const torch::Tensor prev =
        torch::cat({cols(L.prev_chunk_offset, L.chunk_floats).view({B, O, D}), zeros}, 1);
    const torch::Tensor next =
        torch::cat({zeros, cols(L.next_chunk_offset, L.chunk_floats).view({B, O, D})}, 1);
    const torch::Tensor ones_o = torch::ones({1, O}), zeros_r = torch::zeros({1, K - O});
    const torch::Tensor prev_mask = cols(L.flag_has_prev, 1) * torch::cat({ones_o, zeros_r}, 1);
    const torch::Tensor next_mask = cols(L.flag_has_next, 1) * torch::cat({zeros_r, ones_o}, 1);
    torch::Tensor first = torch::zeros({1, K}), last = torch::zeros({1, K});
    first.index_put_({0, 0}, 1.0f);
    last.index_put_({0, K - 1}, 1.0f);
    const torch::Tensor start_mask = cols(L.flag_start_inpaint, 1) * first;
    const torch::Tensor goal_mask = cols(L.flag_goal_inpaint, 1) * last;
    const torch::Tensor h_in =
        torch::cat({seg, prev, next, torch::stack({prev_mask, next_mask, start_mask, goal_mask}, 2)}, 2)
            .transpose(1, 2);
    const torch::Tensor c = torch::relu(cond1->forward(x.slice(1, L.flag_has_prev, L.input_dim)));
    const torch::Tensor bias = cond2->forward(c).view({B, static_cast<int64_t>(conv_a.size()), channels_, 1});
    torch::Tensor h = in_conv->forward(h_in);
    for (size_t b = 0; b < conv_a.size(); ++b) {
      const torch::Tensor cb = bias.select(1, static_cast<int64_t>(b));
      if (groups_ > 0) {  // Diffuser's block: conv, GroupNorm, Mish; the condition added between
        auto mish = [](const torch::Tensor& v) { return v * torch::tanh(torch::softplus(v)); };
        const torch::Tensor r = mish(norm_a[b]->forward(conv_a[b]->forward(h))) + cb;
        h = h + mish(norm_b[b]->forward(conv_b[b]->forward(r)));
      } else {
        const torch::Tensor r = conv_a[b]->forward(torch::relu(h)) + cb;
        h = h + conv_b[b]->forward(torch::relu(r));
      }
    }
    return out_conv->forward(torch::relu(h)).transpose(1, 2).reshape({B, K * D});
  }
  dl::Layout L;
  uint32_t groups_ = 0;
  int64_t channels_ = 0;
  std::vector<torch::nn::GroupNorm> norm_a, norm_b;
  torch::nn::Conv1d in_conv{nullptr}, out_conv{nullptr};
  torch::nn::Linear cond1{nullptr}, cond2{nullptr};
  std::vector<torch::nn::Conv1d> conv_a, conv_b;
};
TORCH_MODULE(Tcn);

double count_parameters(torch::nn::Module& m) {
  double n = 0;
  for (const auto& p : m.parameters()) n += static_cast<double>(p.numel());
  return n;
}

// True when the segment a -> b (raw metres) passes through a wall box, checked every 0.1 m.
bool line_enters_wall(const sim::MazeLayout& maze, const float* a, const float* b) {
  const float dx = b[0] - a[0], dy = b[1] - a[1];
  const int n = 1 + static_cast<int>(std::sqrt(dx * dx + dy * dy) / 0.1f);
  for (int i = 0; i <= n; ++i) {
    const float f = static_cast<float>(i) / n;
    if (maze.distance_to_walls_m({a[0] + f * dx, a[1] + f * dy}) <= 0.0f) return true;
  }
  return false;
}

bool polyline_enters_wall(const sim::MazeLayout& maze, const float* knots, uint32_t count, uint32_t dim) {
  for (uint32_t j = 0; j + 1 < count; ++j) {
    if (line_enters_wall(maze, knots + j * dim, knots + (j + 1) * dim)) return true;
  }
  return false;
}

// Probe pairs are real states this many steps apart, in one episode.
constexpr uint32_t kProbeSpanSteps = dl::kSegmentEnvSteps - dl::kKnotStrideEnvSteps;  // 156

bool has_probe_span(const sim::Dataset& data) {
  for (size_t ep = 0; ep < data.episodes(); ++ep) {
    if (data.episode_end(ep) - data.episode_begin(ep) > kProbeSpanSteps) return true;
  }
  return false;
}

struct ProbePair {
  uint32_t start_row = 0;  // the goal is start_row + 156 in the same episode
  bool corner = false;     // the straight start -> goal line enters a wall
};

std::vector<ProbePair> draw_probe_pairs(const sim::Dataset& data, const sim::MazeLayout& maze,
                                        uint32_t count) {
  std::vector<ProbePair> pairs;
  Pcg32 rng(4242, 5);
  const uint32_t span = kProbeSpanSteps;
  const uint32_t want_corner = count / 2, want_open = count - want_corner;
  uint32_t corners = 0, open = 0;
  for (uint32_t attempt = 0; attempt < 400000 && corners + open < count; ++attempt) {
    const uint32_t ep = rng.bounded(static_cast<uint32_t>(data.episodes()));
    const uint32_t begin = data.episode_begin(ep), end = data.episode_end(ep);
    if (end - begin <= span) continue;
    const uint32_t r = begin + rng.bounded(end - begin - span);
    const bool corner = line_enters_wall(maze, data.observation(r), data.observation(r + span));
    if (corner ? corners >= want_corner : open >= want_open) continue;
    (corner ? corners : open) += 1;
    pairs.push_back({r, corner});
  }
  return pairs;
}

struct ProbeScore {
  double wall_all = 0, wall_corner = 0, data_wall = 0;
  uint32_t corner_count = 0;
};

// Samples one segment per pair with 20 DDIM steps (the onboard schedule: t = step * T / 20),
// start and goal inpainted, x0 clipped to [-1, 1], no chunks; scores it against the map.
template <typename Model>
ProbeScore probe_segments(Model& model, const sim::Dataset& data, const Limits& lim,
                          const sim::MazeLayout& maze, const std::vector<ProbePair>& pairs,
                          const std::vector<float>& ac, const std::vector<float>& emb) {
  torch::NoGradGuard ng;
  const dl::Layout L = dl::layout_for(data.observation_dim);
  const uint32_t D = L.state_dim, K = dl::kSegmentKnots, P = static_cast<uint32_t>(pairs.size());
  std::vector<float> start(P * D), goal(P * D), xt(static_cast<size_t>(P) * L.segment_floats);
  for (uint32_t i = 0; i < P; ++i) {
    normalize_row(lim, data.observation(pairs[i].start_row), &start[i * D]);
    normalize_row(lim, data.observation(pairs[i].start_row + (K - 1) * dl::kKnotStrideEnvSteps),
                  &goal[i * D]);
  }
  Pcg32 rng(777, 3);
  Gaussian gauss;
  for (float& v : xt) v = gauss.next_f(rng);
  const uint32_t steps = 20, ratio = dl::kDiffusionSteps / steps;
  std::vector<float> rows(static_cast<size_t>(P) * L.input_dim);
  for (uint32_t step = steps; step-- > 0;) {
    const uint32_t t = step * ratio;
    const double abar = ac[t], abar_prev = step == 0 ? 1.0 : ac[(step - 1) * ratio];
    std::fill(rows.begin(), rows.end(), 0.0f);
    for (uint32_t i = 0; i < P; ++i) {
      float* row = &rows[static_cast<size_t>(i) * L.input_dim];
      float* x = &xt[static_cast<size_t>(i) * L.segment_floats];
      for (uint32_t d = 0; d < D; ++d) {
        x[d] = start[i * D + d];
        x[(K - 1) * D + d] = goal[i * D + d];
      }
      std::copy(x, x + L.segment_floats, row + L.segment_offset);
      row[L.flag_start_inpaint] = row[L.flag_goal_inpaint] = 1.0f;
      std::copy(&emb[static_cast<size_t>(t) * dl::kTimeEmbedDim],
                &emb[static_cast<size_t>(t + 1) * dl::kTimeEmbedDim], row + L.time_embed_offset);
    }
    const torch::Tensor y = model->forward(rows_tensor(rows, P)).contiguous();
    const float* x0 = y.data_ptr<float>();
    for (size_t k = 0; k < xt.size(); ++k) {
      const double c0 = std::clamp(x0[k], -1.0f, 1.0f);
      const double eps = (xt[k] - std::sqrt(abar) * c0) / std::sqrt(1.0 - abar);
      xt[k] = static_cast<float>(std::sqrt(abar_prev) * c0 + std::sqrt(1.0 - abar_prev) * eps);
    }
  }
  ProbeScore score;
  uint32_t wall = 0, wall_corner = 0, data_wall = 0;
  std::vector<float> raw(static_cast<size_t>(K) * D), real(static_cast<size_t>(K) * D);
  for (uint32_t i = 0; i < P; ++i) {
    for (uint32_t j = 0; j < K; ++j) {
      for (uint32_t d = 0; d < D; ++d) {
        const float n = j == 0
                            ? start[i * D + d]
                            : (j == K - 1 ? goal[i * D + d] : xt[(static_cast<size_t>(i) * K + j) * D + d]);
        raw[j * D + d] = 0.5f * (n + 1.0f) * (lim.max[d] - lim.min[d]) + lim.min[d];
        real[j * D + d] = data.observation(pairs[i].start_row + j * dl::kKnotStrideEnvSteps)[d];
      }
    }
    const bool enters = polyline_enters_wall(maze, raw.data(), K, D);
    wall += enters;
    if (pairs[i].corner) {
      ++score.corner_count;
      wall_corner += enters;
    }
    data_wall += polyline_enters_wall(maze, real.data(), K, D);
  }
  score.wall_all = static_cast<double>(wall) / std::max(1u, P);
  score.wall_corner = static_cast<double>(wall_corner) / std::max(1u, score.corner_count);
  score.data_wall = static_cast<double>(data_wall) / std::max(1u, P);
  return score;
}

template <typename Model>
std::string run_probe(Model net, Model ema, double flops_per_row, const sim::Dataset& data,
                      const DenoiserProbeOptions& opt) {
  polyak(ema, net, 1.0);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(opt.common.learning_rate));
  const Limits lim = compute_limits(data);
  const uint32_t eps = static_cast<uint32_t>(data.episodes());
  const std::vector<float> ac = cosine_alphas_cumprod(dl::kDiffusionSteps);
  const std::vector<float> emb = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
  const std::vector<ProbePair> pairs = draw_probe_pairs(data, *opt.maze, opt.probe_pairs);
  Pcg32 rng(opt.common.seed, 13);
  Gaussian gauss;
  DenoiserBatch batch, fixed;
  {
    Pcg32 fixed_rng(99, 17);
    Gaussian fixed_gauss;
    sample_denoiser_batch(data, lim, eps, ac, emb, 2048, fixed_rng, fixed_gauss, &fixed);
  }
  const torch::Tensor fx = rows_tensor(fixed.input, 2048), fy = rows_tensor(fixed.target, 2048),
                      fw = rows_tensor(fixed.weight, 2048);
  // The whole TSV is rewritten atomically after every row: a probe stopped at any time leaves
  // the rows measured so far, and a failed write stops it at once.
  std::string tsv =
      "arch\tparameters\tmflop_per_row\ttrain_s\tsteps\tfixed_loss\twall_all\twall_corner\tcorner_"
      "pairs\tdata_wall\n";
  std::string write_error = host::write_file_atomically(opt.out_tsv, tsv);
  if (!write_error.empty()) return "probe-denoiser: " + write_error;
  const double params = count_parameters(*net);
  auto report = [&](double train_s, uint32_t steps) {
    double fixed_loss;
    {
      torch::NoGradGuard ng;
      fixed_loss = ((fw * (ema->forward(fx) - fy).pow(2)).sum() / fw.sum()).template item<float>();
    }
    const ProbeScore s = probe_segments(ema, data, lim, *opt.maze, pairs, ac, emb);
    char row[256];
    std::snprintf(row, sizeof(row), "%s\t%.0f\t%.2f\t%.1f\t%u\t%.5f\t%.4f\t%.4f\t%u\t%.4f\n",
                  opt.arch.c_str(), params, flops_per_row * 1e-6, train_s, steps, fixed_loss, s.wall_all,
                  s.wall_corner, s.corner_count, s.data_wall);
    tsv += row;
    write_error = host::write_file_atomically(opt.out_tsv, tsv);
    std::printf("probe-denoiser %s: %.0f s %u steps fixed loss %.5f wall %.3f corner %.3f (data %.3f)\n",
                opt.arch.c_str(), train_s, steps, fixed_loss, s.wall_all, s.wall_corner, s.data_wall);
    std::fflush(stdout);
  };
  double train_s = 0, next_eval = opt.eval_every_s;
  uint32_t step = 0, reported = 0;
  for (; step < opt.common.steps && train_s < opt.seconds && write_error.empty(); ++step) {
    const auto t0 = std::chrono::steady_clock::now();
    denoiser_step(net, adam, data, lim, eps, ac, emb, opt.common, step, rng, gauss, &batch,
                  opt.channel_weights);
    polyak(ema, net, step < 1000 ? 1.0 : 1.0 - opt.ema);
    train_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (train_s >= next_eval) {
      report(train_s, step + 1);
      reported = step + 1;
      next_eval += opt.eval_every_s;
    }
  }
  if (reported != step && write_error.empty()) report(train_s, step);
  return write_error.empty() ? "" : "probe-denoiser: " + write_error;
}

}  // namespace

std::string probe_denoiser(const sim::Dataset& data, const DenoiserProbeOptions& opt) {
  try {
    torch::set_num_threads(static_cast<int>(opt.common.threads));
    torch::manual_seed(opt.common.seed);
    // The map check reads the first two state dimensions as the position (the point, or the
    // car's rear axle: the maze and car worlds share their layouts).
    if (opt.maze == nullptr || data.observation_dim < 2)
      return "probe-denoiser: needs a maze dataset (position first) and its maze";
    if (!has_probe_span(data)) {
      return "probe-denoiser: no episode of the dataset is longer than " + std::to_string(kProbeSpanSteps) +
             " rows (the probe pairs' span)";
    }
    const dl::Layout layout = dl::layout_for(data.observation_dim);
    if (opt.arch == "mlp") {
      FloatNet shape = make_residual_mlp_shape(layout.input_dim, opt.width, opt.blocks, layout.output_dim);
      Net net(shape);
      if (opt.init != nullptr) {
        if (opt.init->layers.size() != shape.layers.size())
          return "probe-denoiser: --init-from-pack has another shape";
        net->copy_from(*opt.init);
      }
      return run_probe(net, Net(shape), 2.0 * macs_per_row(shape), data, opt);
    }
    if (opt.init != nullptr) return "probe-denoiser: --init-from-pack is for --arch mlp";
    if (opt.arch == "tcn") {
      const double C = opt.channels, k = opt.kernel, K = dl::kSegmentKnots, D = layout.state_dim;
      const double macs = K * k * C * (3 * D + 4) + opt.tcn_blocks * 2.0 * K * k * C * C + K * C * D;
      return run_probe(Tcn(layout, opt.channels, opt.tcn_blocks, opt.kernel, opt.groups),
                       Tcn(layout, opt.channels, opt.tcn_blocks, opt.kernel, opt.groups), 2.0 * macs, data,
                       opt);
    }
    return "probe-denoiser: --arch is mlp or tcn";
  } catch (const std::exception& e) {
    return std::string("probe-denoiser: ") + e.what();
  }
}

// ---- Progressive distillation (trainers.h: distill_denoiser) ----

std::vector<std::vector<uint32_t>> distill_schedules(const std::vector<uint32_t>& teacher,
                                                     uint32_t target_steps) {
  std::vector<std::vector<uint32_t>> rounds = {teacher};
  while (rounds.back().size() > target_steps && target_steps > 0) {
    const std::vector<uint32_t>& from = rounds.back();
    const size_t n = from.size();
    const size_t m = std::max<size_t>(target_steps, (n + 1) / 2);
    // m groups of consecutive teacher steps, the longer ones first (the noisiest levels).
    std::vector<uint32_t> next;
    size_t at = 0;
    for (size_t g = 0; g < m; ++g) {
      next.push_back(from[at]);
      at += n / m + (g < n % m ? 1 : 0);
    }
    rounds.push_back(std::move(next));
  }
  return rounds;
}

namespace {

// The sampler's rows (compositional_sampler.cc: build_rows) and its DDIM update, batched in
// torch over a batch of DistillWindows.
struct DistillRows {
  DistillRows(const dl::Layout& layout, const std::vector<float>& ac, const std::vector<float>& emb)
      : L(layout) {
    abar = torch::from_blob(const_cast<float*>(ac.data()), {static_cast<int64_t>(ac.size())}).clone();
    temb = torch::from_blob(const_cast<float*>(emb.data()),
                            {static_cast<int64_t>(ac.size()), static_cast<int64_t>(dl::kTimeEmbedDim)})
               .clone();
  }
  void set_batch(const DistillWindows& w) {
    const int64_t B = static_cast<int64_t>(w.step.size());
    auto rows = [&](const std::vector<float>& v) {
      return torch::from_blob(const_cast<float*>(v.data()), {B, static_cast<int64_t>(v.size()) / B}).clone();
    };
    x0 = rows(w.x0);
    noise = rows(w.noise);
    prev_noise = rows(w.prev_noise);
    next_noise = rows(w.next_noise);
    has_prev = rows(w.has_prev);
    has_next = rows(w.has_next);
    start_in = rows(w.start_inpaint);
    goal_in = rows(w.goal_inpaint);
  }
  // Keeps rows [first, first + count) of the batch (a data-parallel rank's shard).
  void keep_rows(int64_t first, int64_t count) {
    for (torch::Tensor* t :
         {&x0, &noise, &prev_noise, &next_noise, &has_prev, &has_next, &start_in, &goal_in}) {
      *t = t->narrow(0, first, count);
    }
  }
  // The inpainted ends of x (B x segment_floats) replaced by the window's.
  torch::Tensor inpaint(const torch::Tensor& x) const {
    const int64_t D = L.state_dim, F = L.segment_floats;
    const torch::Tensor first = start_in * x0.slice(1, 0, D) + (1 - start_in) * x.slice(1, 0, D);
    const torch::Tensor last = goal_in * x0.slice(1, F - D, F) + (1 - goal_in) * x.slice(1, F - D, F);
    return torch::cat({first, x.slice(1, D, F - D), last}, 1);
  }
  // Conditional rows at levels t (B, int64), or the unconditional rows of the guidance pair.
  torch::Tensor rows(const torch::Tensor& x, const torch::Tensor& t, bool conditional) const {
    const int64_t F = L.segment_floats, C = L.chunk_floats, B = x.size(0);
    const torch::Tensor a = abar.index_select(0, t).unsqueeze(1);
    const torch::Tensor sa = torch::sqrt(a), sn = torch::sqrt(1 - a);
    const torch::Tensor e = temb.index_select(0, t);
    const torch::Tensor seg = inpaint(x);
    if (!conditional) {
      const torch::Tensor z = torch::zeros({B, 2 * C + 2});
      return torch::cat({seg, z, start_in, goal_in, torch::zeros({B, 2}), e}, 1);
    }
    const torch::Tensor prev = (sa * x0.slice(1, 0, C) + sn * prev_noise) * has_prev;
    const torch::Tensor next = (sa * x0.slice(1, F - C, F) + sn * next_noise) * has_next;
    return torch::cat(
        {seg, prev, next, has_prev, has_next, start_in, goal_in, sa * has_prev, sa * has_next, e}, 1);
  }
  // The sampler's x0 estimate at levels t: guidance mix (or the folded output), clipped, ends inpainted.
  torch::Tensor x0_estimate(Net& net, const torch::Tensor& x, const torch::Tensor& t, bool pair,
                            float w) const {
    torch::Tensor est;
    if (pair) {
      const int64_t B = x.size(0);
      const torch::Tensor out = net->forward(torch::cat({rows(x, t, true), rows(x, t, false)}));
      const torch::Tensor c = out.slice(0, 0, B), u = out.slice(0, B);
      est = u + w * (c - u);
    } else {
      est = net->forward(rows(x, t, true));
    }
    return inpaint(torch::clamp(est, -1.0, 1.0));
  }
  // Loss weights: 0 on inpainted knots (as in training).
  torch::Tensor weights() const {
    const int64_t D = L.state_dim, F = L.segment_floats;
    const int64_t B = x0.size(0);
    return torch::cat(
        {(1 - start_in).expand({B, D}), torch::ones({B, F - 2 * D}), (1 - goal_in).expand({B, D})}, 1);
  }
  dl::Layout L;
  torch::Tensor abar, temb;
  torch::Tensor x0, noise, prev_noise, next_noise, has_prev, has_next, start_in, goal_in;
};

// One student step of a round: its level, and the teacher's levels it spans (teacher schedule
// indices [first, first + count); the level after the last is the next student step's, or clean).
struct StudentStep {
  uint32_t t;
  std::vector<int64_t> teacher_t;  // the teacher's levels, in order
  int64_t end_t;                   // -1: the clean sample
};
std::vector<StudentStep> student_steps(const std::vector<uint32_t>& teacher,
                                       const std::vector<uint32_t>& student) {
  std::vector<StudentStep> out;
  size_t at = 0;
  for (size_t j = 0; j < student.size(); ++j) {
    StudentStep s{student[j], {}, j + 1 < student.size() ? int64_t{student[j + 1]} : -1};
    while (at < teacher.size() && (j + 1 == student.size() || teacher[at] > student[j + 1])) {
      s.teacher_t.push_back(teacher[at++]);
    }
    out.push_back(std::move(s));
  }
  return out;
}

struct DistillCheckpoint {
  std::string path;
  void save(uint32_t round, uint32_t step, Net& teacher, Net& student, Net& ema,
            torch::optim::Optimizer& opt) {
    torch::serialize::OutputArchive ar;
    ar.write("round", torch::tensor(static_cast<int64_t>(round)));
    ar.write("step", torch::tensor(static_cast<int64_t>(step)));
    std::pair<const char*, Net*> nets[] = {{"teacher", &teacher}, {"student", &student}, {"ema", &ema}};
    for (auto& [name, net] : nets) {
      torch::serialize::OutputArchive m;
      (*net)->save(m);
      ar.write(name, m);
    }
    torch::serialize::OutputArchive o;
    opt.save(o);
    ar.write("optimizer", o);
    const std::string tmp = path + ".tmp";
    ar.save_to(tmp);
    std::filesystem::rename(tmp, path);
  }
  bool load(const FloatNet& shape, uint32_t* round, uint32_t* step, Net& teacher, Net& student, Net& ema,
            torch::optim::Optimizer& opt) {
    if (!std::filesystem::exists(path)) return false;
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    torch::Tensor r, s;
    ar.read("round", r);
    ar.read("step", s);
    std::pair<const char*, Net*> nets[] = {{"teacher", &teacher}, {"student", &student}, {"ema", &ema}};
    for (auto& [name, net] : nets) {
      torch::serialize::InputArchive m;
      ar.read(name, m);
      (*net)->load(m);
      (*net)->check_shape(shape);
    }
    torch::serialize::InputArchive o;
    ar.read("optimizer", o);
    opt.load(o);
    *round = static_cast<uint32_t>(r.item<int64_t>());
    *step = static_cast<uint32_t>(s.item<int64_t>());
    return true;
  }
};

}  // namespace

std::string distill_denoiser(const sim::Dataset& data, const FloatNet& teacher_net, const DistillOptions& opt,
                             DistillResult* out) {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    torch::set_num_threads(static_cast<int>(opt.common.threads));
    torch::manual_seed(opt.common.seed);
    if (data.observation_dim < 1 || data.observation_dim > planners::kMaxStateDim) {
      return "distill: states must have 1.." + std::to_string(planners::kMaxStateDim) + " dimensions";
    }
    const dl::Layout layout = dl::layout_for(data.observation_dim);
    if (teacher_net.input_dim() != layout.input_dim || teacher_net.output_dim() != layout.output_dim) {
      return "distill: the pack's denoiser does not match the dataset's state dimension";
    }
    const std::vector<uint32_t>& teacher_ts = opt.teacher_timesteps;
    if (opt.target_steps < 1 || opt.target_steps > teacher_ts.size()) {
      return "distill: --steps must be 1.." + std::to_string(teacher_ts.size()) + " (the teacher's steps)";
    }
    const std::vector<std::vector<uint32_t>> schedules = distill_schedules(teacher_ts, opt.target_steps);
    const uint32_t rounds = static_cast<uint32_t>(schedules.size() - 1);
    FloatNet shape = teacher_net;
    Net teacher(shape), student(shape), ema(shape);
    teacher->copy_from(teacher_net);
    hard_copy(student, teacher);
    hard_copy(ema, teacher);
    auto adam = std::make_unique<torch::optim::Adam>(student->parameters(),
                                                     torch::optim::AdamOptions(opt.common.learning_rate));
    DistillCheckpoint ck{opt.common.out_dir + "/distill.ckpt"};
    uint32_t round = 0, first = 0;
    if (opt.common.resume && ck.load(shape, &round, &first, teacher, student, ema, *adam) &&
        !opt.common.quiet) {
      std::printf("distill: resumed at round %u/%u step %u\n", std::min(round + 1, rounds), rounds, first);
    }
    // Several ranks: all continue from the same round and step, with rank 0's networks.
    const std::unique_ptr<GradientGroup> group =
        join_group(opt.common, round * 1e9 + first, parameters_of({&teacher, &student, &ema}),
                   "the round x 1e9 + step to start from");
    const bool rank0 = opt.common.parallel.rank == 0;
    uint32_t shard_first = 0, shard_rows = opt.common.batch;
    opt.common.parallel.shard(opt.common.batch, &shard_first, &shard_rows);
    const std::vector<float> ac = cosine_alphas_cumprod(dl::kDiffusionSteps);
    const std::vector<float> emb = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
    const uint32_t eps = static_cast<uint32_t>(data.episodes());
    const Limits lim = compute_limits(data);
    DistillRows R(layout, ac, emb);
    DistillWindows windows;
    // Every rank draws the global batch; the teacher's targets and the student's loss are this
    // rank's shard only (rows [shard_first, shard_first + B)), normalised by the global weight.
    const int64_t B = shard_rows;
    const uint32_t round_steps = opt.common.steps;
    const uint64_t stop = opt.common.stop_at_step;  // counted over all rounds; 0: none
    auto stops_at = [&](uint32_t r, uint32_t s) {
      return stop != 0 && uint64_t{r} * round_steps + s >= stop;
    };
    StageTimes times(opt.common.stage_times);
    uint64_t steps_run = 0;
    while (round < rounds && !stops_at(round, first)) {
      const std::vector<StudentStep> steps = student_steps(schedules[round], schedules[round + 1]);
      const bool pair = round == 0 && !opt.teacher_folded;
      size_t span = 1;
      for (const StudentStep& s : steps) span = std::max(span, s.teacher_t.size());
      const std::string name = "distill round " + std::to_string(round + 1) + "/" + std::to_string(rounds) +
                               " (" + std::to_string(schedules[round].size()) + " -> " +
                               std::to_string(schedules[round + 1].size()) + " steps)";
      // Per step: the teacher's forwards (span steps, 2 rows each with the pair), the student's
      // forward + backward, over the global batch.
      Progress progress(name.c_str(), opt.common, first,
                        2.0 * macs_per_row(shape) * opt.common.batch * (3.0 + span * (pair ? 2.0 : 1.0)));
      Pcg32 rng(opt.common.seed + 0x9d1 * (static_cast<uint64_t>(round) * 100000000ull + first), 17);
      Gaussian gauss;
      uint32_t step = first;
      for (; step < round_steps && !stops_at(round, step); ++step) {
        times.to(StageTimes::kBatch);
        sample_distill_windows(data, lim, eps, opt.common.batch, static_cast<uint32_t>(steps.size()),
                               opt.p_neighbour, rng, gauss, &windows);
        R.set_batch(windows);
        const torch::Tensor w_all = R.weights();  // the global batch's: its sum normalises every shard
        const torch::Tensor w_total = w_all.sum();
        R.keep_rows(shard_first, B);
        // Per row: the student level, up to `span` teacher levels (-1: done), the end level.
        std::vector<int64_t> t_hi(B), t_end(B), t_teacher(B * span, -1);
        for (int64_t b = 0; b < B; ++b) {
          const StudentStep& s = steps[windows.step[shard_first + b]];
          t_hi[b] = s.t;
          t_end[b] = s.end_t;
          for (size_t k = 0; k < s.teacher_t.size(); ++k) t_teacher[b * span + k] = s.teacher_t[k];
        }
        times.to(StageTimes::kCompute);
        auto ints = [](std::vector<int64_t>& v, int64_t n, int64_t m) {
          return torch::from_blob(v.data(), {n, m}, torch::kInt64).clone();
        };
        const torch::Tensor hi = ints(t_hi, B, 1).squeeze(1);
        const torch::Tensor a_hi = R.abar.index_select(0, hi).unsqueeze(1);
        const torch::Tensor x_hi = torch::sqrt(a_hi) * R.x0 + torch::sqrt(1 - a_hi) * R.noise;
        torch::Tensor target;
        {
          torch::NoGradGuard ng;
          const torch::Tensor tt = ints(t_teacher, B, static_cast<int64_t>(span));
          const torch::Tensor end = ints(t_end, B, 1).squeeze(1);
          torch::Tensor x = x_hi;
          for (size_t k = 0; k < span; ++k) {
            const torch::Tensor tk = tt.select(1, static_cast<int64_t>(k));
            const torch::Tensor active = (tk >= 0).to(torch::kFloat32).unsqueeze(1);
            const torch::Tensor tc = torch::clamp_min(tk, 0);
            // The next level: the teacher's next, else the end (the clean sample: abar 1).
            const torch::Tensor tn =
                k + 1 < span ? tt.select(1, static_cast<int64_t>(k + 1)) : torch::full_like(tk, -1);
            const torch::Tensor next = torch::where(tn >= 0, tn, end);
            const torch::Tensor a = R.abar.index_select(0, tc).unsqueeze(1);
            const torch::Tensor a_next =
                torch::where(next >= 0, R.abar.index_select(0, torch::clamp_min(next, 0)),
                             torch::ones_like(R.abar.index_select(0, tc)))
                    .unsqueeze(1);
            const torch::Tensor x0 = R.x0_estimate(teacher, x, tc, pair, opt.cfg_weight);
            const torch::Tensor e = (x - torch::sqrt(a) * x0) / torch::sqrt(torch::clamp_min(1 - a, 1e-12));
            const torch::Tensor x_next = torch::sqrt(a_next) * x0 + torch::sqrt(1 - a_next) * e;
            x = active * x_next + (1 - active) * x;
          }
          // The x0 whose one DDIM step from x_hi lands on x (the end level's): with
          // ratio = sigma_end / sigma_hi, x0 = (x - ratio x_hi) / (alpha_end - ratio alpha_hi).
          const torch::Tensor a_end = torch::where(end >= 0, R.abar.index_select(0, torch::clamp_min(end, 0)),
                                                   torch::ones_like(end, torch::kFloat32))
                                          .unsqueeze(1);
          const torch::Tensor ratio = torch::sqrt(1 - a_end) / torch::sqrt(1 - a_hi);
          target = (x - ratio * x_hi) / (torch::sqrt(a_end) - ratio * torch::sqrt(a_hi));
        }
        const torch::Tensor w = w_all.narrow(0, shard_first, B);
        const torch::Tensor pred = student->forward(R.rows(x_hi, hi, true));
        const torch::Tensor loss = (w * (pred - target).pow(2)).sum() / w_total;
        const float loss_value = backward_and_sum(loss, *adam, group.get(), student->parameters(), times);
        times.to(StageTimes::kOptimiser);
        set_lr(*adam, scheduled_lr(opt.common, step));
        adam->step();
        polyak(ema, student, step < 200 ? 1.0 : 1.0 - opt.ema);
        progress.step(step, loss_value);
        ++steps_run;
        if (rank0 && (step + 1) % opt.common.checkpoint_every == 0 && step + 1 < round_steps) {
          ck.save(round, step + 1, teacher, student, ema, *adam);
        }
      }
      if (step < round_steps) {  // stopped inside the round (stop_at_step): --resume continues here
        if (rank0) ck.save(round, step, teacher, student, ema, *adam);
        first = step;
        break;
      }
      // The round's EMA student teaches the next round and starts it.
      hard_copy(teacher, ema);
      hard_copy(student, ema);
      adam = std::make_unique<torch::optim::Adam>(student->parameters(),
                                                  torch::optim::AdamOptions(opt.common.learning_rate));
      if (rank0) ck.save(round + 1, 0, teacher, student, ema, *adam);
      ++round;
      first = 0;
    }
    times.to(StageTimes::kCount);
    times.print("distill", static_cast<uint32_t>(steps_run));
    if (round < rounds) {  // stopped before the end (stop_at_step): nothing to export yet
      DistillResult stopped;
      stopped.finished = false;
      stopped.stopped_round = round;
      stopped.stopped_step = first;
      stopped.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      *out = std::move(stopped);
      return "";
    }
    // Calibration and golden rows: conditional rows at the student's levels, as the sampler feeds it.
    const std::vector<uint32_t>& final_ts = schedules.back();
    Pcg32 rng(opt.common.seed + 0xca1, 19);
    Gaussian gauss;
    auto student_rows = [&](uint32_t n, std::vector<float>* rows) {
      sample_distill_windows(data, lim, eps, n, static_cast<uint32_t>(final_ts.size()), opt.p_neighbour, rng,
                             gauss, &windows);
      R.set_batch(windows);
      std::vector<int64_t> t(n);
      for (uint32_t b = 0; b < n; ++b) t[b] = final_ts[windows.step[b]];
      const torch::Tensor ti = torch::from_blob(t.data(), {static_cast<int64_t>(n)}, torch::kInt64).clone();
      const torch::Tensor a = R.abar.index_select(0, ti).unsqueeze(1);
      const torch::Tensor r =
          R.rows(torch::sqrt(a) * R.x0 + torch::sqrt(1 - a) * R.noise, ti, true).contiguous();
      rows->assign(r.data_ptr<float>(), r.data_ptr<float>() + r.numel());
    };
    DistillResult result;
    student_rows(opt.calibration_rows, &result.calibration);
    student_rows(opt.calibration_rows, &result.holdout);
    std::vector<float> golden;
    student_rows(16, &golden);
    ema->copy_to(&shape);
    shape.train_steps = teacher_net.train_steps + rounds * opt.common.steps;
    set_golden(ema, golden, 16, &shape);
    result.student = std::move(shape);
    result.timesteps = final_ts;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    *out = std::move(result);
    return "";
  } catch (const std::exception& e) {
    return std::string("distill: ") + e.what();
  }
}

}  // namespace xd::learn
