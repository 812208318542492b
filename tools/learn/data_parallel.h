// Data-parallel training over N processes (LibTorch's c10d: a TCPStore for the rendezvous,
// ProcessGroupGloo for the all-reduce). Torch-free options here; the group itself is in
// data_parallel_group.h (trainers only).
//
// Semantics (what makes N ranks equal one process on the same global batch):
//   - every rank draws the same global batch of `batch` rows from the same seeded generator and
//     computes the loss on its own disjoint shard, rows [rank * batch / N, (rank + 1) * batch / N);
//   - each shard's loss is its part of the global loss (the global normaliser, not the shard's),
//     so the sum of the ranks' gradients is the global batch's gradient: one all-reduce (sum) of
//     all gradients and the loss per step, then the same optimiser step on every rank;
//   - parameters start equal (rank 0's are broadcast after initialisation or resume), so the
//     ranks stay equal; only rank 0 prints progress and writes checkpoints and outputs.
// Results are deterministic for a given seed and world size; across world sizes they agree to
// float rounding (the sums are ordered differently).
//
// Failure: a rank that dies (or a broken connection) makes the others' next all-reduce fail,
// and the trainer returns an error naming the rank; a rank that never joins makes the others
// give up after `timeout_s`. Nothing hangs past that.
#pragma once
#include <cstdint>
#include <string>

namespace xd::learn {

struct DataParallelOptions {
  uint32_t world_size = 1;  // 1: a plain single-process run (no sockets)
  uint32_t rank = 0;        // 0 .. world_size - 1; rank 0 hosts the TCPStore
  std::string master_host = "127.0.0.1";
  uint16_t master_port = 29500;
  uint32_t timeout_s = 60;  // rendezvous and every collective

  bool enabled() const { return world_size > 1; }
  // Rows [*first, *first + *count) of a global batch of `batch` rows belong to this rank.
  void shard(uint32_t batch, uint32_t* first, uint32_t* count) const {
    const uint64_t lo = uint64_t{rank} * batch / world_size;
    const uint64_t hi = uint64_t{rank + 1} * batch / world_size;
    *first = static_cast<uint32_t>(lo);
    *count = static_cast<uint32_t>(hi - lo);
  }
};

// "" when the options are consistent (rank < world_size, world_size <= 256, a host, port > 0,
// timeout > 0, batch >= world_size so that no shard is empty); else what is wrong.
std::string check_data_parallel(const DataParallelOptions& options, uint32_t batch);

}  // namespace xd::learn
