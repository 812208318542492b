// All LibTorch code of xdiffuser lives in this one translation unit (~13 s and 1.3 GB to
// compile): the network module, both training loops, checkpoints and the golden rows.
#include "trainers.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "schedule.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/planners/pack_format.h"

namespace xd::learn {
namespace {

using planners::NetActivation;
using planners::NetSkip;
namespace dl = planners::denoiser;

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

void polyak(Net& target, Net& online, double tau) {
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

struct Checkpoint {
  std::string path;
  void save(uint32_t step, std::vector<std::pair<std::string, Net*>> nets, torch::optim::Optimizer& opt) {
    torch::serialize::OutputArchive ar;
    ar.write("step", torch::tensor(static_cast<int64_t>(step)));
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
  uint32_t load(const FloatNet& shape, std::vector<std::pair<std::string, Net*>> nets, torch::optim::Optimizer& opt) {
    if (!std::filesystem::exists(path)) return 0;
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    torch::Tensor step;
    ar.read("step", step);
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

}  // namespace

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
    const int64_t B = opt.common.batch;
    auto value = [](const torch::Tensor& a, const torch::Tensor& b) {
      return -torch::sqrt(torch::clamp_min((a - b).pow(2).sum(-1), 1e-6));
    };
    for (uint32_t step = first; step < opt.common.steps; ++step) {
      sample_tdr_batch(data, lim, train_eps, bo, opt.common.batch, rng, gauss, &batch);
      const torch::Tensor s = rows_tensor(batch.s, opt.common.batch);
      const torch::Tensor sn = rows_tensor(batch.s_n, opt.common.batch);
      const torch::Tensor g = rows_tensor(batch.g, opt.common.batch);
      const torch::Tensor reward = torch::from_blob(batch.reward.data(), {B}).clone();
      const torch::Tensor discount = torch::from_blob(batch.discount.data(), {B}).clone();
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
      const torch::Tensor loss = (w * (q1 - v1).pow(2)).mean() + (w * (q2 - v2).pow(2)).mean();
      adam.zero_grad();
      loss.backward();
      set_lr(adam, scheduled_lr(opt.common, step));
      adam.step();
      polyak(t1, n1, opt.polyak);
      polyak(t2, n2, opt.polyak);
      progress.step(step, loss.item<float>());
      if ((step + 1) % opt.common.checkpoint_every == 0 || step + 1 == opt.common.steps) {
        ck.save(step + 1, {{"n1", &n1}, {"n2", &n2}, {"t1", &t1}, {"t2", &t2}}, adam);
      }
    }
    // phi = ensemble member 0 (GAS get_phi); golden rows from a fresh batch of states.
    n1->copy_to(&shape);
    shape.train_steps = std::max(first, opt.common.steps);
    sample_tdr_batch(data, lim, train_eps, bo, 16, rng, gauss, &batch);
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
    uint32_t first = 0;
    if (opt.common.resume) first = ck.load(shape, {{"net", &net}, {"ema", &ema}}, adam);
    if (first == 0 && opt.init != nullptr) {  // warm start (fresh optimiser), e.g. from a pack
      if (opt.init->layers.size() != shape.layers.size() || opt.init->input_dim() != shape.input_dim() ||
          opt.init->output_dim() != shape.output_dim()) {
        return "train-denoiser: --init has another shape (layer count or state dimension)";
      }
      net->copy_from(*opt.init);
      hard_copy(ema, net);
    }
    const Limits lim = compute_limits(data);
    const uint32_t eps = static_cast<uint32_t>(data.episodes());
    const std::vector<float> ac = cosine_alphas_cumprod(dl::kDiffusionSteps);
    const std::vector<float> emb = sinusoidal_time_embedding(dl::kDiffusionSteps, dl::kTimeEmbedDim);
    Pcg32 rng(opt.common.seed + 0x7a3 * static_cast<uint64_t>(first), 13);
    Gaussian gauss;
    DenoiserBatch batch;
    Progress progress("train-denoiser", opt.common, first, 2.0 * macs_per_row(shape) * opt.common.batch * 3);
    for (uint32_t step = first; step < opt.common.steps; ++step) {
      sample_denoiser_batch(data, lim, eps, ac, emb, opt.common.batch, rng, gauss, &batch);
      const torch::Tensor x = rows_tensor(batch.input, opt.common.batch);
      const torch::Tensor y = rows_tensor(batch.target, opt.common.batch);
      const torch::Tensor w = rows_tensor(batch.weight, opt.common.batch);
      const torch::Tensor loss = (w * (net->forward(x) - y).pow(2)).sum() / w.sum();
      adam.zero_grad();
      loss.backward();
      set_lr(adam, scheduled_lr(opt.common, step));
      adam.step();
      polyak(ema, net, step < 1000 ? 1.0 : 1.0 - opt.ema);  // EMA starts after a warm-up, as Diffuser
      progress.step(step, loss.item<float>());
      if ((step + 1) % opt.common.checkpoint_every == 0 || step + 1 == opt.common.steps) {
        ck.save(step + 1, {{"net", &net}, {"ema", &ema}}, adam);
      }
    }
    ema->copy_to(&shape);
    shape.train_steps = std::max(first, opt.common.steps) + (opt.init != nullptr ? opt.init->train_steps : 0);
    sample_denoiser_batch(data, lim, eps, ac, emb, 16, rng, gauss, &batch);
    set_golden(ema, batch.input, 16, &shape);
    *out = std::move(shape);
    return "";
  } catch (const std::exception& e) {
    return std::string("train-denoiser: ") + e.what();
  }
}

}  // namespace xd::learn
