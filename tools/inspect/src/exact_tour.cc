// Held-Karp over POI groups and tour checks (host references).
#include <math.h>

#include <algorithm>
#include <queue>
#include <utility>

#include "xd/inspect/exact_tour.h"

namespace xd::inspect {
namespace {
constexpr uint32_t kNone = 0xFFFFFFFFu;
}

void shortest_paths(const planners::CostGraph& g, uint32_t source, std::vector<double>* dist,
                    std::vector<uint32_t>* parent) {
  dist->assign(g.vertex_count, INFINITY);
  if (parent != nullptr) parent->assign(g.vertex_count, kNone);
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  (*dist)[source] = 0.0;
  open.push({0.0, source});
  while (!open.empty()) {
    const auto [d, v] = open.top();
    open.pop();
    if (d > (*dist)[v]) continue;
    for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) {
      if (!g.usable(e)) continue;
      const uint32_t w = g.neighbors[e];
      const double c = d + g.costs[e];
      if (c < (*dist)[w]) {
        (*dist)[w] = c;
        if (parent != nullptr) (*parent)[w] = v;
        open.push({c, w});
      }
    }
  }
}

Status held_karp_tour(const planners::CostGraph& g, const planners::VertexGroups& groups, uint32_t root,
                      double max_work, ExactTour* out) {
  if (planners::validate_cost_graph(g) != Status::kOk ||
      planners::validate_vertex_groups(groups, g.vertex_count) != Status::kOk || root >= g.vertex_count ||
      out == nullptr) {
    return Status::kInvalidArgument;
  }
  ExactTour result;
  std::vector<double> from_root;
  shortest_paths(g, root, &from_root, nullptr);
  // Reachable groups get bits; candidates are their reachable members.
  std::vector<int> bit_of(groups.group_count, -1);
  int bits = 0;
  for (uint32_t p = 0; p < groups.group_count; ++p) {
    bool reachable = false;
    for (uint32_t m = groups.offsets[p]; m < groups.offsets[p + 1]; ++m)
      reachable |= isfinite(from_root[groups.members[m]]);
    if (reachable) {
      bit_of[p] = bits++;
    } else {
      ++result.groups_unreachable;
    }
  }
  if (bits > 30) return Status::kUnsupported;
  std::vector<uint32_t> mask_of(g.vertex_count, 0);
  for (uint32_t p = 0; p < groups.group_count; ++p) {
    if (bit_of[p] < 0) continue;
    for (uint32_t m = groups.offsets[p]; m < groups.offsets[p + 1]; ++m)
      mask_of[groups.members[m]] |= 1u << bit_of[p];
  }
  std::vector<uint32_t> cand;
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    if (mask_of[v] != 0 && isfinite(from_root[v]) && v != root) cand.push_back(v);
  }
  const size_t c = cand.size();
  result.candidates = static_cast<uint32_t>(c);
  const uint32_t full = bits == 0 ? 0 : (bits == 32 ? 0xFFFFFFFFu : (1u << bits) - 1);
  const uint32_t root_mask = mask_of[root];
  if ((root_mask & full) == full) {
    result.stops = {root};
    *out = result;
    return Status::kOk;
  }
  const double states = static_cast<double>(1u << bits);
  // Time (2^G C^2 transitions) under the caller's cap; memory (12 bytes per state) under 300 MB.
  if (states * static_cast<double>(c) * static_cast<double>(c) > max_work ||
      states * static_cast<double>(c) > 2.5e7) {
    return Status::kUnsupported;
  }
  std::vector<std::vector<double>> d(c);
  for (size_t i = 0; i < c; ++i) shortest_paths(g, cand[i], &d[i], nullptr);
  const size_t masks = static_cast<size_t>(1) << bits;
  std::vector<double> dp(masks * c, INFINITY);
  std::vector<uint32_t> back(masks * c, kNone);
  for (size_t i = 0; i < c; ++i) {
    const uint32_t m = root_mask | mask_of[cand[i]];
    if (from_root[cand[i]] < dp[m * c + i]) dp[m * c + i] = from_root[cand[i]];
  }
  for (uint32_t s = 0; s < masks; ++s) {
    for (size_t i = 0; i < c; ++i) {
      const double here = dp[s * c + i];
      if (!isfinite(here) || s == full) continue;
      for (size_t j = 0; j < c; ++j) {
        const uint32_t t = s | mask_of[cand[j]];
        if (t == s) continue;
        const double via = here + d[i][cand[j]];
        if (via < dp[t * c + j]) {
          dp[t * c + j] = via;
          back[t * c + j] = static_cast<uint32_t>(s * c + i);
        }
      }
    }
  }
  double best = INFINITY;
  size_t best_state = 0;
  for (size_t i = 0; i < c; ++i) {
    const double total = dp[full * c + i] + d[i][root];
    if (total < best) {
      best = total;
      best_state = full * c + i;
    }
  }
  result.cost = best;
  std::vector<uint32_t> rev;
  for (uint32_t st = static_cast<uint32_t>(best_state); st != kNone; st = back[st])
    rev.push_back(cand[st % c]);
  result.stops.push_back(root);
  result.stops.insert(result.stops.end(), rev.rbegin(), rev.rend());
  *out = result;
  return Status::kOk;
}

bool check_closed_walk(const planners::CostGraph& g, const std::vector<uint32_t>& walk, uint32_t root,
                       double* cost, std::string* why) {
  double total = 0.0;
  if (walk.empty() || walk.front() != root || walk.back() != root) {
    if (why != nullptr) *why = "the walk does not start and end at the root";
    return false;
  }
  for (size_t k = 1; k < walk.size(); ++k) {
    double best = INFINITY;
    const uint32_t u = walk[k - 1];
    for (uint32_t e = g.row_offsets[u]; e < g.row_offsets[u + 1]; ++e) {
      if (g.neighbors[e] == walk[k] && g.usable(e)) best = std::min(best, static_cast<double>(g.costs[e]));
    }
    if (!isfinite(best)) {
      if (why != nullptr) *why = "step " + std::to_string(k) + " is not an edge";
      return false;
    }
    total += best;
  }
  if (cost != nullptr) *cost = total;
  return true;
}

double covered_fraction(const planners::VertexGroups& groups, const std::vector<uint32_t>& walk,
                        uint32_t vertex_count) {
  if (groups.group_count == 0) return 1.0;
  std::vector<uint8_t> on_walk(vertex_count, 0);
  for (uint32_t v : walk) on_walk[v] = 1;
  uint32_t covered = 0;
  for (uint32_t p = 0; p < groups.group_count; ++p) {
    bool hit = false;
    for (uint32_t m = groups.offsets[p]; m < groups.offsets[p + 1] && !hit; ++m)
      hit = on_walk[groups.members[m]] != 0;
    covered += hit ? 1 : 0;
  }
  return static_cast<double>(covered) / groups.group_count;
}

}  // namespace xd::inspect
