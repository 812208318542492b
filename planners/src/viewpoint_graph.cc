// The pack graph with a mission's viewpoints inserted (kNN in TDR space, links kept off the parts).
#include "xd/planners/viewpoint_graph.h"

#include <math.h>
#include <string.h>

#include "numeric.h"
#include "xd/planners/part_clearance.h"

namespace xd::planners {
namespace {

constexpr uint32_t kPositionDim = 3;
constexpr uint32_t kMaxLinkSamples = 4096;  // a link of up to ~120 m at the spacing

size_t bit_bytes(size_t bits) { return (bits + 7) / 8; }

}  // namespace

size_t ViewpointGraph::arena_bytes(const GraphView& base, const ViewpointGraphLimits& limits) {
  const size_t n = size_t{base.vertex_count} + limits.max_viewpoints;
  const size_t links = size_t{limits.max_viewpoints} * limits.max_link_k;
  const size_t entries = size_t{base.edge_count()} + 2 * links;
  const size_t padding = 10 * 16;
  return n * (size_t{base.state_dim} + base.embed_dim) * sizeof(float) + (n + 1) * sizeof(uint32_t) +
         entries * (sizeof(uint32_t) + sizeof(float)) + bit_bytes(entries) +
         size_t{limits.max_viewpoints} * sizeof(uint32_t) + size_t{base.vertex_count} * sizeof(uint32_t) +
         links * sizeof(Link) + padding;
}

Status ViewpointGraph::configure(const GraphView& base, const ViewpointGraphLimits& limits, Arena& arena) {
  configured_ = false;
  if (base.vertex_count == 0 || base.state_dim < kPositionDim || base.embed_dim == 0 ||
      limits.max_viewpoints == 0 || limits.max_viewpoints > kMaxMissionViewpoints || limits.max_link_k == 0 ||
      limits.max_link_k > kMaxViewpointLinkK || base.row_offsets.size() != size_t{base.vertex_count} + 1 ||
      base.costs.size() != base.neighbors.size() ||
      base.states.size() != size_t{base.vertex_count} * base.state_dim ||
      base.embeddings.size() != size_t{base.vertex_count} * base.embed_dim) {
    return Status::kInvalidArgument;
  }
  const size_t n = size_t{base.vertex_count} + limits.max_viewpoints;
  const size_t links = size_t{limits.max_viewpoints} * limits.max_link_k;
  const size_t entries = size_t{base.edge_count()} + 2 * links;
  if (entries > UINT32_MAX) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(arena.persistent_array(n * base.state_dim, &states_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n * base.embed_dim, &embeddings_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n + 1, &offsets_));
  XD_RETURN_IF_ERROR(arena.persistent_array(entries, &neighbors_));
  XD_RETURN_IF_ERROR(arena.persistent_array(entries, &costs_));
  XD_RETURN_IF_ERROR(arena.persistent_array(bit_bytes(entries), &blocked_storage_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_viewpoints, &link_count_));
  XD_RETURN_IF_ERROR(arena.persistent_array(base.vertex_count, &fill_));
  XD_RETURN_IF_ERROR(arena.persistent_array(links, &links_));
  base_ = base;
  limits_ = limits;
  // The base states and embeddings never change: copied once.
  memcpy(states_.data(), base.states.data(), base.states.size_bytes());
  memcpy(embeddings_.data(), base.embeddings.data(), base.embeddings.size_bytes());
  use_base(Span<const uint8_t>());
  configured_ = true;
  return Status::kOk;
}

void ViewpointGraph::use_base(Span<const uint8_t> base_blocked) {
  graph_ = base_;
  blocked_ = base_blocked;
}

CostGraph ViewpointGraph::cost_graph() const {
  return CostGraph{graph_.vertex_count, graph_.row_offsets, graph_.neighbors, graph_.costs, blocked_};
}

// The k nearest base vertices within max_cost, ascending by (cost, id): RouteSearch's insertion.
uint32_t ViewpointGraph::nearest(const float* embedding, uint32_t k, float max_cost, Link* out) const {
  uint32_t count = 0;
  for (uint32_t v = 0; v < base_.vertex_count; ++v) {
    const float d = detail::euclidean_distance(embedding, base_.embedding(v), base_.embed_dim);
    if (!(d <= max_cost)) continue;
    if (count == k && !(d < out[count - 1].cost)) continue;
    uint32_t slot = count < k ? count++ : k - 1;
    while (slot > 0 && d < out[slot - 1].cost) {
      out[slot] = out[slot - 1];
      --slot;
    }
    out[slot] = Link{v, d};
  }
  return count;
}

bool ViewpointGraph::link_clear(const float* a, const float* b, const InspectionMission& mission) const {
  if (mission.part_count == 0) return true;
  const float length = detail::euclidean_distance(a, b, kPositionDim);
  const float pieces = ceilf(length / kLinkSampleSpacingM);
  if (!(pieces < static_cast<float>(kMaxLinkSamples))) return false;  // absurdly long: refuse it
  const uint32_t samples = static_cast<uint32_t>(pieces) + 1;
  for (uint32_t i = 0; i < samples; ++i) {
    const float t = samples == 1 ? 0.0f : static_cast<float>(i) / static_cast<float>(samples - 1);
    const float p[kPositionDim] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]),
                                   a[2] + t * (b[2] - a[2])};
    if (!check_part_clearance(p, 1, kPositionDim, mission.part_boxes, mission.clearance_m).ok) return false;
  }
  return true;
}

Status ViewpointGraph::build(Planner& planner, const InspectionMission& mission,
                             Span<const uint8_t> base_blocked, const Budget& budget,
                             ViewpointGraphStats* stats) {
  if (!configured_) return Status::kNotConfigured;
  if (stats == nullptr || mission.vertex_count != base_.vertex_count ||
      (!base_blocked.empty() && base_blocked.size() != bit_bytes(base_.edge_count())) ||
      planner.pack().graph().vertex_count != base_.vertex_count ||
      planner.pack().graph().embed_dim != base_.embed_dim ||
      planner.pack().meta().state_dim != base_.state_dim) {
    return Status::kInvalidArgument;
  }
  *stats = ViewpointGraphStats{};
  use_base(base_blocked);
  const uint32_t m = mission.viewpoint_count;
  if (m == 0) return Status::kOk;
  if (m > limits_.max_viewpoints || mission.viewpoint_link_k > limits_.max_link_k)
    return Status::kCapacityExceeded;
  if (mission.viewpoint_positions_m.size() != size_t{m} * kPositionDim) return Status::kInvalidArgument;
  const uint32_t v_base = base_.vertex_count;
  const uint32_t sd = base_.state_dim, ed = base_.embed_dim, k = mission.viewpoint_link_k;
  BudgetMeter meter(budget);
  for (uint32_t v = 0; v < v_base; ++v) fill_[v] = 0;  // links into each base vertex
  for (uint32_t j = 0; j < m; ++j) {
    const Status stop = meter.poll();
    if (stop != Status::kOk) return stop;  // graph() is still the base graph
    float* state = states_.data() + (size_t{v_base} + j) * sd;
    for (uint32_t d = 0; d < sd; ++d)
      state[d] = d < kPositionDim ? mission.viewpoint_positions_m[size_t{j} * 3 + d] : 0.0f;
    float* z = embeddings_.data() + (size_t{v_base} + j) * ed;
    XD_RETURN_IF_ERROR(planner.embed_state(state, z));
    for (uint32_t i = 0; i < ed; ++i) {
      if (!detail::is_finite(z[i])) return Status::kInvalidArgument;
    }
    Link* mine = links_.data() + size_t{j} * limits_.max_link_k;
    const uint32_t found = nearest(z, k, mission.viewpoint_link_max_cost, mine);
    uint32_t kept = 0;
    for (uint32_t i = 0; i < found; ++i) {
      if (link_clear(state, base_.state(mine[i].vertex), mission)) {
        mine[kept++] = mine[i];
        ++fill_[mine[i].vertex];
      } else {
        ++stats->links_too_close;
      }
    }
    link_count_[j] = kept;
    stats->links += kept;
    stats->viewpoints_unlinked += kept == 0 ? 1 : 0;
  }
  // CSR: each base row keeps its edges (and their block bits), then its links to viewpoints in
  // viewpoint order; each viewpoint row lists its links by (cost, id).
  const uint32_t n = v_base + m;
  uint32_t e = 0;
  for (uint32_t v = 0; v < v_base; ++v) {
    offsets_[v] = e;
    e += (base_.row_offsets[v + 1] - base_.row_offsets[v]) + fill_[v];
  }
  for (uint32_t j = 0; j < m; ++j) {
    offsets_[v_base + j] = e;
    e += link_count_[j];
  }
  offsets_[n] = e;
  memset(blocked_storage_.data(), 0, bit_bytes(e));
  for (uint32_t v = 0; v < v_base; ++v) {
    uint32_t out = offsets_[v];
    for (uint32_t b = base_.row_offsets[v]; b < base_.row_offsets[v + 1]; ++b, ++out) {
      neighbors_[out] = base_.neighbors[b];
      costs_[out] = base_.costs[b];
      if (!base_blocked.empty() && ((base_blocked[b >> 3] >> (b & 7u)) & 1u) != 0) {
        blocked_storage_[out >> 3] = static_cast<uint8_t>(blocked_storage_[out >> 3] | (1u << (out & 7u)));
      }
    }
    fill_[v] = out;  // next free slot of row v
  }
  for (uint32_t j = 0; j < m; ++j) {
    const Link* mine = links_.data() + size_t{j} * limits_.max_link_k;
    uint32_t out = offsets_[v_base + j];
    for (uint32_t i = 0; i < link_count_[j]; ++i, ++out) {
      neighbors_[out] = mine[i].vertex;
      costs_[out] = mine[i].cost;
      const uint32_t back = fill_[mine[i].vertex]++;
      neighbors_[back] = v_base + j;
      costs_[back] = mine[i].cost;
    }
  }
  graph_.vertex_count = n;
  graph_.states = Span<const float>(states_.data(), size_t{n} * sd);
  graph_.embeddings = Span<const float>(embeddings_.data(), size_t{n} * ed);
  graph_.row_offsets = Span<const uint32_t>(offsets_.data(), size_t{n} + 1);
  graph_.neighbors = Span<const uint32_t>(neighbors_.data(), e);
  graph_.costs = Span<const float>(costs_.data(), e);
  blocked_ = Span<const uint8_t>(blocked_storage_.data(), bit_bytes(e));
  stats->viewpoints = m;
  return Status::kOk;
}

}  // namespace xd::planners
