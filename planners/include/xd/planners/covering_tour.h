// CoveringTourSolver: the onboard, anytime solver of the graph inspection problem (paper,
// "Inspection planning"; facts section F): the cheapest closed walk from a root vertex that
// visits at least one vertex of every viewpoint group. NP-hard (it generalises set cover and
// TSP), so this is a heuristic with a bounded budget; the host tools compare it with exact
// Held-Karp over groups and the single-commodity-flow MILP (tools/inspect).
//
// Method, on graph shortest-path distances (one Dijkstra per tour stop, rows kept):
//   1. groups with no member reachable from the root are set aside (reported, never covered);
//   2. greedy construction from the root: repeatedly go to the vertex with the smallest
//      distance per newly covered group (ties: smaller vertex id);
//   3. local search until no move improves or the budget ends: drop redundant stops, 2-opt,
//      Or-opt (move 1..3 consecutive stops, either orientation), and relocate a stop: replace it
//      by any vertex that still covers every group only it covered, at the cheapest place in
//      the tour (a swap within its groups when the place is the same).
//   4. optionally (TourOptions), ruin-and-recreate rounds from the best tour while the budget
//      lasts;
//   5. the stop sequence is expanded into a walk of graph vertices along shortest paths, with
//      cumulative edge costs (the input of waypoint timing).
// Anytime: after construction every accepted move keeps a complete, valid tour, so the tour
// held when the budget stops is the best found. The Budget is polled once per Dijkstra and
// once per local-search move scan (an iteration in Budget::max_iterations is one such step).
//
// Inputs: any undirected graph in CSR form with both directions stored and finite costs >= 0
// summing to at most kMaxCostSum (GraphView's layout: a TDR pack graph, or an IRIS benchmark
// graph), and groups in CSR form.
// Distances are assumed symmetric; the tour cost is the sum of the walk's edge costs.
//
// Memory: configure() carves everything from the arena (see arena_bytes(): dominated by
// (2 max_groups + 3) x max_vertices x 8 bytes of distance and parent rows, for the current and
// the best tour); solve() never allocates. Cost: O((E + V) log V) per Dijkstra (one per new
// stop, relocation and re-inserted stop), plus O(G^2 x group size) per local-search pass.
#pragma once
#include <stdint.h>

#include "xd/planners/graph_view.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/indexed_min_heap.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

// The largest sum of a cost graph's costs (every CSR entry, so each undirected edge twice).
// A shortest path is at most this, a tour of G + 1 legs at most 2^20 + 1 times this (G is at
// most 2^20) and a move delta a few legs: far below FLT_MAX (3.4e38), so no float sum of the
// solver overflows to inf.
constexpr double kMaxCostSum = 1e30;

// An undirected weighted graph, CSR with both directions stored (GraphView without states).
struct CostGraph {
  uint32_t vertex_count = 0;
  Span<const uint32_t> row_offsets;  // vertex_count + 1, non-decreasing, last = neighbors.size()
  Span<const uint32_t> neighbors;    // each < vertex_count
  Span<const float> costs;           // finite, >= 0, same length as neighbors, sum <= kMaxCostSum
  // Empty, or one bit per neighbors entry (EdgeBlocks' layout, ceil(E / 8) bytes): a set bit
  // removes that stored edge from every path (the mission's route blocks). Set both directions.
  Span<const uint8_t> blocked;

  bool usable(uint32_t e) const { return blocked.empty() || ((blocked[e >> 3] >> (e & 7u)) & 1u) == 0; }
  static CostGraph of(const GraphView& g) {
    return CostGraph{g.vertex_count, g.row_offsets, g.neighbors, g.costs, Span<const uint8_t>()};
  }
};

// Viewpoint groups: group g is members[offsets[g] .. offsets[g+1]), vertex ids.
struct VertexGroups {
  uint32_t group_count = 0;
  Span<const uint32_t> offsets;  // group_count + 1, non-decreasing, offsets[0] = 0
  Span<const uint32_t> members;  // each < the graph's vertex_count; a group may be empty
};

// kInvalidArgument (with no detail) when a count, offset, index or cost is out of range, the
// costs sum to more than kMaxCostSum, or the usable (unblocked) edges are not symmetric: an
// edge stored, blocked or costed in one direction only (checked by comparing two O(E) hash
// sums, so a one-way edge passes only by a 64-bit collision). O(V + E).
Status validate_cost_graph(const CostGraph& graph);
Status validate_vertex_groups(const VertexGroups& groups, uint32_t vertex_count);

enum class TourOutcome : uint8_t {
  kLocalOptimum,   // every reachable group covered, no move improves the tour
  kBudgetStopped,  // every reachable group covered; local search stopped by the budget
  kIncomplete,     // the budget stopped the construction: the walk covers only some groups
};
const char* tour_outcome_name(TourOutcome outcome);

struct TourLimits {
  uint32_t max_vertices = 0;       // graph vertices, >= 1
  uint32_t max_groups = 0;         // POIs, >= 1
  uint32_t max_members = 0;        // total group members (sum of group sizes), >= 1
  uint32_t max_walk_vertices = 0;  // the expanded walk, root to root, >= 2
};

struct TourResult {
  TourOutcome outcome = TourOutcome::kIncomplete;
  Span<const uint32_t> stops;         // stop vertices in visiting order; stops[0] = root
  Span<const uint32_t> walk;          // graph vertices root ... root, consecutive ones adjacent
  Span<const float> cumulative_cost;  // along walk; cumulative_cost[0] = 0
  float cost = 0.0f;                  // total walk cost (closed)
  uint32_t groups_total = 0;
  uint32_t groups_covered = 0;
  uint32_t groups_unreachable = 0;  // no member in the root's component
  uint32_t dijkstra_runs = 0;
  uint32_t improving_moves = 0;
  uint32_t perturbation_rounds = 0;  // ruin-and-recreate rounds run
  uint32_t improving_rounds = 0;     // of those, the ones that found a better tour
  Status budget_stop = Status::kOk;  // why the budget stopped, kOk if it did not

  float covered_fraction() const {
    return groups_total == 0 ? 1.0f : static_cast<float>(groups_covered) / static_cast<float>(groups_total);
  }
};

struct TourOptions {
  // Ruin-and-recreate rounds after the first local optimum (0: plain local search). Each round
  // removes 1..3 consecutive stops, re-inserts the cheapest covers of the groups left open,
  // runs the local search and keeps the result only if it beats the best tour.
  uint32_t perturbation_rounds = 0;
  uint64_t seed = 1;  // of the rounds' Pcg32: the same seed gives the same tour
};

class CoveringTourSolver {
 public:
  static size_t arena_bytes(const TourLimits& limits);

  // Errors: kInvalidArgument (a zero limit), kArenaFull, kArenaSealed.
  Status configure(const TourLimits& limits, Arena& arena);

  // graph (validate_cost_graph: symmetric, among the rest) and groups are validated first
  // (kInvalidArgument), then checked against the limits (kCapacityExceeded); root <
  // vertex_count (kOutOfRange). A walk longer than max_walk_vertices is kCapacityExceeded; a
  // tour whose stop cannot reach the next one (a one-way edge the check missed) is
  // kInvalidArgument. On kOk *result is set and stays valid until the next solve(); it views
  // the solver's memory.
  Status solve(const CostGraph& graph, const VertexGroups& groups, uint32_t root, const Budget& budget,
               TourResult* result, const TourOptions& options = TourOptions{});

 private:
  float dist(uint32_t stop_pos, uint32_t vertex) const;
  float leg(uint32_t a, uint32_t b) const;  // distance from stop position a to stop position b
  float tour_cost() const;
  void dijkstra(uint32_t source, uint32_t slot);
  bool covers(uint32_t vertex, uint32_t group) const;
  void add_cover(uint32_t vertex, int delta);
  bool construct(BudgetMeter& meter);
  bool drop_redundant();
  bool two_opt(BudgetMeter& meter);
  bool or_opt(BudgetMeter& meter);
  bool relocate_in_groups(BudgetMeter& meter);
  bool local_search(BudgetMeter& meter);  // false when the budget stopped it
  void ruin(Pcg32& rng);
  bool recreate(BudgetMeter& meter);  // false when the budget stopped it
  uint32_t acquire_slot();
  void release_slot(uint32_t slot);
  void erase_stop(uint32_t pos);
  void insert_stop_after(uint32_t after, uint32_t vertex, uint32_t slot);
  void save_best();
  void restore_best();
  Status expand_walk(TourResult* result);
  uint32_t next_pos(uint32_t pos) const { return pos + 1 == stop_count_ ? 0 : pos + 1; }

  TourLimits limits_{};
  CostGraph graph_;
  VertexGroups groups_;
  uint32_t rows_ = 0;           // 2 max_groups + 3 distance rows
  Span<float> dist_;            // rows_ x max_vertices
  Span<uint32_t> parent_;       // rows_ x max_vertices
  Span<uint32_t> vg_offsets_;   // max_vertices + 1: groups of each vertex (reverse CSR)
  Span<uint32_t> vg_groups_;    // max_members
  Span<uint32_t> cover_count_;  // max_groups: stops covering each group
  Span<uint8_t> unreachable_;   // max_groups
  Span<uint32_t> stop_vertex_;  // max_groups + 1
  Span<uint32_t> stop_slot_;    // max_groups + 1
  Span<uint32_t> free_slots_;   // rows_
  Span<uint32_t> slot_refs_;    // rows_: 0 free, else held by the current and/or best tour
  Span<uint32_t> best_vertex_;  // max_groups + 1
  Span<uint32_t> best_slot_;    // max_groups + 1
  uint32_t best_count_ = 0;
  float best_cost_ = 0.0f;
  Span<uint32_t> walk_;          // max_walk_vertices
  Span<float> walk_cost_;        // max_walk_vertices
  Span<uint32_t> path_scratch_;  // max_vertices
  IndexedMinHeap<float> heap_;
  uint32_t stop_count_ = 0;
  uint32_t free_slot_count_ = 0;
  uint32_t dijkstra_runs_ = 0;
  uint32_t improving_moves_ = 0;
  bool configured_ = false;
};

}  // namespace xd::planners
