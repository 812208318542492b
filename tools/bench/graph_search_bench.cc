#include "graph_search_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <utility>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <boost/property_map/property_map.hpp>

#include "xd/planners/quantized_mlp.h"
#include "xd/planners/route_search.h"
#include "xd/rtcore/arena.h"

namespace xd::tool {
namespace {

using BglGraph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS, boost::no_property,
                                       boost::property<boost::edge_weight_t, float>>;
using BglVertex = boost::graph_traits<BglGraph>::vertex_descriptor;

struct GoalReached {};  // thrown by the visitor: BGL's documented way to stop Dijkstra early

struct StopAtGoal : boost::default_dijkstra_visitor {
  explicit StopAtGoal(BglVertex goal) : goal_(goal) {}
  void examine_vertex(BglVertex u, const BglGraph&) const {
    if (u == goal_) throw GoalReached{};
  }
  BglVertex goal_;
};

double now_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

float distance(const float* a, const float* b, uint32_t dim) {
  double s = 0;
  for (uint32_t i = 0; i < dim; ++i)
    s += (static_cast<double>(a[i]) - b[i]) * (static_cast<double>(a[i]) - b[i]);
  return static_cast<float>(std::sqrt(s));
}

// The k nearest graph vertices within max_cost (RouteSearch's insertion rule).
std::vector<std::pair<uint32_t, float>> links(const planners::GraphView& g, const float* z, uint32_t k,
                                              float max_cost) {
  std::vector<std::pair<uint32_t, float>> all;
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    const float d = distance(z, g.embedding(v), g.embed_dim);
    if (d <= max_cost) all.emplace_back(v, d);
  }
  const size_t n = std::min<size_t>(k, all.size());
  std::partial_sort(all.begin(), all.begin() + n, all.end(),
                    [](const auto& a, const auto& b) { return a.second < b.second; });
  all.resize(n);
  return all;
}

}  // namespace

std::string compare_route_search_with_bgl(const planners::PlannerPack& pack,
                                          const std::vector<GraphSearchQuery>& queries, uint32_t repeats,
                                          GraphSearchComparison* out) {
  const planners::GraphView& g = pack.graph();
  const planners::PackMeta& m = pack.meta();
  const uint32_t dim = g.embed_dim;
  size_t bytes = 0, tdr_bytes = 0;
  if (planners::QuantizedMlp::arena_bytes(pack.tdr_network(), 2, &tdr_bytes) != Status::kOk)
    return "TDR network";
  bytes = tdr_bytes + planners::RouteSearch::arena_bytes(g.vertex_count, m.graph_k) + 256;
  std::vector<uint8_t> buffer(bytes);
  Arena arena(buffer.data(), buffer.size());
  planners::QuantizedMlp tdr;
  planners::RouteSearch search;
  if (tdr.configure(pack.tdr_network(), arena, 2) != Status::kOk) return "TDR configure";
  if (search.configure(g, arena, m.graph_k) != Status::kOk) return "route search configure";

  // The BGL graph: the pack's CSR edges, plus the two virtual vertices, re-linked per query.
  BglGraph bgl(g.vertex_count + 2);
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e)
      boost::add_edge(v, g.neighbors[e], g.costs[e], bgl);
  }
  const BglVertex start_v = g.vertex_count, goal_v = g.vertex_count + 1;
  std::vector<float> dist(g.vertex_count + 2);
  std::vector<BglVertex> pred(g.vertex_count + 2);

  planners::InsertionParams insertion;
  insertion.k = m.graph_k;
  insertion.max_link_cost = m.graph_alpha;
  *out = GraphSearchComparison{};
  for (const GraphSearchQuery& q : queries) {
    float in[2 * planners::kMaxStateDim], z[2 * 64];
    if (dim > 64) return "embedding wider than 64";
    pack.normalize(q.start.data(), in);
    pack.normalize(q.goal.data(), in + m.state_dim);
    if (tdr.run(in, z, 2) != Status::kOk) return "TDR run";
    const float* zs = z;
    const float* zg = z + dim;

    double ours = 1e30, theirs = 1e30, dijkstra = 1e30;
    float ours_cost = -1, bgl_cost = -1;
    for (uint32_t r = 0; r < repeats; ++r) {
      planners::Route route;
      planners::SearchStats stats;
      const double t0 = now_us();
      const planners::SearchOutcome o = search.search(zs, zg, insertion, Budget{}, &route, &stats);
      ours = std::min(ours, now_us() - t0);
      ours_cost = o == planners::SearchOutcome::kExact ? route.total_cost() : -1.0f;

      const double t1 = now_us();
      const auto from_start = links(g, zs, insertion.k, insertion.max_link_cost);
      const auto to_goal = links(g, zg, insertion.k, insertion.max_link_cost);
      for (const auto& l : from_start) boost::add_edge(start_v, l.first, l.second, bgl);
      for (const auto& l : to_goal) boost::add_edge(l.first, goal_v, l.second, bgl);
      const float direct = distance(zs, zg, dim);
      if (direct <= insertion.max_link_cost) boost::add_edge(start_v, goal_v, direct, bgl);
      bool reached = false;
      const double t2 = now_us();
      try {
        boost::dijkstra_shortest_paths(
            bgl, start_v,
            boost::predecessor_map(
                boost::make_iterator_property_map(pred.begin(), boost::get(boost::vertex_index, bgl)))
                .distance_map(
                    boost::make_iterator_property_map(dist.begin(), boost::get(boost::vertex_index, bgl)))
                .visitor(StopAtGoal(goal_v)));
      } catch (const GoalReached&) {
        reached = true;
      }
      const double t3 = now_us();
      theirs = std::min(theirs, t3 - t1);
      dijkstra = std::min(dijkstra, t3 - t2);
      bgl_cost = reached ? dist[goal_v] : -1.0f;
      // Untimed: drop this query's virtual edges again.
      boost::clear_out_edges(start_v, bgl);
      for (const auto& l : to_goal) boost::remove_edge(l.first, goal_v, bgl);
    }
    out->ours_us.push_back(ours);
    out->bgl_us.push_back(theirs);
    out->bgl_dijkstra_us.push_back(dijkstra);
    ++out->queries;
    if (ours_cost >= 0 && bgl_cost >= 0 &&
        std::fabs(ours_cost - bgl_cost) <= 1e-4f * std::max(1.0f, bgl_cost)) {
      ++out->costs_agree;
    }
  }
  return "";
}

}  // namespace xd::tool
