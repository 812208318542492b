// PrioritizedPlanner: multi-agent path finding on the pack's graph by prioritized planning
// (Erdmann & Lozano-Perez 1987; Silver 2005's cooperative A*; facts §G). Agents are planned one
// after another in a priority order; each runs a space-time A* that treats the agents planned
// before it as moving obstacles (ReservationTable), then reserves its own path, parked at its
// goal until the horizon.
//
// Time: one quantum is quantum_tdr units of TDR distance; an edge of cost c takes
// max(1, ceil(c / quantum_tdr)) quanta and waiting is a self-loop of one quantum at every
// vertex. Positions are interpolated linearly along an edge, so a path has a position at every
// quantum. States: (v, t) with v a graph vertex or the agent's own virtual start / goal (linked
// to the graph by kNN in embedding space, as RouteSearch does), t = 0 .. horizon (T_max).
// g = t, h = Dijkstra distance to the goal in quanta (admissible, consistent); A* pops the
// smallest f from a bucket queue (LIFO within a bucket, so deeper states first; deterministic).
// Every (v, t) is generated at most once (g is its t), so no state is expanded twice.
// Goal test: at the goal at time t and no reserved agent comes within delta of it after t.
//
// Restarts: the first order is longest-shortest-path first. When an agent fails, the next order
// puts it first; an order tried before is replaced by a Pcg32(seed) shuffle. Orders are tried
// until one plans every agent, params.max_orders is reached, or the Budget ends (one poll per
// A* expansion). The best order (most agents exact, then least sum of costs) is returned.
// Agents that failed in it get their unconstrained shortest path, marked kApproximate (it may
// conflict); agents never reached before the budget ended get kTimeout and no path. An agent
// with an invalid start or goal, or a goal in another graph component, is reserved parked at
// its start (an obstacle) and reported kInvalidStart / kInvalidGoal / kUnreachable. An agent the
// caller marks parked (AgentQuery::parked: a vehicle that dropped out) is reserved at its start
// the same way, is never searched, and is reported kUnreachable with no path.
//
// Memory: configure() takes everything from the arena (see arena_bytes); plan() never
// allocates. Cost: per agent one Dijkstra O((V + E) log V) and one space-time A* of at most
// max_nodes states, each move checked in O(agents x quanta of the edge).
// Valid ranges: state_dim >= 2 (x, y first), 1 <= agents <= max_agents.
#pragma once
#include <stdint.h>

#include "xd/planners/graph_view.h"
#include "xd/planners/reservation_table.h"
#include "xd/planners/route_search.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/indexed_min_heap.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

struct PrioritizedConfig {
  uint32_t max_agents = 8;            // 1 .. 64
  uint32_t max_horizon_quanta = 256;  // T_max cap, 1 .. 65535
  uint32_t max_link_k = 64;           // kNN cap for start/goal insertion, 1 .. 256
  uint32_t max_nodes = 1u << 16;      // space-time states one A* may generate (16 bytes each)
};

struct PrioritizedParams {
  float quantum_tdr = 2.0f;       // TDR units per time quantum, > 0
  float delta_m = 1.4f;           // minimum centre distance between agents, > 0
  uint32_t horizon_quanta = 0;    // T_max; 0 = the configured maximum
  uint32_t link_k = 30;           // 1 .. max_link_k
  float link_max_cost = 1e30f;    // TDR cap for a start/goal link (the graph's alpha in practice)
  uint32_t max_orders = 8;        // priority orders to try, >= 1
  uint64_t seed = 0;              // for the shuffled orders
};

// One agent's problem. Pointers must stay valid during plan(); states have graph.state_dim
// floats, embeddings graph.embed_dim.
struct AgentQuery {
  const float* start_state = nullptr;
  const float* goal_state = nullptr;
  const float* start_embedding = nullptr;
  const float* goal_embedding = nullptr;
  bool parked = false;  // a static obstacle at start_state for the whole horizon (goal ignored)
};

// One agent's timed path: its state at every quantum t = 0 .. arrival (then parked at the goal).
struct AgentPath {
  SearchOutcome outcome = SearchOutcome::kTimeout;
  uint32_t arrival_quanta = 0;  // quanta until it parks at its goal; its cost
  uint32_t waits = 0;           // quanta without motion on the way (repeated positions)
  uint32_t hops = 0;            // edges traversed with motion
  Span<const float> states;     // (arrival_quanta + 1) x state_dim; empty for no path
};

struct PrioritizedStats {
  uint32_t orders_tried = 0;
  uint32_t expansions = 0;        // A* expansions over all orders
  uint32_t peak_nodes = 0;        // most states one A* generated (size max_nodes with it)
  uint32_t agents_exact = 0;      // in the returned order
  uint32_t makespan_quanta = 0;   // max arrival over agents with a path
  uint32_t sum_of_costs_quanta = 0;
  Status budget_stop = Status::kOk;  // why the budget ended the planning, kOk if it did not
  Span<const uint32_t> order;     // the returned priority order (highest first)
};

class PrioritizedPlanner {
 public:
  static size_t arena_bytes(const GraphView& graph, const PrioritizedConfig& config);

  // The graph must outlive the planner. Errors: kInvalidArgument (config out of range,
  // state_dim < 2), kArenaFull, kArenaSealed.
  Status configure(const GraphView& graph, Arena& arena, const PrioritizedConfig& config);

  // Plans every agent; results via path(). Returns kOk whenever outcomes are determined (also
  // for failures and timeouts); errors only for misuse: kNotConfigured, kInvalidArgument (no
  // agents or too many, null pointers, params out of range). Paths stay valid until the next plan().
  Status plan(Span<const AgentQuery> agents, const PrioritizedParams& params, const Budget& budget,
              PrioritizedStats* stats);

  const AgentPath& path(uint32_t agent) const { return paths_[agent]; }
  uint32_t horizon_quanta() const { return horizon_; }
  const GraphView& graph() const { return graph_; }

 private:
  struct Link {
    uint32_t vertex;
    uint32_t quanta;
  };
  struct Node {
    uint32_t vertex;  // local: graph id, or start_local() / goal_local()
    uint32_t t;
    uint32_t parent;
    uint32_t next;    // next node in the same f bucket
  };
  uint32_t start_local() const { return graph_.vertex_count; }
  uint32_t goal_local() const { return graph_.vertex_count + 1; }
  uint32_t quanta_of(float cost) const;
  uint32_t link(const float* embedding, Span<Link> out) const;
  void prepare_agent(uint32_t a, const AgentQuery& q);
  const float* local_state(uint32_t agent, uint32_t v) const;
  uint32_t global_id(uint32_t agent, uint32_t v) const;
  SearchOutcome search(uint32_t agent, const ReservationTable& table, BudgetMeter& meter, AgentPath* out, float* states,
                       PrioritizedStats* stats);
  bool move_free(uint32_t agent, const ReservationTable& table, uint32_t v, uint32_t w, uint32_t t, uint32_t d) const;
  void write_path(uint32_t agent, uint32_t goal_node, AgentPath* out, float* states);
  Status reserve_path(const AgentPath& path, ReservationTable& table);
  Status reserve_parked(uint32_t agent, ReservationTable& table);
  void next_order(uint32_t failed, Pcg32& rng);
  bool order_seen() const;

  GraphView graph_;
  PrioritizedConfig config_;
  PrioritizedParams params_;
  uint32_t horizon_ = 0;
  uint32_t agent_count_ = 0;
  const AgentQuery* queries_ = nullptr;
  ReservationTable table_;
  ReservationTable empty_table_;
  Span<Link> links_;               // max_agents x 2 x max_link_k: start links, then goal links
  Span<uint32_t> link_counts_;     // max_agents x 2
  Span<uint32_t> heuristic_;       // max_agents x (V + 2), quanta to the goal; UINT32_MAX = none
  Span<uint8_t> static_outcome_;   // max_agents: kExact = plannable, else the fixed outcome
  Span<uint32_t> start_quanta_;    // V: quanta of v -> start of the current agent, 0 = no link
  Span<uint32_t> goal_quanta_;     // V
  Span<Node> nodes_;               // max_nodes
  Span<uint32_t> buckets_;         // horizon + 1 heads (f = t + h <= horizon)
  Span<uint64_t> generated_;       // (V + 2) x (horizon + 1) bits
  Span<uint32_t> chain_;           // horizon + 1: node indices of a path, goal first
  Span<ReservedSample> samples_;   // horizon + 1
  Span<float> bank_states_;        // 2 banks x max_agents x (horizon + 1) x state_dim
  Span<AgentPath> bank_paths_;     // 2 banks x max_agents
  Span<AgentPath> paths_;          // the returned bank
  Span<uint32_t> order_, best_order_;
  Span<uint64_t> tried_orders_;    // hashes of the orders tried, max_orders_cap
  uint32_t tried_count_ = 0;
  IndexedMinHeap<uint32_t> dijkstra_;
  bool configured_ = false;
};

}  // namespace xd::planners
