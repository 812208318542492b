// RouteSearch: step 2 of XDiffuser for goal reaching. Inserts a start and a goal into the
// TDR graph by kNN in embedding space, then runs A* under a Budget.
//
// Costs are TDR distances ||z_i - z_j||, so the heuristic h(v) = ||z_v - z_goal|| is admissible
// and consistent (triangle inequality): A* returns the same shortest route as Dijkstra while
// expanding fewer vertices. Ties break by vertex id (IndexedMinHeap), so routes are deterministic.
//
// Virtual vertices: start = vertex_count, goal = vertex_count + 1. A start (goal) links to its
// k nearest graph vertices whose embedding distance is <= max_link_cost; with none it is
// refused as kInvalidStart (kInvalidGoal): it lies off the data the graph was built from.
//
// Blocks (edge_blocks.h): graph edges and start/goal links the vehicle found it cannot follow
// are skipped, as if absent; the raw start/goal states are needed to test the links.
//
// Memory: configure() takes O(V) arrays from the arena (see arena_bytes()); search() touches
// only those and never allocates. Cost: O(V d) for insertion, O((V + E) log V) for A*.
#pragma once
#include <stdint.h>

#include "xd/planners/edge_blocks.h"
#include "xd/planners/graph_view.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/indexed_min_heap.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

enum class SearchOutcome : uint8_t {
  kExact,         // shortest route from start to goal
  kApproximate,   // budget ran out: route to the expanded vertex nearest the goal (in TDR)
  kTimeout,       // budget ran out before anything beyond the start was expanded: no route
  kUnreachable,   // the goal is in another graph component: route to the nearest vertex found
  kInvalidStart,  // start embedding not finite, or no graph vertex within max_link_cost
  kInvalidGoal,   // the same for the goal
};
const char* search_outcome_name(SearchOutcome outcome);

struct InsertionParams {
  uint32_t k = 30;                 // neighbours per inserted state, 1 .. RouteSearch max_link_k
  float max_link_cost = 1e30f;     // TDR distance cap for a link (the graph's alpha by default)
};

// What the vehicle found blocked, and the raw states the start's and goal's links leave from.
// The default (no blocks) searches the graph as stored.
struct SearchBlocks {
  const EdgeBlocks* blocks = nullptr;  // with count() > 0, start_state and goal_state must be set
  const float* start_state = nullptr;  // graph.state_dim floats
  const float* goal_state = nullptr;
};

struct SearchStats {
  uint32_t expansions = 0;
  uint32_t start_links = 0;
  uint32_t goal_links = 0;
  Status budget_stop = Status::kOk;  // why the budget stopped the search, kOk if it did not
};

// A route: vertex ids (graph ids, or the virtual start/goal ids) and cumulative cost t_r.
struct Route {
  Span<const uint32_t> vertices;
  Span<const float> cumulative_cost;  // t_0 = 0, t_r = sum of edge costs up to vertex r
  uint32_t size() const { return static_cast<uint32_t>(vertices.size()); }
  float total_cost() const { return vertices.empty() ? 0.0f : cumulative_cost[vertices.size() - 1]; }
};

class RouteSearch {
 public:
  static size_t arena_bytes(uint32_t vertex_count, uint32_t max_link_k);

  // The graph must outlive the search. max_link_k in 1 .. 256.
  // Errors: kInvalidArgument, kArenaFull, kArenaSealed.
  Status configure(const GraphView& graph, Arena& arena, uint32_t max_link_k);

  // Embeddings have graph.embed_dim floats. Always sets *route (empty for kTimeout and the
  // invalid outcomes) and *stats. The route stays valid until the next search(). With blocks,
  // a start (goal) whose every link is blocked is kInvalidStart (kInvalidGoal), and blocks
  // without both raw states are kInvalidStart.
  SearchOutcome search(const float* start_embedding, const float* goal_embedding,
                       const InsertionParams& params, const Budget& budget, Route* route, SearchStats* stats,
                       const SearchBlocks& blocks = SearchBlocks());

  uint32_t start_id() const { return graph_.vertex_count; }
  uint32_t goal_id() const { return graph_.vertex_count + 1; }
  bool configured() const { return configured_; }

 private:
  struct Link {
    uint32_t vertex;
    float cost;
  };
  // state: the raw state the links leave from, tested against blocks_ (nullptr: no blocks).
  uint32_t link(const float* embedding, const float* state, uint32_t k, float max_cost, Span<Link> out) const;
  float heuristic(uint32_t v);
  void build_route(uint32_t end, Route* route);

  GraphView graph_;
  uint32_t max_link_k_ = 0;
  Span<float> g_cost_;      // V + 2
  Span<uint32_t> parent_;   // V + 2
  Span<uint8_t> closed_;    // V + 2
  Span<float> h_cache_;     // V + 2: the heuristic of each vertex this search, -1 until computed
  Span<float> goal_link_;   // V: cost of the virtual edge v -> goal, or infinity
  Span<Link> start_links_;  // max_link_k
  Span<Link> goal_links_;   // max_link_k
  Span<uint32_t> route_vertices_;  // V + 2
  Span<float> route_cost_;         // V + 2
  IndexedMinHeap<float> open_;
  const float* goal_embedding_ = nullptr;
  const EdgeBlocks* blocks_ = nullptr;  // this search's, or nullptr
  bool configured_ = false;
};

}  // namespace xd::planners
