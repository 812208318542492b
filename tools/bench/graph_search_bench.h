// The route search against a Boost Graph Library baseline: RouteSearch (kNN insertion of the
// start and goal embeddings + A* on the TDR graph) and BGL's dijkstra_shortest_paths on the
// same pack graph, with the same virtual start/goal links, for the same queries. Host only.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "xd/planners/planner_pack.h"

namespace xd::tool {

struct GraphSearchQuery {
  std::array<float, planners::kMaxStateDim> start{}, goal{};  // raw states
};

struct GraphSearchComparison {
  std::vector<double> ours_us, bgl_us;  // per query, each the best of `repeats`: link + search
  std::vector<double> bgl_dijkstra_us;  // BGL's Dijkstra call alone (its links built already)
  uint32_t queries = 0;
  uint32_t costs_agree = 0;  // routes of equal cost (relative 1e-4): both searches are optimal
};

// Embeds each query with the pack's int8 TDR encoder, then times both searches (link k =
// the pack's graph k, max link cost = its alpha). The BGL side links by a plain brute-force kNN
// (double distances, partial sort). Returns an error message, empty on success.
std::string compare_route_search_with_bgl(const planners::PlannerPack& pack,
                                          const std::vector<GraphSearchQuery>& queries, uint32_t repeats,
                                          GraphSearchComparison* out);

}  // namespace xd::tool
