#include "xd/planners/edge_blocks.h"

#include <string.h>

#include "numeric.h"

namespace xd::planners {

size_t EdgeBlocks::arena_bytes(uint32_t edge_count) { return (size_t{edge_count} + 7) / 8 + 16; }

Status EdgeBlocks::configure(const GraphView& graph, Arena& arena) {
  configured_ = false;
  if (graph.state_dim == 0 || graph.state_dim > kMaxStateDim ||
      graph.states.size() != size_t{graph.vertex_count} * graph.state_dim ||
      graph.row_offsets.size() != size_t{graph.vertex_count} + 1) {
    return Status::kInvalidArgument;
  }
  graph_ = graph;
  XD_RETURN_IF_ERROR(arena.persistent_array((size_t{graph.edge_count()} + 7) / 8, &bits_));
  configured_ = true;
  clear();
  return Status::kOk;
}

void EdgeBlocks::clear() {
  if (!configured_) return;
  if (!bits_.empty()) memset(bits_.data(), 0, bits_.size());
  count_ = 0;
  edges_blocked_ = 0;
}

bool EdgeBlocks::within(const float* x, const float* centre, float radius) const {
  return detail::euclidean_distance(x, centre, graph_.state_dim) <= radius;
}

Status EdgeBlocks::block(const float* a, const float* b, float radius, uint32_t* edges_blocked) {
  if (edges_blocked != nullptr) *edges_blocked = 0;
  if (!configured_) return Status::kNotConfigured;
  if (a == nullptr || b == nullptr || !detail::is_finite(radius) || !(radius > 0.0f))
    return Status::kInvalidArgument;
  const uint32_t dim = graph_.state_dim;
  for (uint32_t i = 0; i < dim; ++i) {
    if (!detail::is_finite(a[i]) || !detail::is_finite(b[i])) return Status::kInvalidArgument;
  }
  // At most half the distance: the balls never overlap, so an edge or link with both ends in
  // one region is never blocked (a short edge near the vehicle would otherwise cut it off).
  const float half_m = 0.5f * detail::euclidean_distance(a, b, dim);
  if (!(half_m > 0.0f)) return Status::kInvalidArgument;
  if (radius > half_m) radius = half_m;
  if (count_ == kMaxBlocks) return Status::kCapacityExceeded;
  Pair& pair = pairs_[count_++];
  memcpy(pair.a, a, sizeof(float) * dim);
  memcpy(pair.b, b, sizeof(float) * dim);
  pair.radius = radius;
  // Edges are stored in both directions: visiting the tails in either ball covers both.
  uint32_t added = 0;
  for (uint32_t v = 0; v < graph_.vertex_count; ++v) {
    const bool in_a = within(graph_.state(v), a, radius);
    const bool in_b = within(graph_.state(v), b, radius);
    if (!in_a && !in_b) continue;
    for (uint32_t e = graph_.row_offsets[v]; e < graph_.row_offsets[v + 1]; ++e) {
      const float* head = graph_.state(graph_.neighbors[e]);
      if (!((in_a && within(head, b, radius)) || (in_b && within(head, a, radius)))) continue;
      uint8_t& byte = bits_[e >> 3];
      const uint8_t mask = static_cast<uint8_t>(1u << (e & 7u));
      if ((byte & mask) == 0) ++added;
      byte = static_cast<uint8_t>(byte | mask);
    }
  }
  edges_blocked_ += added;
  if (edges_blocked != nullptr) *edges_blocked = added;
  return Status::kOk;
}

bool EdgeBlocks::pair_blocked(const float* x, const float* y) const {
  for (uint32_t i = 0; i < count_; ++i) {
    const Pair& p = pairs_[i];
    if ((within(x, p.a, p.radius) && within(y, p.b, p.radius)) ||
        (within(x, p.b, p.radius) && within(y, p.a, p.radius))) {
      return true;
    }
  }
  return false;
}

bool EdgeBlocks::link_blocked(const float* state, uint32_t vertex) const {
  return count_ > 0 && pair_blocked(state, graph_.state(vertex));
}

}  // namespace xd::planners
