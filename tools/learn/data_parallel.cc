// GradientGroup on c10d (TCPStore + ProcessGroupGloo). See data_parallel.h for the semantics.
// The c10d headers are empty unless both are defined (LibTorch's CMake flags define them).
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO 1
#endif
#ifndef USE_DISTRIBUTED
#define USE_DISTRIBUTED 1
#endif
#include "data_parallel_group.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <chrono>
#include <cstdio>

namespace xd::learn {

std::string check_data_parallel(const DataParallelOptions& o, uint32_t batch) {
  if (o.world_size < 1 || o.world_size > 256) return "--world-size must be in 1..256";
  if (o.rank >= o.world_size) {
    return "--rank " + std::to_string(o.rank) + " is not below --world-size " + std::to_string(o.world_size);
  }
  if (!o.enabled()) return "";
  if (o.master_host.empty()) return "--master needs a host";
  if (o.master_port == 0) return "--master needs a port in 1..65535";
  if (o.timeout_s == 0) return "the data-parallel timeout must be > 0 s";
  if (batch < o.world_size) {
    return "--batch " + std::to_string(batch) + " is smaller than --world-size " +
           std::to_string(o.world_size) + " (every rank needs rows)";
  }
  return "";
}

struct GradientGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

GradientGroup::GradientGroup(const DataParallelOptions& options) : options_(options) {}
GradientGroup::~GradientGroup() = default;

std::string GradientGroup::open(const DataParallelOptions& options, std::unique_ptr<GradientGroup>* out) {
  std::unique_ptr<GradientGroup> g(new GradientGroup(options));
  if (!options.enabled()) {
    *out = std::move(g);
    return "";
  }
  try {
    const auto timeout = std::chrono::milliseconds(uint64_t{options.timeout_s} * 1000);
    c10d::TCPStoreOptions store_options;
    store_options.port = options.master_port;
    store_options.isServer = options.rank == 0;
    store_options.numWorkers = options.world_size;
    store_options.waitWorkers = true;
    store_options.timeout = timeout;
    g->impl_ = std::make_unique<Impl>();
    g->impl_->store = c10::make_intrusive<c10d::TCPStore>(options.master_host, store_options);
    auto group_options = c10d::ProcessGroupGloo::Options::create();
    group_options->timeout = timeout;
    // One all-reduce at a time per rank: one Gloo worker thread, so that N ranks on N cores do
    // not oversubscribe them.
    group_options->threads = 1;
    // On one machine the ranks talk over loopback; across machines each rank binds the address
    // its hostname resolves to (docs/learning.md: data-parallel training over several machines).
    const bool loopback = options.master_host == "127.0.0.1" || options.master_host == "localhost";
    group_options->devices.push_back(loopback ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                              : c10d::ProcessGroupGloo::createDefaultDevice());
    g->impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(
        g->impl_->store, static_cast<int>(options.rank), static_cast<int>(options.world_size), group_options);
  } catch (const std::exception& e) {
    return g->failure(
        "could not join the group at " + options.master_host + ":" + std::to_string(options.master_port), e);
  }
  *out = std::move(g);
  return "";
}

std::string GradientGroup::failure(const std::string& what, const std::exception& e) const {
  std::string detail = e.what();
  const size_t newline = detail.find('\n');  // c10 errors append a C++ stack trace
  if (newline != std::string::npos) detail.resize(newline);
  return "data-parallel rank " + std::to_string(options_.rank) + " of " +
         std::to_string(options_.world_size) + ": " + what +
         " (a rank died, never joined, or the network broke): " + detail;
}

bool GradientGroup::bucket_holds(const std::vector<torch::Tensor>& params) const {
  if (!bucket_.defined() || bucket_.numel() < 1) return false;
  const float* base = bucket_.data_ptr<float>();
  int64_t offset = 0;
  for (const torch::Tensor& p : params) {
    const torch::Tensor& g = p.grad();
    if (!g.defined() || g.data_ptr<float>() != base + offset || !g.is_contiguous()) return false;
    offset += p.numel();
  }
  return offset + 1 == bucket_.numel();
}

void GradientGroup::make_bucket(const std::vector<torch::Tensor>& params) {
  torch::NoGradGuard no_grad;
  int64_t total = 0;
  for (const torch::Tensor& p : params) total += p.numel();
  bucket_ = torch::zeros({total + 1});
  int64_t offset = 0;
  for (const torch::Tensor& p : params) {
    const int64_t n = p.numel();
    torch::Tensor view = bucket_.slice(0, offset, offset + n).view_as(p);
    if (p.grad().defined()) view.copy_(p.grad());
    // Autograd accumulates into a defined gradient in place and zero_grad() zeroes it in place,
    // so from now on the backward pass writes straight into the bucket.
    p.mutable_grad() = view;
    offset += n;
  }
}

bool GradientGroup::zero_gradients() {
  if (!bucket_.defined()) return false;
  bucket_.zero_();
  return true;
}

std::string GradientGroup::sum_gradients(const std::vector<torch::Tensor>& params, float* loss) {
  if (!options_.enabled()) return "";
  if (!bucket_holds(params)) make_bucket(params);
  float* const loss_slot = bucket_.data_ptr<float>() + (bucket_.numel() - 1);
  *loss_slot = *loss;
  std::vector<torch::Tensor> flat{bucket_};
  try {
    impl_->group->allreduce(flat)->wait();
  } catch (const std::exception& e) {
    return failure("the gradient all-reduce failed", e);
  }
  *loss = *loss_slot;
  return "";
}

std::string GradientGroup::broadcast_from_rank0(const std::vector<torch::Tensor>& tensors) {
  if (!options_.enabled()) return "";
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> parts;
  parts.reserve(tensors.size());
  for (const torch::Tensor& t : tensors) parts.push_back(t.detach().reshape({-1}));
  std::vector<torch::Tensor> flat{torch::cat(parts)};
  try {
    impl_->group->broadcast(flat)->wait();
  } catch (const std::exception& e) {
    return failure("the parameter broadcast failed", e);
  }
  int64_t offset = 0;
  for (const torch::Tensor& t : tensors) {
    const int64_t n = t.numel();
    t.detach().copy_(flat[0].slice(0, offset, offset + n).view_as(t));
    offset += n;
  }
  return "";
}

std::string GradientGroup::check_same_on_every_rank(double value, const std::string& what) {
  if (!options_.enabled()) return "";
  std::vector<torch::Tensor> both{torch::tensor({value, -value}, torch::kFloat64)};
  c10d::AllreduceOptions max;
  max.reduceOp = c10d::ReduceOp::MAX;
  try {
    impl_->group->allreduce(both, max)->wait();
  } catch (const std::exception& e) {
    return failure("the consistency check failed", e);
  }
  const double highest = both[0][0].item<double>(), lowest = -both[0][1].item<double>();
  if (highest != lowest) {
    char range[64];
    std::snprintf(range, sizeof(range), "%.17g .. %.17g", lowest, highest);
    return "data-parallel rank " + std::to_string(options_.rank) + ": " + what + " differs between ranks (" +
           range + "): give every rank the same run directory";
  }
  return "";
}

}  // namespace xd::learn
