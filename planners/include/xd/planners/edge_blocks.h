// EdgeBlocks: a mission's memory of where the vehicle could not follow the graph.
//
// The graph is built from data: an edge joins two states whose learned temporal distance is
// short, and near a wall corner such an edge can still cut through the wall. The planner never
// sees a map, so it learns this the way lazy roadmap planners do: an edge is assumed
// traversable until executing it fails. The plan follower reports a vehicle that cannot get
// away from a plan's start (FollowDecision::kReplanStuck); the planner then blocks the route's
// edge it was stuck on (Planner, RouteFeedback::kBlockedAhead), and the next search avoids it.
//
// A block is a pair of balls in the state space (centres a and b, one radius, at most half their
// distance so that the balls never overlap): every graph edge and every start/goal link with
// one end in each ball is off limits until clear(). Balls rather than the one edge because the
// data puts many vertices on either side of the same corner, linked to each other by the same
// mistake; disjoint, because an edge within one side is not what failed.
//
// Memory: configure() takes one bit per stored (directed) graph edge from the arena; the
// kMaxBlocks pairs of centres live in the object (~1.1 KB); nothing after. Cost: block() O(V x state_dim +
// degrees of the vertices in the balls); clear() O(E / 8); edge_blocked() O(1); link_blocked() and
// pair_blocked() O(count() x state_dim). No heap, no exceptions.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/planners/graph_view.h"
#include "xd/planners/pack_format.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

class EdgeBlocks {
 public:
  // Blocks in effect at once; a mission that needs more is stuck in more places than a replan
  // budget allows anyway (the evaluator gives giant 10 replans).
  static constexpr uint32_t kMaxBlocks = 16;

  static size_t arena_bytes(uint32_t edge_count);

  // The graph must outlive the blocks. Errors: kInvalidArgument (state_dim 0 or above
  // kMaxStateDim), kArenaFull, kArenaSealed.
  Status configure(const GraphView& graph, Arena& arena);

  // Forgets every block (a new mission). No-op before configure().
  void clear();

  // Blocks every edge and link with one end within r of a and the other within r of b, where
  // r = min(radius, |a - b| / 2) (state_dim floats each, raw states). *edges_blocked (nullable)
  // gets the number of stored graph edges newly blocked. Errors: kNotConfigured;
  // kInvalidArgument (a or b null or not finite, a == b, radius not finite or <= 0);
  // kCapacityExceeded (kMaxBlocks in effect: nothing is added, the earlier blocks stay).
  Status block(const float* a, const float* b, float radius, uint32_t* edges_blocked);

  // Stored edge index e (GraphView::neighbors' index), e < edge_count.
  bool edge_blocked(uint32_t edge) const { return (bits_[edge >> 3] >> (edge & 7u)) & 1u; }
  // A start/goal link between a raw state and graph vertex v.
  bool link_blocked(const float* state, uint32_t vertex) const;
  // A direct link between two raw states (the start -> goal link).
  bool pair_blocked(const float* x, const float* y) const;

  uint32_t count() const { return count_; }
  uint32_t edges_blocked() const { return edges_blocked_; }
  bool configured() const { return configured_; }

 private:
  struct Pair {
    float a[kMaxStateDim];
    float b[kMaxStateDim];
    float radius;
  };
  bool within(const float* x, const float* centre, float radius) const;

  GraphView graph_;
  Span<uint8_t> bits_;  // ceil(E / 8)
  Pair pairs_[kMaxBlocks] = {};
  uint32_t count_ = 0;
  uint32_t edges_blocked_ = 0;
  bool configured_ = false;
};

}  // namespace xd::planners
