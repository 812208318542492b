#include "xd/planners/prioritized_planner.h"

#include <string.h>

#include "numeric.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

constexpr uint32_t kNone = UINT32_MAX;
constexpr uint32_t kMaxOrders = 256;
constexpr uint32_t kShuffleTries = 8;

size_t generated_words(uint32_t vertices, uint32_t horizon) {
  return ((size_t{vertices} + 2) * (size_t{horizon} + 1) + 63) / 64;
}

}  // namespace

size_t PrioritizedPlanner::arena_bytes(const GraphView& graph, const PrioritizedConfig& c) {
  const size_t v = graph.vertex_count, h = size_t{c.max_horizon_quanta} + 1, a = c.max_agents;
  const size_t bytes = 2 * ReservationTable::arena_bytes(c.max_agents, c.max_horizon_quanta) +
                       a * 2 * c.max_link_k * sizeof(Link) + a * 2 * sizeof(uint32_t) +
                       a * (v + 2) * sizeof(uint32_t) + a + 2 * v * sizeof(uint32_t) +
                       size_t{c.max_nodes} * sizeof(Node) + h * sizeof(uint32_t) +
                       generated_words(graph.vertex_count, c.max_horizon_quanta) * sizeof(uint64_t) +
                       h * sizeof(uint32_t) + h * sizeof(ReservedSample) +
                       2 * a * h * graph.state_dim * sizeof(float) + 2 * a * sizeof(AgentPath) +
                       2 * a * sizeof(uint32_t) + kMaxOrders * sizeof(uint64_t) +
                       IndexedMinHeap<uint32_t>::required_bytes(graph.vertex_count + 2);
  return bytes + 24 * 16;  // alignment slack, one per array
}

Status PrioritizedPlanner::configure(const GraphView& graph, Arena& arena, const PrioritizedConfig& c) {
  configured_ = false;
  if (c.max_agents == 0 || c.max_agents > 64 || c.max_horizon_quanta == 0 || c.max_horizon_quanta > 65535 ||
      c.max_link_k == 0 || c.max_link_k > 256 || c.max_nodes < 2 || graph.state_dim < 2 || graph.vertex_count == 0 ||
      graph.vertex_count >= UINT32_MAX / 4) {
    return Status::kInvalidArgument;
  }
  graph_ = graph;
  config_ = c;
  const size_t v = graph.vertex_count, h = size_t{c.max_horizon_quanta} + 1, a = c.max_agents;
  XD_RETURN_IF_ERROR(table_.configure(arena, c.max_agents, c.max_horizon_quanta));
  XD_RETURN_IF_ERROR(empty_table_.configure(arena, 1, c.max_horizon_quanta));
  XD_RETURN_IF_ERROR(arena.persistent_array(a * 2 * c.max_link_k, &links_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a * 2, &link_counts_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a * (v + 2), &heuristic_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &static_outcome_));
  XD_RETURN_IF_ERROR(arena.persistent_array(v, &start_quanta_));
  XD_RETURN_IF_ERROR(arena.persistent_array(v, &goal_quanta_));
  XD_RETURN_IF_ERROR(arena.persistent_array(c.max_nodes, &nodes_));
  XD_RETURN_IF_ERROR(arena.persistent_array(h, &buckets_));
  XD_RETURN_IF_ERROR(arena.persistent_array(generated_words(graph.vertex_count, c.max_horizon_quanta), &generated_));
  XD_RETURN_IF_ERROR(arena.persistent_array(h, &chain_));
  XD_RETURN_IF_ERROR(arena.persistent_array(h, &samples_));
  XD_RETURN_IF_ERROR(arena.persistent_array(2 * a * h * graph.state_dim, &bank_states_));
  XD_RETURN_IF_ERROR(arena.persistent_array(2 * a, &bank_paths_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &order_));
  XD_RETURN_IF_ERROR(arena.persistent_array(a, &best_order_));
  XD_RETURN_IF_ERROR(arena.persistent_array(kMaxOrders, &tried_orders_));
  XD_RETURN_IF_ERROR(dijkstra_.configure(arena, graph.vertex_count + 2));
  for (AgentPath& p : bank_paths_) p = AgentPath{};
  paths_ = bank_paths_.subspan(0, a);
  configured_ = true;
  return Status::kOk;
}

uint32_t PrioritizedPlanner::quanta_of(float cost) const {
  const float q = cost / params_.quantum_tdr;
  if (!(q < 65535.0f)) return 65535;
  uint32_t n = static_cast<uint32_t>(q);
  if (static_cast<float>(n) < q) ++n;  // ceil
  return n == 0 ? 1 : n;
}

// The k nearest graph vertices in embedding space within link_max_cost, nearest first
// (ties by id), as durations in quanta. Returns how many.
uint32_t PrioritizedPlanner::link(const float* embedding, Span<Link> out) const {
  const uint32_t k = params_.link_k;
  float best_cost[256];
  uint32_t n = 0;
  for (uint32_t e = 0; e < graph_.embed_dim; ++e) {
    if (!detail::is_finite(embedding[e])) return 0;
  }
  for (uint32_t v = 0; v < graph_.vertex_count; ++v) {
    const float c = detail::euclidean_distance(embedding, graph_.embedding(v), graph_.embed_dim);
    if (!(c <= params_.link_max_cost)) continue;
    if (n == k && !(c < best_cost[n - 1])) continue;
    uint32_t i = n < k ? n++ : n - 1;
    while (i > 0 && c < best_cost[i - 1]) {
      best_cost[i] = best_cost[i - 1];
      out[i] = out[i - 1];
      --i;
    }
    best_cost[i] = c;
    out[i] = Link{v, 0};
  }
  for (uint32_t i = 0; i < n; ++i) out[i].quanta = quanta_of(best_cost[i]);
  return n;
}

// Links and the heuristic (Dijkstra from the goal, in quanta) of agent a.
void PrioritizedPlanner::prepare_agent(uint32_t a, const AgentQuery& q) {
  const uint32_t v_count = graph_.vertex_count, k = config_.max_link_k;
  if (q.parked) {
    // Never searched: reserved at its start like a static failure (reserve_parked).
    link_counts_[2 * a] = link_counts_[2 * a + 1] = 0;
    for (uint32_t& x : heuristic_.subspan(size_t{a} * (v_count + 2), v_count + 2)) x = kNone;
    static_outcome_[a] = static_cast<uint8_t>(SearchOutcome::kUnreachable);
    return;
  }
  Span<Link> starts = links_.subspan(size_t{a} * 2 * k, k), goals = links_.subspan((size_t{a} * 2 + 1) * k, k);
  bool finite = true;
  for (uint32_t d = 0; d < graph_.state_dim; ++d) {
    finite = finite && detail::is_finite(q.start_state[d]);
  }
  const uint32_t start_links = finite ? link(q.start_embedding, starts) : 0;
  finite = true;
  for (uint32_t d = 0; d < graph_.state_dim; ++d) finite = finite && detail::is_finite(q.goal_state[d]);
  const uint32_t goal_links = finite ? link(q.goal_embedding, goals) : 0;
  link_counts_[2 * a] = start_links;
  link_counts_[2 * a + 1] = goal_links;
  Span<uint32_t> h = heuristic_.subspan(size_t{a} * (v_count + 2), v_count + 2);
  for (uint32_t& x : h) x = kNone;
  if (start_links == 0 || goal_links == 0) {
    static_outcome_[a] = static_cast<uint8_t>(start_links == 0 ? SearchOutcome::kInvalidStart : SearchOutcome::kInvalidGoal);
    return;
  }
  dijkstra_.clear();
  for (uint32_t i = 0; i < goal_links; ++i) (void)dijkstra_.push_or_decrease(goals[i].vertex, goals[i].quanta);
  h[goal_local()] = 0;
  while (!dijkstra_.empty()) {
    uint32_t u = 0, key = 0;
    (void)dijkstra_.pop_min(&u, &key);
    h[u] = key;
    for (uint32_t e = graph_.row_offsets[u]; e < graph_.row_offsets[u + 1]; ++e) {
      const uint32_t w = graph_.neighbors[e];
      if (h[w] != kNone) continue;
      (void)dijkstra_.push_or_decrease(w, key + quanta_of(graph_.costs[e]));
    }
  }
  uint32_t hs = kNone;
  for (uint32_t i = 0; i < start_links; ++i) {
    const uint32_t u = starts[i].vertex;
    if (h[u] != kNone && h[u] + starts[i].quanta < hs) hs = h[u] + starts[i].quanta;
  }
  h[start_local()] = hs;
  static_outcome_[a] = static_cast<uint8_t>(hs == kNone ? SearchOutcome::kUnreachable : SearchOutcome::kExact);
}

const float* PrioritizedPlanner::local_state(uint32_t agent, uint32_t v) const {
  if (v == start_local()) return queries_[agent].start_state;
  if (v == goal_local()) return queries_[agent].goal_state;
  return graph_.state(v);
}

// Reservation ids: graph vertices keep theirs; each agent's virtual start / goal get their own.
uint32_t PrioritizedPlanner::global_id(uint32_t agent, uint32_t v) const {
  if (v < graph_.vertex_count) return v;
  return graph_.vertex_count + 2 * agent + (v == goal_local() ? 1 : 0);
}

bool PrioritizedPlanner::move_free(uint32_t agent, const ReservationTable& table, uint32_t v, uint32_t w, uint32_t t,
                                   uint32_t d) const {
  const float* a = local_state(agent, v);
  const float* b = local_state(agent, w);
  if (table.swap_conflict(global_id(agent, v), global_id(agent, w), t, t + d)) return false;
  const float inv = 1.0f / static_cast<float>(d);
  for (uint32_t k = 0; k < d; ++k) {
    const float u0 = static_cast<float>(k) * inv, u1 = static_cast<float>(k + 1) * inv;
    if (!table.segment_free(a[0] + u0 * (b[0] - a[0]), a[1] + u0 * (b[1] - a[1]), a[0] + u1 * (b[0] - a[0]),
                            a[1] + u1 * (b[1] - a[1]), t + k)) {
      return false;
    }
  }
  return true;
}

SearchOutcome PrioritizedPlanner::search(uint32_t agent, const ReservationTable& table, BudgetMeter& meter,
                                         AgentPath* out, float* states, PrioritizedStats* stats) {
  *out = AgentPath{};
  const uint32_t v_count = graph_.vertex_count, k = config_.max_link_k;
  const Span<const uint32_t> h = heuristic_.subspan(size_t{agent} * (v_count + 2), v_count + 2);
  const Link* starts = links_.data() + size_t{agent} * 2 * k;
  const Link* goals = starts + k;
  const uint32_t start_links = link_counts_[2 * agent], goal_links = link_counts_[2 * agent + 1];
  for (uint32_t& x : start_quanta_) x = 0;
  for (uint32_t& x : goal_quanta_) x = 0;
  for (uint32_t i = 0; i < start_links; ++i) start_quanta_[starts[i].vertex] = starts[i].quanta;
  for (uint32_t i = 0; i < goal_links; ++i) goal_quanta_[goals[i].vertex] = goals[i].quanta;
  const size_t words = generated_words(v_count, horizon_);
  for (size_t i = 0; i < words; ++i) generated_[i] = 0;
  for (uint32_t i = 0; i <= horizon_; ++i) buckets_[i] = kNone;
  const float* goal = queries_[agent].goal_state;
  const int32_t last_near_goal = table.last_time_near(goal[0], goal[1]);

  uint32_t node_count = 0, lowest = 0;
  bool pool_full = false;
  // Generates (w, t) from parent unless seen before, out of the horizon, or the pool is full.
  auto generate = [&](uint32_t w, uint32_t t, uint32_t parent) {
    if (h[w] == kNone || t + h[w] > horizon_) return;
    const size_t bit = size_t{w} * (horizon_ + 1) + t;
    if ((generated_[bit / 64] >> (bit % 64)) & 1u) return;
    if (node_count == config_.max_nodes) {
      pool_full = true;
      return;
    }
    generated_[bit / 64] |= uint64_t{1} << (bit % 64);
    const uint32_t f = t + h[w];
    nodes_[node_count] = Node{w, t, parent, buckets_[f]};
    buckets_[f] = node_count++;
    if (node_count > stats->peak_nodes) stats->peak_nodes = node_count;
    if (f < lowest) lowest = f;
  };
  generate(start_local(), 0, kNone);
  lowest = h[start_local()] <= horizon_ ? h[start_local()] : 0;
  while (true) {
    while (lowest <= horizon_ && buckets_[lowest] == kNone) ++lowest;
    if (lowest > horizon_) break;
    if (meter.poll() != Status::kOk) return SearchOutcome::kTimeout;
    const uint32_t index = buckets_[lowest];
    const Node node = nodes_[index];
    buckets_[lowest] = node.next;
    ++stats->expansions;
    if (node.vertex == goal_local() && static_cast<int32_t>(node.t) > last_near_goal) {
      write_path(agent, index, out, states);
      return SearchOutcome::kExact;
    }
    const uint32_t v = node.vertex, t = node.t;
    auto try_move = [&](uint32_t w, uint32_t d) {
      if (t + d > horizon_) return;
      const size_t bit = size_t{w} * (horizon_ + 1) + t + d;
      if ((generated_[bit / 64] >> (bit % 64)) & 1u) return;
      if (move_free(agent, table, v, w, t, d)) generate(w, t + d, index);
    };
    if (v == start_local()) {
      for (uint32_t i = 0; i < start_links; ++i) try_move(starts[i].vertex, starts[i].quanta);
    } else if (v == goal_local()) {
      for (uint32_t i = 0; i < goal_links; ++i) try_move(goals[i].vertex, goals[i].quanta);
    } else {
      for (uint32_t e = graph_.row_offsets[v]; e < graph_.row_offsets[v + 1]; ++e) {
        try_move(graph_.neighbors[e], quanta_of(graph_.costs[e]));
      }
      if (start_quanta_[v] != 0) try_move(start_local(), start_quanta_[v]);
      if (goal_quanta_[v] != 0) try_move(goal_local(), goal_quanta_[v]);
    }
    // Wait last: the bucket is LIFO, so of equally good successors a wait is expanded first and
    // paths wait in place rather than shuffle back and forth.
    if (t + 1 <= horizon_) {
      const float* p = local_state(agent, v);
      if (table.segment_free(p[0], p[1], p[0], p[1], t)) generate(v, t + 1, index);
    }
  }
  (void)pool_full;  // a full pool and an exhausted horizon both mean: no conflict-free path here
  out->hops = 0;
  return SearchOutcome::kApproximate;
}

// The node chain from the goal back to the start, written forward as one state per quantum.
void PrioritizedPlanner::write_path(uint32_t agent, uint32_t goal_node, AgentPath* out, float* states) {
  uint32_t length = 0;
  for (uint32_t n = goal_node; n != kNone; n = nodes_[n].parent) chain_[length++] = n;
  const uint32_t dim = graph_.state_dim;
  const uint32_t arrival = nodes_[goal_node].t;
  out->arrival_quanta = arrival;
  out->waits = 0;
  out->hops = 0;
  for (uint32_t i = length; i-- > 1;) {
    const Node& a = nodes_[chain_[i]];
    const Node& b = nodes_[chain_[i - 1]];
    const float* sa = local_state(agent, a.vertex);
    const float* sb = local_state(agent, b.vertex);
    const uint32_t d = b.t - a.t;
    // A wait is a quantum without motion (also a hop between coincident points).
    bool moves = false;
    for (uint32_t j = 0; j < dim; ++j) moves = moves || sa[j] != sb[j];
    if (moves) {
      ++out->hops;
    } else {
      out->waits += d;
    }
    for (uint32_t k = 0; k < d; ++k) {
      const float u = static_cast<float>(k) / static_cast<float>(d);
      for (uint32_t j = 0; j < dim; ++j) states[size_t{a.t + k} * dim + j] = sa[j] + u * (sb[j] - sa[j]);
      samples_[a.t + k] = ReservedSample{states[size_t{a.t + k} * dim], states[size_t{a.t + k} * dim + 1],
                                         global_id(agent, a.vertex), global_id(agent, b.vertex)};
    }
  }
  const float* g = local_state(agent, nodes_[goal_node].vertex);
  for (uint32_t j = 0; j < dim; ++j) states[size_t{arrival} * dim + j] = g[j];
  const uint32_t gid = global_id(agent, goal_local());
  samples_[arrival] = ReservedSample{g[0], g[1], gid, gid};
  out->states = Span<const float>(states, size_t{arrival + 1} * dim);
}

// write_path has just left this path's samples in samples_.
Status PrioritizedPlanner::reserve_path(const AgentPath& path, ReservationTable& table) {
  return table.reserve(Span<const ReservedSample>(samples_.data(), path.arrival_quanta + 1));
}

Status PrioritizedPlanner::reserve_parked(uint32_t agent, ReservationTable& table) {
  const float* s = queries_[agent].start_state;
  const uint32_t id = global_id(agent, start_local());
  if (!detail::is_finite(s[0]) || !detail::is_finite(s[1])) return Status::kOk;  // nowhere to reserve
  const ReservedSample parked{s[0], s[1], id, id};
  return table.reserve(Span<const ReservedSample>(&parked, 1));
}

bool PrioritizedPlanner::order_seen() const {
  const uint64_t hash = fnv1a64(order_.data(), sizeof(uint32_t) * agent_count_);
  for (uint32_t i = 0; i < tried_count_; ++i) {
    if (tried_orders_[i] == hash) return true;
  }
  return false;
}

// The failed agent first, the others in their previous order; a shuffle if that was tried.
void PrioritizedPlanner::next_order(uint32_t failed, Pcg32& rng) {
  uint32_t p = 0;
  while (p < agent_count_ && order_[p] != failed) ++p;
  for (; p > 0; --p) order_[p] = order_[p - 1];
  order_[0] = failed;
  for (uint32_t attempt = 0; attempt < kShuffleTries && order_seen(); ++attempt) {
    for (uint32_t i = agent_count_; i > 1; --i) {
      const uint32_t j = rng.bounded(i);
      const uint32_t tmp = order_[i - 1];
      order_[i - 1] = order_[j];
      order_[j] = tmp;
    }
  }
}

Status PrioritizedPlanner::plan(Span<const AgentQuery> agents, const PrioritizedParams& params, const Budget& budget,
                                PrioritizedStats* stats) {
  if (stats == nullptr) return Status::kInvalidArgument;
  *stats = PrioritizedStats{};
  if (!configured_) return Status::kNotConfigured;
  const uint32_t n = static_cast<uint32_t>(agents.size());
  const uint32_t horizon = params.horizon_quanta == 0 ? config_.max_horizon_quanta : params.horizon_quanta;
  if (n == 0 || n > config_.max_agents || horizon > config_.max_horizon_quanta || !(params.quantum_tdr > 0.0f) ||
      !detail::is_finite(params.quantum_tdr) || !(params.delta_m > 0.0f) || !detail::is_finite(params.delta_m) ||
      params.link_k == 0 || params.link_k > config_.max_link_k || params.max_orders == 0 ||
      params.max_orders > kMaxOrders || !(params.link_max_cost > 0.0f)) {
    return Status::kInvalidArgument;
  }
  for (const AgentQuery& q : agents) {
    if (q.start_state == nullptr || q.goal_state == nullptr || q.start_embedding == nullptr ||
        q.goal_embedding == nullptr) {
      return Status::kInvalidArgument;
    }
  }
  params_ = params;
  horizon_ = horizon;
  agent_count_ = n;
  queries_ = agents.data();
  XD_RETURN_IF_ERROR(table_.reset(horizon, params.delta_m));
  XD_RETURN_IF_ERROR(empty_table_.reset(horizon, params.delta_m));
  for (uint32_t a = 0; a < n; ++a) prepare_agent(a, agents[a]);

  // First order: longest shortest path first (ties: lower index), plannable agents only matter.
  const uint32_t v2 = graph_.vertex_count + 2;
  for (uint32_t a = 0; a < n; ++a) order_[a] = a;
  for (uint32_t i = 1; i < n; ++i) {
    const uint32_t a = order_[i];
    const uint32_t ha = heuristic_[size_t{a} * v2 + start_local()];
    uint32_t j = i;
    while (j > 0) {
      const uint32_t hb = heuristic_[size_t{order_[j - 1]} * v2 + start_local()];
      const bool before = (ha != kNone && (hb == kNone || ha > hb));
      if (!before) break;
      order_[j] = order_[j - 1];
      --j;
    }
    order_[j] = a;
  }

  BudgetMeter meter(budget);
  Pcg32 rng(params.seed, 0x9e3779b97f4a7c15ull);
  const size_t h1 = size_t{horizon_} + 1, dim = graph_.state_dim;
  const size_t bank_stride = size_t{config_.max_agents} * h1 * dim;
  uint32_t best_bank = 0, best_exact = 0, best_cost = kNone;
  bool have_best = false;
  tried_count_ = 0;
  uint32_t orders = 0;
  while (orders < params.max_orders) {
    if (orders > 0 && meter.poll() != Status::kOk) break;
    tried_orders_[tried_count_++] = fnv1a64(order_.data(), sizeof(uint32_t) * n);
    ++orders;
    const uint32_t bank = have_best ? 1 - best_bank : 0;
    AgentPath* paths = bank_paths_.data() + size_t{bank} * config_.max_agents;
    float* bank_states = bank_states_.data() + bank * bank_stride;
    XD_RETURN_IF_ERROR(table_.reset(horizon_, params.delta_m));
    for (uint32_t a = 0; a < n; ++a) {
      paths[a] = AgentPath{};
      paths[a].outcome = static_cast<SearchOutcome>(static_outcome_[a]);
      if (paths[a].outcome != SearchOutcome::kExact) XD_RETURN_IF_ERROR(reserve_parked(a, table_));
    }
    uint32_t exact = 0, cost = 0, first_failed = kNone;
    bool stopped = false;
    for (uint32_t p = 0; p < n; ++p) {
      const uint32_t a = order_[p];
      if (static_cast<SearchOutcome>(static_outcome_[a]) != SearchOutcome::kExact) continue;
      if (stopped) {
        paths[a].outcome = SearchOutcome::kTimeout;
        continue;
      }
      paths[a].outcome = search(a, table_, meter, &paths[a], bank_states + size_t{a} * h1 * dim, stats);
      if (paths[a].outcome == SearchOutcome::kExact) {
        ++exact;
        cost += paths[a].arrival_quanta;
        XD_RETURN_IF_ERROR(reserve_path(paths[a], table_));
      } else {
        if (paths[a].outcome == SearchOutcome::kTimeout) stopped = true;
        if (first_failed == kNone && !stopped) first_failed = a;
        XD_RETURN_IF_ERROR(reserve_parked(a, table_));  // it will wait at its start
      }
    }
    if (!have_best || exact > best_exact || (exact == best_exact && cost < best_cost)) {
      have_best = true;
      best_bank = bank;
      best_exact = exact;
      best_cost = cost;
      for (uint32_t a = 0; a < n; ++a) best_order_[a] = order_[a];
    }
    if (stopped || first_failed == kNone) break;  // budget ended, or everyone planned
    next_order(first_failed, rng);
  }
  stats->budget_stop = meter.stop_reason();
  stats->orders_tried = orders;

  // The best order's failures get their unconstrained shortest path (kApproximate).
  AgentPath* best = bank_paths_.data() + size_t{best_bank} * config_.max_agents;
  float* best_states = bank_states_.data() + best_bank * bank_stride;
  for (uint32_t a = 0; a < n; ++a) {
    if (best[a].outcome != SearchOutcome::kApproximate) continue;
    const SearchOutcome o = search(a, empty_table_, meter, &best[a], best_states + size_t{a} * h1 * dim, stats);
    best[a].outcome = o == SearchOutcome::kExact ? SearchOutcome::kApproximate : SearchOutcome::kTimeout;
    if (o != SearchOutcome::kExact) best[a].states = Span<const float>();
  }
  paths_ = bank_paths_.subspan(size_t{best_bank} * config_.max_agents, n);
  for (uint32_t a = 0; a < n; ++a) {
    if (best[a].states.empty()) continue;
    if (best[a].outcome == SearchOutcome::kExact) ++stats->agents_exact;
    if (best[a].arrival_quanta > stats->makespan_quanta) stats->makespan_quanta = best[a].arrival_quanta;
    stats->sum_of_costs_quanta += best[a].arrival_quanta;
  }
  stats->order = Span<const uint32_t>(best_order_.data(), n);
  return Status::kOk;
}

}  // namespace xd::planners
