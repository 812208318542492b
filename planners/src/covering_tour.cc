// The onboard covering-tour solver: greedy construction, then 2-opt, Or-opt, drops and swaps.
#include "xd/planners/covering_tour.h"

#include <math.h>
#include <string.h>

namespace xd::planners {
namespace {

constexpr uint32_t kNone = 0xFFFFFFFFu;
constexpr float kInfinity = INFINITY;

// A move must beat the current tour by this fraction (plus an absolute floor) to count, so that
// float rounding in nominally symmetric distances cannot make the local search cycle.
float improvement_threshold(float cost) { return 1e-6f * (1.0f + cost); }

// A 64-bit mix (splitmix64's finalizer) of one directed edge and its cost bits.
uint64_t edge_hash(uint32_t from, uint32_t to, float cost) {
  uint32_t bits = 0;
  memcpy(&bits, &cost, sizeof bits);
  uint64_t x = ((uint64_t{from} << 32) | to) ^ (uint64_t{bits} * 0x9e3779b97f4a7c15ull);
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

const char* tour_outcome_name(TourOutcome outcome) {
  switch (outcome) {
    case TourOutcome::kLocalOptimum: return "local_optimum";
    case TourOutcome::kBudgetStopped: return "budget_stopped";
    case TourOutcome::kIncomplete: return "incomplete";
  }
  return "unknown";
}

Status validate_cost_graph(const CostGraph& g) {
  if (g.vertex_count == 0 || g.row_offsets.size() != static_cast<size_t>(g.vertex_count) + 1 ||
      g.costs.size() != g.neighbors.size() || g.row_offsets[0] != 0 ||
      g.row_offsets[g.vertex_count] != g.neighbors.size() ||
      (!g.blocked.empty() && g.blocked.size() != (g.neighbors.size() + 7) / 8)) {
    return Status::kInvalidArgument;
  }
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    if (g.row_offsets[v] > g.row_offsets[v + 1]) return Status::kInvalidArgument;
  }
  double cost_sum = 0.0;
  for (size_t e = 0; e < g.neighbors.size(); ++e) {
    if (g.neighbors[e] >= g.vertex_count || !(g.costs[e] >= 0.0f && g.costs[e] < kInfinity)) {
      return Status::kInvalidArgument;
    }
    cost_sum += static_cast<double>(g.costs[e]);
  }
  if (!(cost_sum <= kMaxCostSum)) return Status::kInvalidArgument;
  // Symmetric: the usable edges as (from, to, cost) are the same multiset as (to, from, cost).
  // Equal multisets give equal wrapping sums of a hash; an edge stored, blocked or costed in
  // one direction only gives different sums (unless the 64-bit sums collide). A one-way edge
  // made the tour's legs inconsistent: a stop that cannot reach the next one, a local search
  // whose "improvements" never end.
  uint64_t forward = 0, backward = 0;
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) {
      if (!g.usable(e)) continue;
      forward += edge_hash(v, g.neighbors[e], g.costs[e]);
      backward += edge_hash(g.neighbors[e], v, g.costs[e]);
    }
  }
  return forward == backward ? Status::kOk : Status::kInvalidArgument;
}

Status validate_vertex_groups(const VertexGroups& groups, uint32_t vertex_count) {
  if (groups.offsets.size() != static_cast<size_t>(groups.group_count) + 1 || groups.offsets[0] != 0 ||
      groups.offsets[groups.group_count] != groups.members.size()) {
    return Status::kInvalidArgument;
  }
  for (uint32_t g = 0; g < groups.group_count; ++g) {
    if (groups.offsets[g] > groups.offsets[g + 1]) return Status::kInvalidArgument;
  }
  for (uint32_t m : groups.members) {
    if (m >= vertex_count) return Status::kInvalidArgument;
  }
  return Status::kOk;
}

size_t CoveringTourSolver::arena_bytes(const TourLimits& l) {
  const size_t rows = 2 * static_cast<size_t>(l.max_groups) + 3, v = l.max_vertices, g = l.max_groups;
  return rows * v * (sizeof(float) + sizeof(uint32_t)) + (v + 1) * 4 +
         static_cast<size_t>(l.max_members) * 4 + g * 4 + g + (g + 1) * 16 + rows * 8 +
         static_cast<size_t>(l.max_walk_vertices) * 8 + v * 4 +
         IndexedMinHeap<float>::required_bytes(l.max_vertices) + 16 * 16;
}

Status CoveringTourSolver::configure(const TourLimits& limits, Arena& arena) {
  if (limits.max_vertices == 0 || limits.max_groups == 0 || limits.max_members == 0 ||
      limits.max_walk_vertices < 2 || limits.max_groups > (1u << 20) || limits.max_vertices > (1u << 26)) {
    return Status::kInvalidArgument;
  }
  configured_ = false;
  limits_ = limits;
  rows_ = 2 * limits.max_groups + 3;  // the current tour, the best tour, one spare
  const size_t v = limits.max_vertices;
  XD_RETURN_IF_ERROR(arena.persistent_array(static_cast<size_t>(rows_) * v, &dist_));
  XD_RETURN_IF_ERROR(arena.persistent_array(static_cast<size_t>(rows_) * v, &parent_));
  XD_RETURN_IF_ERROR(arena.persistent_array(v + 1, &vg_offsets_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_members, &vg_groups_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_groups, &cover_count_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_groups, &unreachable_));
  XD_RETURN_IF_ERROR(arena.persistent_array(static_cast<size_t>(limits.max_groups) + 1, &stop_vertex_));
  XD_RETURN_IF_ERROR(arena.persistent_array(static_cast<size_t>(limits.max_groups) + 1, &stop_slot_));
  XD_RETURN_IF_ERROR(arena.persistent_array(rows_, &free_slots_));
  XD_RETURN_IF_ERROR(arena.persistent_array(rows_, &slot_refs_));
  XD_RETURN_IF_ERROR(arena.persistent_array(static_cast<size_t>(limits.max_groups) + 1, &best_vertex_));
  XD_RETURN_IF_ERROR(arena.persistent_array(static_cast<size_t>(limits.max_groups) + 1, &best_slot_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_walk_vertices, &walk_));
  XD_RETURN_IF_ERROR(arena.persistent_array(limits.max_walk_vertices, &walk_cost_));
  XD_RETURN_IF_ERROR(arena.persistent_array(v, &path_scratch_));
  XD_RETURN_IF_ERROR(heap_.configure(arena, limits.max_vertices));
  configured_ = true;
  return Status::kOk;
}

float CoveringTourSolver::dist(uint32_t stop_pos, uint32_t vertex) const {
  return dist_.data()[static_cast<size_t>(stop_slot_[stop_pos]) * limits_.max_vertices + vertex];
}

float CoveringTourSolver::leg(uint32_t a, uint32_t b) const { return dist(a, stop_vertex_[b]); }

float CoveringTourSolver::tour_cost() const {
  float cost = 0.0f;
  for (uint32_t k = 0; k < stop_count_; ++k) cost += leg(k, next_pos(k));
  return cost;
}

void CoveringTourSolver::dijkstra(uint32_t source, uint32_t slot) {
  ++dijkstra_runs_;
  float* d = dist_.data() + static_cast<size_t>(slot) * limits_.max_vertices;
  uint32_t* parent = parent_.data() + static_cast<size_t>(slot) * limits_.max_vertices;
  for (uint32_t v = 0; v < graph_.vertex_count; ++v) {
    d[v] = kInfinity;
    parent[v] = kNone;
  }
  heap_.clear();
  d[source] = 0.0f;
  (void)heap_.push(source, 0.0f);
  const uint32_t* offsets = graph_.row_offsets.data();
  const uint32_t* nbr = graph_.neighbors.data();
  const float* cost = graph_.costs.data();
  uint32_t v = 0;
  float dv = 0.0f;
  while (heap_.pop_min(&v, &dv) == Status::kOk) {
    for (uint32_t e = offsets[v]; e < offsets[v + 1]; ++e) {
      if (!graph_.usable(e)) continue;
      const uint32_t w = nbr[e];
      const float candidate = dv + cost[e];
      if (candidate < d[w]) {
        d[w] = candidate;
        parent[w] = v;
        heap_.push_or_decrease(w, candidate);
      }
    }
  }
}

bool CoveringTourSolver::covers(uint32_t vertex, uint32_t group) const {
  for (uint32_t k = vg_offsets_[vertex]; k < vg_offsets_[vertex + 1]; ++k) {
    if (vg_groups_[k] == group) return true;
  }
  return false;
}

void CoveringTourSolver::add_cover(uint32_t vertex, int delta) {
  for (uint32_t k = vg_offsets_[vertex]; k < vg_offsets_[vertex + 1]; ++k) {
    cover_count_[vg_groups_[k]] += static_cast<uint32_t>(delta);
  }
}

bool CoveringTourSolver::construct(BudgetMeter& meter) {
  for (;;) {
    const uint32_t cur = stop_count_ - 1;
    uint32_t best = kNone;
    float best_score = kInfinity;
    for (uint32_t g = 0; g < groups_.group_count; ++g) {
      if (cover_count_[g] != 0 || unreachable_[g]) continue;
      for (uint32_t m = groups_.offsets[g]; m < groups_.offsets[g + 1]; ++m) {
        const uint32_t w = groups_.members[m];
        const float d = dist(cur, w);
        if (!(d < kInfinity)) continue;
        uint32_t gained = 0;
        for (uint32_t k = vg_offsets_[w]; k < vg_offsets_[w + 1]; ++k) {
          gained += (cover_count_[vg_groups_[k]] == 0 && !unreachable_[vg_groups_[k]]) ? 1u : 0u;
        }
        const float score = d / static_cast<float>(gained);
        if (score < best_score || (score == best_score && w < best)) {
          best_score = score;
          best = w;
        }
      }
    }
    if (best == kNone) return true;  // every reachable group is covered
    if (meter.poll() != Status::kOk) return false;
    const uint32_t slot = acquire_slot();
    stop_vertex_[stop_count_] = best;
    stop_slot_[stop_count_] = slot;
    ++stop_count_;
    dijkstra(best, slot);
    add_cover(best, +1);
  }
}

uint32_t CoveringTourSolver::acquire_slot() {
  const uint32_t slot = free_slots_[--free_slot_count_];  // never empty: see rows_
  slot_refs_[slot] = 1;
  return slot;
}

void CoveringTourSolver::release_slot(uint32_t slot) {
  if (--slot_refs_[slot] == 0) free_slots_[free_slot_count_++] = slot;
}

void CoveringTourSolver::erase_stop(uint32_t pos) {
  for (uint32_t k = pos; k + 1 < stop_count_; ++k) {
    stop_vertex_[k] = stop_vertex_[k + 1];
    stop_slot_[k] = stop_slot_[k + 1];
  }
  --stop_count_;
}

void CoveringTourSolver::insert_stop_after(uint32_t after, uint32_t vertex, uint32_t slot) {
  for (uint32_t k = stop_count_; k > after + 1; --k) {
    stop_vertex_[k] = stop_vertex_[k - 1];
    stop_slot_[k] = stop_slot_[k - 1];
  }
  stop_vertex_[after + 1] = vertex;
  stop_slot_[after + 1] = slot;
  ++stop_count_;
}

void CoveringTourSolver::save_best() {
  for (uint32_t k = 0; k < best_count_; ++k) release_slot(best_slot_[k]);
  best_count_ = stop_count_;
  for (uint32_t k = 0; k < stop_count_; ++k) {
    best_vertex_[k] = stop_vertex_[k];
    best_slot_[k] = stop_slot_[k];
    ++slot_refs_[stop_slot_[k]];
  }
  best_cost_ = tour_cost();
}

void CoveringTourSolver::restore_best() {
  for (uint32_t k = 0; k < stop_count_; ++k) {
    add_cover(stop_vertex_[k], -1);
    release_slot(stop_slot_[k]);
  }
  stop_count_ = best_count_;
  for (uint32_t k = 0; k < best_count_; ++k) {
    stop_vertex_[k] = best_vertex_[k];
    stop_slot_[k] = best_slot_[k];
    ++slot_refs_[best_slot_[k]];
    add_cover(best_vertex_[k], +1);
  }
}

void CoveringTourSolver::ruin(Pcg32& rng) {
  const uint32_t pos = 1 + rng.bounded(stop_count_ - 1);
  uint32_t len = 1 + rng.bounded(3);
  if (len > stop_count_ - pos) len = stop_count_ - pos;
  for (uint32_t k = 0; k < len; ++k) {
    add_cover(stop_vertex_[pos], -1);
    release_slot(stop_slot_[pos]);
    erase_stop(pos);
  }
}

bool CoveringTourSolver::recreate(BudgetMeter& meter) {
  for (;;) {
    uint32_t best = kNone, best_after = 0;
    float best_score = kInfinity;
    for (uint32_t g = 0; g < groups_.group_count; ++g) {
      if (cover_count_[g] != 0 || unreachable_[g]) continue;
      for (uint32_t m = groups_.offsets[g]; m < groups_.offsets[g + 1]; ++m) {
        const uint32_t w = groups_.members[m];
        uint32_t gained = 0;
        for (uint32_t k = vg_offsets_[w]; k < vg_offsets_[w + 1]; ++k) {
          gained += (cover_count_[vg_groups_[k]] == 0 && !unreachable_[vg_groups_[k]]) ? 1u : 0u;
        }
        for (uint32_t a = 0; a < stop_count_; ++a) {
          const uint32_t b = next_pos(a);
          const float score = (dist(a, w) + dist(b, w) - leg(a, b)) / static_cast<float>(gained);
          if (score < best_score || (score == best_score && w < best)) {
            best_score = score;
            best = w;
            best_after = a;
          }
        }
      }
    }
    if (best == kNone) return true;
    if (meter.poll() != Status::kOk) return false;
    const uint32_t slot = acquire_slot();
    dijkstra(best, slot);
    insert_stop_after(best_after, best, slot);
    add_cover(best, +1);
  }
}

bool CoveringTourSolver::local_search(BudgetMeter& meter) {
  for (;;) {
    bool improved = drop_redundant();
    improved = two_opt(meter) || improved;
    improved = or_opt(meter) || improved;
    improved = relocate_in_groups(meter) || improved;
    if (meter.stop_reason() != Status::kOk) return false;
    if (!improved) return true;
  }
}

bool CoveringTourSolver::drop_redundant() {
  bool changed = false;
  for (uint32_t pos = 1; pos < stop_count_;) {
    const uint32_t v = stop_vertex_[pos];
    bool redundant = true;
    for (uint32_t k = vg_offsets_[v]; k < vg_offsets_[v + 1] && redundant; ++k) {
      redundant = cover_count_[vg_groups_[k]] >= 2;
    }
    if (!redundant) {
      ++pos;
      continue;
    }
    add_cover(v, -1);
    release_slot(stop_slot_[pos]);
    erase_stop(pos);
    ++improving_moves_;
    changed = true;
  }
  return changed;
}

bool CoveringTourSolver::two_opt(BudgetMeter& meter) {
  bool changed = false;
  const float eps = improvement_threshold(tour_cost());
  for (uint32_t i = 1; i + 1 < stop_count_; ++i) {
    if (meter.poll() != Status::kOk) return changed;
    for (uint32_t j = i + 1; j < stop_count_; ++j) {
      const float delta = leg(i - 1, j) + leg(i, next_pos(j)) - leg(i - 1, i) - leg(j, next_pos(j));
      if (delta < -eps) {
        for (uint32_t a = i, b = j; a < b; ++a, --b) {
          const uint32_t tv = stop_vertex_[a], ts = stop_slot_[a];
          stop_vertex_[a] = stop_vertex_[b];
          stop_slot_[a] = stop_slot_[b];
          stop_vertex_[b] = tv;
          stop_slot_[b] = ts;
        }
        ++improving_moves_;
        changed = true;
      }
    }
  }
  return changed;
}

bool CoveringTourSolver::or_opt(BudgetMeter& meter) {
  bool changed = false;
  const float eps = improvement_threshold(tour_cost());
  for (uint32_t len = 1; len <= 3; ++len) {
    for (uint32_t i = 1; i + len <= stop_count_; ++i) {
      if (meter.poll() != Status::kOk) return changed;
      const uint32_t last = i + len - 1;
      const float gain = leg(i - 1, i) + leg(last, next_pos(last)) - leg(i - 1, next_pos(last));
      float best_delta = -eps;
      uint32_t best_p = kNone;
      bool best_reversed = false;
      for (uint32_t p = 0; p < stop_count_; ++p) {
        if ((p >= i - 1 && p <= last)) continue;  // inside the segment or its current place
        const uint32_t q = next_pos(p);
        const float base = leg(p, q);
        const float forward = dist(p, stop_vertex_[i]) + dist(last, stop_vertex_[q]) - base - gain;
        const float reversed = dist(p, stop_vertex_[last]) + dist(i, stop_vertex_[q]) - base - gain;
        if (forward < best_delta) {
          best_delta = forward;
          best_p = p;
          best_reversed = false;
        }
        if (reversed < best_delta) {
          best_delta = reversed;
          best_p = p;
          best_reversed = true;
        }
      }
      if (best_p == kNone) continue;
      uint32_t seg_v[3], seg_s[3];
      for (uint32_t k = 0; k < len; ++k) {
        const uint32_t from = best_reversed ? last - k : i + k;
        seg_v[k] = stop_vertex_[from];
        seg_s[k] = stop_slot_[from];
      }
      for (uint32_t k = i; k + len < stop_count_; ++k) {
        stop_vertex_[k] = stop_vertex_[k + len];
        stop_slot_[k] = stop_slot_[k + len];
      }
      const uint32_t n = stop_count_ - len;
      const uint32_t at = (best_p > last ? best_p - len : best_p) + 1;  // insert after p
      for (uint32_t k = n; k > at; --k) {
        stop_vertex_[k + len - 1] = stop_vertex_[k - 1];
        stop_slot_[k + len - 1] = stop_slot_[k - 1];
      }
      for (uint32_t k = 0; k < len; ++k) {
        stop_vertex_[at + k] = seg_v[k];
        stop_slot_[at + k] = seg_s[k];
      }
      ++improving_moves_;
      changed = true;
    }
  }
  return changed;
}

bool CoveringTourSolver::relocate_in_groups(BudgetMeter& meter) {
  bool changed = false;
  const float eps = improvement_threshold(tour_cost());
  for (uint32_t pos = 1; pos < stop_count_; ++pos) {
    if (meter.poll() != Status::kOk) return changed;
    const uint32_t v = stop_vertex_[pos];
    const uint32_t prev = pos - 1, next = next_pos(pos);
    uint32_t first_sole = kNone;
    for (uint32_t k = vg_offsets_[v]; k < vg_offsets_[v + 1] && first_sole == kNone; ++k) {
      if (cover_count_[vg_groups_[k]] == 1) first_sole = vg_groups_[k];
    }
    if (first_sole == kNone) continue;  // redundant: drop_redundant() removes it
    const float removal_gain = leg(prev, pos) + leg(pos, next) - leg(prev, next);
    float best_delta = -eps;
    uint32_t best = kNone, best_after = kNone;
    for (uint32_t m = groups_.offsets[first_sole]; m < groups_.offsets[first_sole + 1]; ++m) {
      const uint32_t w = groups_.members[m];
      bool keeps_all = w == v;
      if (!keeps_all) {
        keeps_all = true;
        for (uint32_t k = vg_offsets_[v]; k < vg_offsets_[v + 1] && keeps_all; ++k) {
          keeps_all = cover_count_[vg_groups_[k]] != 1 || covers(w, vg_groups_[k]);
        }
      }
      if (!keeps_all || !(dist(prev, w) < kInfinity)) continue;
      // Cheapest place for w in the tour without `pos`: between a and its successor b.
      for (uint32_t a = 0; a < stop_count_; ++a) {
        if (a == pos) continue;
        const uint32_t b = a == prev ? next : next_pos(a);
        const float base = a == prev ? leg(prev, next) : leg(a, b);
        const float delta = dist(a, w) + dist(b, w) - base - removal_gain;
        if (delta < best_delta) {
          best_delta = delta;
          best = w;
          best_after = a;
        }
      }
    }
    if (best == kNone) continue;
    uint32_t slot = stop_slot_[pos];
    if (best != v) {
      if (meter.poll() != Status::kOk) return changed;
      slot = acquire_slot();
      dijkstra(best, slot);
      release_slot(stop_slot_[pos]);
      add_cover(v, -1);
      add_cover(best, +1);
    }
    erase_stop(pos);
    insert_stop_after(best_after > pos ? best_after - 1 : best_after, best, slot);
    ++improving_moves_;
    changed = true;
  }
  return changed;
}

Status CoveringTourSolver::expand_walk(TourResult* result) {
  uint32_t n = 1;
  walk_[0] = stop_vertex_[0];
  walk_cost_[0] = 0.0f;
  for (uint32_t k = 0; stop_count_ > 1 && k < stop_count_; ++k) {
    const uint32_t to = stop_vertex_[next_pos(k)];
    const size_t row = static_cast<size_t>(stop_slot_[k]) * limits_.max_vertices;
    // Reachable from the root but not from this stop: a one-way edge that the symmetry check
    // of validate_cost_graph missed (a hash collision); there is no parent chain to follow.
    if (!(dist_.data()[row + to] < kInfinity)) return Status::kInvalidArgument;
    uint32_t len = 0;
    for (uint32_t x = to; x != stop_vertex_[k]; x = parent_.data()[row + x]) path_scratch_[len++] = x;
    if (n + len > limits_.max_walk_vertices) return Status::kCapacityExceeded;
    const float base = walk_cost_[n - 1];
    for (uint32_t t = len; t > 0; --t) {
      walk_[n] = path_scratch_[t - 1];
      walk_cost_[n] = base + dist_.data()[row + walk_[n]];
      ++n;
    }
  }
  result->stops = Span<const uint32_t>(stop_vertex_.data(), stop_count_);
  result->walk = Span<const uint32_t>(walk_.data(), n);
  result->cumulative_cost = Span<const float>(walk_cost_.data(), n);
  result->cost = walk_cost_[n - 1];
  return Status::kOk;
}

Status CoveringTourSolver::solve(const CostGraph& graph, const VertexGroups& groups, uint32_t root,
                                 const Budget& budget, TourResult* result, const TourOptions& options) {
  if (!configured_) return Status::kNotConfigured;
  if (result == nullptr) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(validate_cost_graph(graph));
  XD_RETURN_IF_ERROR(validate_vertex_groups(groups, graph.vertex_count));
  if (graph.vertex_count > limits_.max_vertices || groups.group_count > limits_.max_groups ||
      groups.members.size() > limits_.max_members) {
    return Status::kCapacityExceeded;
  }
  if (root >= graph.vertex_count) return Status::kOutOfRange;
  graph_ = graph;
  groups_ = groups;
  dijkstra_runs_ = 0;
  improving_moves_ = 0;
  // The groups of every vertex (reverse CSR), each group once per vertex.
  uint32_t* last_group = path_scratch_.data();
  for (uint32_t v = 0; v <= graph.vertex_count; ++v) vg_offsets_[v] = 0;
  for (uint32_t v = 0; v < graph.vertex_count; ++v) last_group[v] = kNone;
  for (uint32_t g = 0; g < groups.group_count; ++g) {
    for (uint32_t m = groups.offsets[g]; m < groups.offsets[g + 1]; ++m) {
      const uint32_t v = groups.members[m];
      if (last_group[v] != g) ++vg_offsets_[v + 1];
      last_group[v] = g;
    }
  }
  for (uint32_t v = 0; v < graph.vertex_count; ++v) {
    vg_offsets_[v + 1] += vg_offsets_[v];
    last_group[v] = kNone;
  }
  for (uint32_t k = 0; k < vg_offsets_[graph.vertex_count]; ++k) vg_groups_[k] = kNone;
  for (uint32_t g = 0; g < groups.group_count; ++g) {
    for (uint32_t m = groups.offsets[g]; m < groups.offsets[g + 1]; ++m) {
      const uint32_t v = groups.members[m];
      if (last_group[v] == g) continue;
      last_group[v] = g;
      uint32_t k = vg_offsets_[v];  // the next free entry of v: at most its group count away
      while (vg_groups_[k] != kNone) ++k;
      vg_groups_[k] = g;
    }
  }
  for (uint32_t g = 0; g < groups.group_count; ++g) {
    cover_count_[g] = 0;
    unreachable_[g] = 0;
  }
  free_slot_count_ = 0;
  for (uint32_t s = rows_; s > 0; --s) {
    free_slots_[free_slot_count_++] = s - 1;
    slot_refs_[s - 1] = 0;
  }
  best_count_ = 0;
  BudgetMeter meter(budget);
  *result = TourResult{};
  result->groups_total = groups.group_count;
  stop_vertex_[0] = root;
  stop_slot_[0] = acquire_slot();
  stop_count_ = 1;
  bool complete = false;
  if (meter.poll() == Status::kOk) {
    dijkstra(root, stop_slot_[0]);
    for (uint32_t g = 0; g < groups.group_count; ++g) {
      bool reachable = false;
      for (uint32_t m = groups.offsets[g]; m < groups.offsets[g + 1] && !reachable; ++m) {
        reachable = dist(0, groups.members[m]) < kInfinity;
      }
      unreachable_[g] = reachable ? 0 : 1;
      result->groups_unreachable += reachable ? 0 : 1;
    }
    add_cover(root, +1);
    complete = construct(meter);
  } else {
    add_cover(root, +1);
  }
  if (complete) {
    result->outcome = TourOutcome::kBudgetStopped;
    if (local_search(meter)) {
      // Ruin and recreate from the best tour while rounds and budget last; the tour held at
      // the end is always the best one found.
      save_best();
      Pcg32 rng(options.seed, 0x70a);
      uint32_t round = 0;
      for (; round < options.perturbation_rounds && stop_count_ > 1; ++round) {
        if (meter.poll() != Status::kOk) break;
        ruin(rng);
        if (recreate(meter) && local_search(meter) &&
            tour_cost() < best_cost_ - improvement_threshold(best_cost_)) {
          save_best();
          ++result->improving_rounds;
        } else {
          restore_best();
        }
        if (meter.stop_reason() != Status::kOk) break;
      }
      result->perturbation_rounds = round;
      if (meter.stop_reason() == Status::kOk) result->outcome = TourOutcome::kLocalOptimum;
    }
  }
  for (uint32_t g = 0; g < groups.group_count; ++g) result->groups_covered += cover_count_[g] > 0 ? 1 : 0;
  result->dijkstra_runs = dijkstra_runs_;
  result->improving_moves = improving_moves_;
  result->budget_stop = meter.stop_reason();
  return expand_walk(result);
}

}  // namespace xd::planners
