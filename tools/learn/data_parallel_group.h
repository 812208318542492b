// The c10d process group behind DataParallelOptions (data_parallel.h). Includes LibTorch:
// only the trainers use it. Host only; allocates.
#pragma once
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "data_parallel.h"

namespace xd::learn {

class GradientGroup {
 public:
  // Joins the group (rank 0 starts the TCPStore and waits for the others, at most timeout_s).
  // world_size 1 gives a group whose calls do nothing. Error: a message, *out untouched.
  static std::string open(const DataParallelOptions& options, std::unique_ptr<GradientGroup>* out);
  ~GradientGroup();

  const DataParallelOptions& options() const { return options_; }

  // Sums every rank's gradients of `params` (in place) and *loss over the ranks: one
  // all-reduce of one flat buffer. The first call (or one with other parameters) moves the
  // gradients into that buffer (each p.grad() becomes a view of it, which the optimiser's
  // zero_grad and the backward pass keep), so later steps copy nothing. Error: a message naming
  // this rank (a peer died, timeout).
  std::string sum_gradients(const std::vector<torch::Tensor>& params, float* loss);

  // Zeroes the gradients in the buffer of sum_gradients; false (nothing done) before its first
  // call. Use it instead of the optimiser's zero_grad(), which cannot detach views in place.
  bool zero_gradients();

  // Copies rank 0's values of `tensors` to every rank (in place).
  std::string broadcast_from_rank0(const std::vector<torch::Tensor>& tensors);

  // "" when `value` is the same on every rank (e.g. the step a resumed run continues from);
  // else an error naming `what`. One all-reduce (max of value and of -value).
  std::string check_same_on_every_rank(double value, const std::string& what);

 private:
  explicit GradientGroup(const DataParallelOptions& options);
  std::string failure(const std::string& what, const std::exception& e) const;
  bool bucket_holds(const std::vector<torch::Tensor>& params) const;
  void make_bucket(const std::vector<torch::Tensor>& params);

  DataParallelOptions options_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  torch::Tensor bucket_;  // every gradient, then the loss: what the all-reduce sums
};

}  // namespace xd::learn
