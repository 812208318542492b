#include "xd/planners/route_search.h"

#include "numeric.h"
#include "xd/rtcore/det_math.h"

namespace xd::planners {
namespace {

constexpr float kInfinity = 3.0e38f;

using detail::euclidean_distance;
using detail::is_finite;

}  // namespace

const char* search_outcome_name(SearchOutcome outcome) {
  switch (outcome) {
    case SearchOutcome::kExact: return "exact";
    case SearchOutcome::kApproximate: return "approximate";
    case SearchOutcome::kTimeout: return "timeout";
    case SearchOutcome::kUnreachable: return "unreachable";
    case SearchOutcome::kInvalidStart: return "invalid_start";
    case SearchOutcome::kInvalidGoal: return "invalid_goal";
  }
  return "unknown";
}

size_t RouteSearch::arena_bytes(uint32_t vertex_count, uint32_t max_link_k) {
  const size_t n = size_t{vertex_count} + 2;
  const size_t padding = 10 * 16;
  return n * (sizeof(float) + sizeof(uint32_t) + 1 + sizeof(uint32_t) + sizeof(float) + sizeof(float)) +
         size_t{vertex_count} * sizeof(float) + 2 * size_t{max_link_k} * sizeof(Link) +
         IndexedMinHeap<float>::required_bytes(static_cast<uint32_t>(n)) + padding;
}

Status RouteSearch::configure(const GraphView& graph, Arena& arena, uint32_t max_link_k) {
  configured_ = false;
  if (graph.vertex_count == 0 || graph.embed_dim == 0 || max_link_k == 0 || max_link_k > 256 ||
      graph.vertex_count > 0x7fffffffu || graph.embeddings.size() != size_t{graph.vertex_count} * graph.embed_dim ||
      graph.row_offsets.size() != size_t{graph.vertex_count} + 1 || graph.costs.size() != graph.neighbors.size()) {
    return Status::kInvalidArgument;
  }
  graph_ = graph;
  max_link_k_ = max_link_k;
  const uint32_t n = graph.vertex_count + 2;
  XD_RETURN_IF_ERROR(arena.persistent_array(n, &g_cost_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n, &parent_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n, &closed_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n, &h_cache_));
  XD_RETURN_IF_ERROR(arena.persistent_array(graph.vertex_count, &goal_link_));
  XD_RETURN_IF_ERROR(arena.persistent_array(max_link_k, &start_links_));
  XD_RETURN_IF_ERROR(arena.persistent_array(max_link_k, &goal_links_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n, &route_vertices_));
  XD_RETURN_IF_ERROR(arena.persistent_array(n, &route_cost_));
  XD_RETURN_IF_ERROR(open_.configure(arena, n));
  for (uint32_t v = 0; v < graph.vertex_count; ++v) goal_link_[v] = kInfinity;
  configured_ = true;
  return Status::kOk;
}

// The k nearest graph vertices within max_cost, nearest first (ties: smaller id). Insertion into
// a sorted array of at most k entries: O(V k) worst case, O(V) typical.
uint32_t RouteSearch::link(const float* embedding, const float* state, uint32_t k, float max_cost,
                           Span<Link> out) const {
  uint32_t count = 0;
  const uint32_t dim = graph_.embed_dim;
  for (uint32_t v = 0; v < graph_.vertex_count; ++v) {
    if (state != nullptr && blocks_->link_blocked(state, v)) continue;
    // The squared distance stops early once it is certainly beyond the bound a link must beat
    // (the cost cap, or the k-th best so far): most vertices are far. The margin 1e-6 keeps the
    // skip exact: such a distance rounds to a float above the bound. Kept vertices get exactly
    // euclidean_distance's value (same sum order, det_sqrt), so the links do not change.
    const double bound = count == k && out[count - 1].cost < max_cost ? out[count - 1].cost : max_cost;
    const double limit_sq = bound * (1.0 + 1e-6) * bound * (1.0 + 1e-6);
    const float* z = graph_.embedding(v);
    double sum = 0.0;
    uint32_t i = 0;
    for (; i < dim; ++i) {
      const double diff = static_cast<double>(embedding[i]) - z[i];
      sum += diff * diff;
      if (sum > limit_sq) break;
    }
    if (i < dim) continue;
    const float d = static_cast<float>(det_sqrt(sum));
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

// Cached per search: relaxations ask for the same vertex's h many times, and each is a
// d-dimensional distance (the cache returns the very same value, so routes do not change).
float RouteSearch::heuristic(uint32_t v) {
  if (v == goal_id()) return 0.0f;
  if (v == start_id()) return 0.0f;  // never queued again after the first pop
  if (h_cache_[v] < 0.0f) {
    h_cache_[v] = euclidean_distance(graph_.embedding(v), goal_embedding_, graph_.embed_dim);
  }
  return h_cache_[v];
}

void RouteSearch::build_route(uint32_t end, Route* route) {
  uint32_t length = 0;
  for (uint32_t v = end; v != IndexedMinHeap<float>::kAbsent; v = parent_[v]) route_vertices_[length++] = v;
  for (uint32_t i = 0; i < length / 2; ++i) {
    const uint32_t t = route_vertices_[i];
    route_vertices_[i] = route_vertices_[length - 1 - i];
    route_vertices_[length - 1 - i] = t;
  }
  for (uint32_t i = 0; i < length; ++i) route_cost_[i] = g_cost_[route_vertices_[i]];
  route->vertices = Span<const uint32_t>(route_vertices_.data(), length);
  route->cumulative_cost = Span<const float>(route_cost_.data(), length);
}

SearchOutcome RouteSearch::search(const float* start_embedding, const float* goal_embedding,
                                  const InsertionParams& params, const Budget& budget, Route* route,
                                  SearchStats* stats, const SearchBlocks& blocked) {
  *route = Route{};
  *stats = SearchStats{};
  if (!configured_ || start_embedding == nullptr) return SearchOutcome::kInvalidStart;
  const bool any_blocks = blocked.blocks != nullptr && blocked.blocks->count() > 0;
  if (any_blocks && (blocked.start_state == nullptr || blocked.goal_state == nullptr)) {
    return SearchOutcome::kInvalidStart;
  }
  blocks_ = any_blocks ? blocked.blocks : nullptr;
  if (goal_embedding == nullptr) return SearchOutcome::kInvalidGoal;
  const uint32_t dim = graph_.embed_dim;
  for (uint32_t i = 0; i < dim; ++i) {
    if (!is_finite(start_embedding[i])) return SearchOutcome::kInvalidStart;
  }
  for (uint32_t i = 0; i < dim; ++i) {
    if (!is_finite(goal_embedding[i])) return SearchOutcome::kInvalidGoal;
  }
  const uint32_t k = params.k == 0 ? 1 : (params.k > max_link_k_ ? max_link_k_ : params.k);
  stats->start_links = link(start_embedding, any_blocks ? blocked.start_state : nullptr, k,
                            params.max_link_cost, start_links_);
  if (stats->start_links == 0) return SearchOutcome::kInvalidStart;
  stats->goal_links =
      link(goal_embedding, any_blocks ? blocked.goal_state : nullptr, k, params.max_link_cost, goal_links_);
  if (stats->goal_links == 0) return SearchOutcome::kInvalidGoal;

  const uint32_t n = graph_.vertex_count + 2;
  for (uint32_t v = 0; v < n; ++v) {
    g_cost_[v] = kInfinity;
    parent_[v] = IndexedMinHeap<float>::kAbsent;
    closed_[v] = 0;
    h_cache_[v] = -1.0f;  // not computed yet (a distance is never negative)
  }
  for (uint32_t i = 0; i < stats->goal_links; ++i) goal_link_[goal_links_[i].vertex] = goal_links_[i].cost;
  goal_embedding_ = goal_embedding;
  open_.clear();

  const uint32_t start = start_id(), goal = goal_id();
  g_cost_[start] = 0.0f;
  (void)open_.push(start, 0.0f);
  // The direct start -> goal link exists when the goal is within reach of the start itself.
  const bool direct_blocked = any_blocks && blocks_->pair_blocked(blocked.start_state, blocked.goal_state);
  const float direct = euclidean_distance(start_embedding, goal_embedding, dim);

  BudgetMeter meter(budget);
  uint32_t nearest = start;
  float nearest_h = direct;
  SearchOutcome outcome = SearchOutcome::kUnreachable;
  auto relax = [&](uint32_t from, uint32_t to, float cost) {
    if (closed_[to]) return;
    const float g = g_cost_[from] + cost;
    if (g < g_cost_[to]) {
      g_cost_[to] = g;
      parent_[to] = from;
      open_.push_or_decrease(to, g + heuristic(to));
    }
  };
  for (;;) {
    uint32_t v = 0;
    float f = 0.0f;
    if (open_.pop_min(&v, &f) != Status::kOk) break;  // exhausted: unreachable
    if (v == goal) {
      outcome = SearchOutcome::kExact;
      break;
    }
    if (meter.poll() != Status::kOk) {
      stats->budget_stop = meter.stop_reason();
      outcome = nearest == start ? SearchOutcome::kTimeout : SearchOutcome::kApproximate;
      break;
    }
    closed_[v] = 1;
    ++stats->expansions;
    if (v == start) {
      for (uint32_t i = 0; i < stats->start_links; ++i) relax(start, start_links_[i].vertex, start_links_[i].cost);
      if (direct <= params.max_link_cost && !direct_blocked) relax(start, goal, direct);
      continue;
    }
    const float h = heuristic(v);
    if (h < nearest_h) {
      nearest_h = h;
      nearest = v;
    }
    for (uint32_t e = graph_.row_offsets[v]; e < graph_.row_offsets[v + 1]; ++e) {
      if (blocks_ != nullptr && blocks_->edge_blocked(e)) continue;
      relax(v, graph_.neighbors[e], graph_.costs[e]);
    }
    if (goal_link_[v] < kInfinity) relax(v, goal, goal_link_[v]);
  }
  for (uint32_t i = 0; i < stats->goal_links; ++i) goal_link_[goal_links_[i].vertex] = kInfinity;

  if (outcome == SearchOutcome::kExact) {
    build_route(goal, route);
  } else if (outcome != SearchOutcome::kTimeout) {
    build_route(nearest, route);
  }
  return outcome;
}

}  // namespace xd::planners
