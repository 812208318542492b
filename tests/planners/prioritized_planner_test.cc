// Prioritized planning on hand-made graphs with known answers. Every plan is checked by an
// independent brute-force checker: positions at 64 sub-steps per quantum, all pairs, parked
// agents held at their goals up to the horizon.
#include "xd/planners/prioritized_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"

namespace xd::planners {
namespace {

// Points with undirected edges; embedding = position, so TDR cost = metres.
struct HandGraph {
  std::vector<float> states;
  std::vector<std::vector<std::pair<uint32_t, float>>> adjacency;
  std::vector<float> costs;
  std::vector<uint32_t> offsets, neighbors;
  GraphView view;

  uint32_t add(float x, float y) {
    states.push_back(x);
    states.push_back(y);
    adjacency.emplace_back();
    return static_cast<uint32_t>(adjacency.size() - 1);
  }
  void connect(uint32_t a, uint32_t b) {
    const float c = std::hypot(states[2 * a] - states[2 * b], states[2 * a + 1] - states[2 * b + 1]);
    adjacency[a].push_back({b, c});
    adjacency[b].push_back({a, c});
  }
  const GraphView& finish() {
    offsets.assign(1, 0);
    for (const auto& row : adjacency) {
      for (const auto& [w, c] : row) {
        neighbors.push_back(w);
        costs.push_back(c);
      }
      offsets.push_back(static_cast<uint32_t>(neighbors.size()));
    }
    view.vertex_count = static_cast<uint32_t>(adjacency.size());
    view.state_dim = 2;
    view.embed_dim = 2;
    view.states = Span<const float>(states.data(), states.size());
    view.embeddings = view.states;
    view.row_offsets = Span<const uint32_t>(offsets.data(), offsets.size());
    view.neighbors = Span<const uint32_t>(neighbors.data(), neighbors.size());
    view.costs = Span<const float>(costs.data(), costs.size());
    return view;
  }
};

// A corridor x = 0 .. 10 (1 m apart) with a siding (3, 2) above x = 3.
HandGraph corridor_with_siding() {
  HandGraph g;
  for (int x = 0; x <= 10; ++x) g.add(static_cast<float>(x), 0.0f);
  for (uint32_t x = 0; x < 10; ++x) g.connect(x, x + 1);
  const uint32_t siding = g.add(3.0f, 2.0f);
  g.connect(3, siding);
  return g;
}

struct Fixture {
  std::vector<uint8_t> buffer;
  std::unique_ptr<Arena> arena;
  PrioritizedPlanner planner;
  std::vector<float> points;  // start x, y, goal x, y per agent (also the embeddings)
  std::vector<AgentQuery> queries;

  Fixture(const GraphView& graph, const PrioritizedConfig& config) {
    buffer.assign(PrioritizedPlanner::arena_bytes(graph, config), 0);
    arena = std::make_unique<Arena>(buffer.data(), buffer.size());
    EXPECT_EQ(planner.configure(graph, *arena, config), Status::kOk);
  }
  void agents(const std::vector<float>& start_goal_xyxy) {
    points = start_goal_xyxy;
    queries.clear();
    for (size_t a = 0; a * 4 < points.size(); ++a) {
      const float* p = points.data() + 4 * a;
      queries.push_back(AgentQuery{p, p + 2, p, p + 2});
    }
  }
  Status plan(const PrioritizedParams& params, PrioritizedStats* stats, const Budget& budget = Budget()) {
    return planner.plan(Span<const AgentQuery>(queries.data(), queries.size()), params, budget, stats);
  }
};

// Agent a's position at continuous time t (quanta), parked at its last state afterwards.
void position_at(const AgentPath& p, double t, float* xy) {
  const uint32_t last = p.arrival_quanta;
  if (t >= last) {
    xy[0] = p.states[2 * last];
    xy[1] = p.states[2 * last + 1];
    return;
  }
  const uint32_t i = static_cast<uint32_t>(t);
  const float u = static_cast<float>(t - i);
  for (int d = 0; d < 2; ++d) xy[d] = p.states[2 * i + d] + u * (p.states[2 * (i + 1) + d] - p.states[2 * i + d]);
}

// The smallest distance between any two agents with paths, over [0, horizon].
double brute_force_min_distance(const PrioritizedPlanner& planner, uint32_t agents, uint32_t horizon) {
  double best = 1e30;
  for (uint32_t a = 0; a < agents; ++a) {
    for (uint32_t b = a + 1; b < agents; ++b) {
      if (planner.path(a).states.empty() || planner.path(b).states.empty()) continue;
      for (uint32_t s = 0; s <= horizon * 64; ++s) {
        float pa[2], pb[2];
        position_at(planner.path(a), s / 64.0, pa);
        position_at(planner.path(b), s / 64.0, pb);
        best = std::min(best, std::hypot(double(pa[0]) - pb[0], double(pa[1]) - pb[1]));
      }
    }
  }
  return best;
}

PrioritizedParams unit_params() {
  PrioritizedParams p;
  p.quantum_tdr = 1.0f;
  p.delta_m = 1.4f;
  p.horizon_quanta = 60;
  p.link_k = 1;
  p.link_max_cost = 0.5f;
  return p;
}

TEST(PrioritizedPlanner, TwoAgentsSwapThroughACorridorWithASiding) {
  HandGraph g = corridor_with_siding();
  PrioritizedConfig config;
  config.max_agents = 2;
  config.max_horizon_quanta = 64;
  Fixture f(g.finish(), config);
  f.agents({0, 0, 10, 0, /* agent 1 */ 10, 0, 0, 0});
  PrioritizedStats stats;
  ASSERT_EQ(f.plan(unit_params(), &stats), Status::kOk);
  ASSERT_EQ(f.planner.path(0).outcome, SearchOutcome::kExact);
  ASSERT_EQ(f.planner.path(1).outcome, SearchOutcome::kExact);
  // Order 0 then 1 fails (agent 1 cannot reach the siding in time); 1 first works: agent 1
  // drives straight (1 link + 10 edges + 1 link = 12 quanta), agent 0 waits in the siding.
  EXPECT_EQ(stats.orders_tried, 2u);
  EXPECT_EQ(stats.order[0], 1u);
  // The two zero-length links (start and goal coincide with corridor vertices) take one
  // quantum each without motion: they count as waits.
  EXPECT_EQ(f.planner.path(1).arrival_quanta, 12u);
  EXPECT_EQ(f.planner.path(1).waits, 2u);
  // Agent 0 reaches the siding at t = 6; agent 1 passes x = 3 at t = 8, so agent 0 can start
  // down at t = 8 at the earliest (closest approach then sqrt(2) m at t = 9), is back on the
  // corridor at t = 10 and at its goal 7 + 1 quanta later: 18, the optimum.
  EXPECT_EQ(f.planner.path(0).arrival_quanta, 18u);
  bool used_siding = false;
  for (uint32_t t = 0; t <= f.planner.path(0).arrival_quanta; ++t) used_siding |= f.planner.path(0).states[2 * t + 1] > 1.9f;
  EXPECT_TRUE(used_siding);
  EXPECT_GE(brute_force_min_distance(f.planner, 2, 60), 1.4 - 1e-4);
  EXPECT_EQ(stats.makespan_quanta, f.planner.path(0).arrival_quanta);
  EXPECT_EQ(stats.sum_of_costs_quanta, f.planner.path(0).arrival_quanta + 12u);
}

TEST(PrioritizedPlanner, WithoutASidingTheSwapFailsAndTheFallbackIsApproximate) {
  HandGraph g;
  for (int x = 0; x <= 10; ++x) g.add(static_cast<float>(x), 0.0f);
  for (uint32_t x = 0; x < 10; ++x) g.connect(x, x + 1);
  PrioritizedConfig config;
  config.max_agents = 2;
  config.max_horizon_quanta = 64;
  Fixture f(g.finish(), config);
  f.agents({0, 0, 10, 0, 10, 0, 0, 0});
  PrioritizedStats stats;
  PrioritizedParams params = unit_params();
  params.max_orders = 4;
  ASSERT_EQ(f.plan(params, &stats), Status::kOk);
  EXPECT_EQ(stats.agents_exact, 1u);
  EXPECT_EQ(stats.orders_tried, 4u);  // both orders, then shuffles that repeat them
  const uint32_t exact = f.planner.path(0).outcome == SearchOutcome::kExact ? 0 : 1;
  EXPECT_EQ(f.planner.path(exact).outcome, SearchOutcome::kExact);
  EXPECT_EQ(f.planner.path(1 - exact).outcome, SearchOutcome::kApproximate);
  EXPECT_EQ(f.planner.path(1 - exact).arrival_quanta, 12u);  // its own shortest path, conflicts and all
  EXPECT_LT(brute_force_min_distance(f.planner, 2, 60), 1.4);
}

TEST(PrioritizedPlanner, ACrossingAgentIsDelayedByTheKnownTwoQuanta) {
  // A plus: agent 0 goes west -> east, agent 1 south -> north through the same centre.
  HandGraph g;
  std::vector<uint32_t> row, column;
  for (int i = -5; i <= 5; ++i) row.push_back(g.add(static_cast<float>(i), 0.0f));
  for (int i = -5; i <= 5; ++i) column.push_back(i == 0 ? row[5] : g.add(0.0f, static_cast<float>(i)));
  for (size_t i = 0; i + 1 < row.size(); ++i) g.connect(row[i], row[i + 1]);
  for (size_t i = 0; i + 1 < column.size(); ++i) g.connect(column[i], column[i + 1]);
  PrioritizedConfig config;
  config.max_agents = 2;
  config.max_horizon_quanta = 64;
  Fixture f(g.finish(), config);
  f.agents({-5, 0, 5, 0, 0, -5, 0, 5});
  PrioritizedStats stats;
  ASSERT_EQ(f.plan(unit_params(), &stats), Status::kOk);
  ASSERT_EQ(stats.agents_exact, 2u);
  EXPECT_EQ(stats.orders_tried, 1u);
  // Same lengths: agent 0 first drives straight (12); agent 1 must let it pass the centre.
  EXPECT_EQ(f.planner.path(0).arrival_quanta, 12u);
  // Delayed by one quantum, agent 1 would pass sqrt(0.5) m from agent 0; by two, sqrt(2) m.
  EXPECT_EQ(f.planner.path(1).arrival_quanta, 14u);
  EXPECT_GE(brute_force_min_distance(f.planner, 2, 60), 1.4 - 1e-4);
}

TEST(PrioritizedPlanner, StaticFailuresAreReportedPerAgent) {
  HandGraph g = corridor_with_siding();
  g.add(50.0f, 50.0f);  // an island: a goal there is unreachable
  PrioritizedConfig config;
  config.max_agents = 3;
  config.max_horizon_quanta = 64;
  Fixture f(g.finish(), config);
  const float nan = std::nanf("");
  f.agents({0, 0, 10, 0, /* unreachable */ 10, 0, 50, 50, /* invalid */ nan, 0, 5, 0});
  PrioritizedStats stats;
  ASSERT_EQ(f.plan(unit_params(), &stats), Status::kOk);
  EXPECT_EQ(f.planner.path(1).outcome, SearchOutcome::kUnreachable);
  EXPECT_EQ(f.planner.path(2).outcome, SearchOutcome::kInvalidStart);
  // Agent 0 cannot pass agent 1, which stays parked at (10, 0) = agent 0's goal.
  EXPECT_EQ(f.planner.path(0).outcome, SearchOutcome::kApproximate);
  f.agents({0, 0, 9, 30});  // no vertex within the link radius of the goal
  ASSERT_EQ(f.plan(unit_params(), &stats), Status::kOk);
  EXPECT_EQ(f.planner.path(0).outcome, SearchOutcome::kInvalidGoal);
}

TEST(PrioritizedPlanner, AParkedAgentIsAnObstacleTheOthersDetourAround) {
  // A corridor x = 0 .. 10 with a bypass at y = 4 from x = 3 to x = 7. Agent 1 is parked at
  // (5, 0) (a vehicle that dropped out): agent 0 must take the bypass, 3 + 4 + 4 + 4 + 3 = 18
  // quanta, plus one for each of its start and goal links (20; straight it would be 12).
  HandGraph g;
  for (int x = 0; x <= 10; ++x) g.add(static_cast<float>(x), 0.0f);
  for (uint32_t x = 0; x < 10; ++x) g.connect(x, x + 1);
  uint32_t previous = 3;
  for (int x = 3; x <= 7; ++x) {
    const uint32_t v = g.add(static_cast<float>(x), 4.0f);
    g.connect(previous, v);
    previous = v;
  }
  g.connect(previous, 7);
  PrioritizedConfig config;
  config.max_agents = 2;
  config.max_horizon_quanta = 64;
  Fixture f(g.finish(), config);
  const float nan = std::nanf("");
  f.agents({0, 0, 10, 0, /* parked; its goal is ignored */ 5, 0, nan, nan});
  f.queries[1].parked = true;
  PrioritizedStats stats;
  ASSERT_EQ(f.plan(unit_params(), &stats), Status::kOk);
  const AgentPath& p = f.planner.path(0);
  ASSERT_EQ(p.outcome, SearchOutcome::kExact);
  EXPECT_EQ(p.arrival_quanta, 20u);
  EXPECT_EQ(f.planner.path(1).outcome, SearchOutcome::kUnreachable);
  EXPECT_TRUE(f.planner.path(1).states.empty());
  double closest = 1e30;
  for (uint32_t s = 0; s <= 20 * 64; ++s) {
    float xy[2];
    position_at(p, s / 64.0, xy);
    closest = std::min(closest, std::hypot(double(xy[0]) - 5.0, double(xy[1])));
  }
  EXPECT_GE(closest, 1.4 - 1e-4);
  // Without the flag the same agent 1 is judged on its (NaN) goal: an invalid goal.
  f.queries[1].parked = false;
  ASSERT_EQ(f.plan(unit_params(), &stats), Status::kOk);
  EXPECT_EQ(f.planner.path(1).outcome, SearchOutcome::kInvalidGoal);
}

TEST(PrioritizedPlanner, RejectsMisuse) {
  HandGraph g = corridor_with_siding();
  PrioritizedConfig config;
  config.max_agents = 2;
  config.max_horizon_quanta = 64;
  PrioritizedPlanner unconfigured;
  PrioritizedStats stats;
  EXPECT_EQ(unconfigured.plan(Span<const AgentQuery>(), unit_params(), Budget(), &stats), Status::kNotConfigured);
  Fixture f(g.finish(), config);
  f.agents({0, 0, 10, 0, 10, 0, 0, 0, 5, 0, 6, 0});  // 3 agents > max 2
  EXPECT_EQ(f.plan(unit_params(), &stats), Status::kInvalidArgument);
  f.agents({0, 0, 10, 0});
  PrioritizedParams p = unit_params();
  p.horizon_quanta = 65;
  EXPECT_EQ(f.plan(p, &stats), Status::kInvalidArgument);
  p = unit_params();
  p.quantum_tdr = 0.0f;
  EXPECT_EQ(f.plan(p, &stats), Status::kInvalidArgument);
  p = unit_params();
  p.delta_m = std::nanf("");
  EXPECT_EQ(f.plan(p, &stats), Status::kInvalidArgument);
  EXPECT_EQ(f.plan(unit_params(), nullptr), Status::kInvalidArgument);
  PrioritizedConfig bad = config;
  bad.max_agents = 0;
  std::vector<uint8_t> buf(1 << 16);
  Arena arena(buf.data(), buf.size());
  PrioritizedPlanner p2;
  EXPECT_EQ(p2.configure(g.view, arena, bad), Status::kInvalidArgument);
  Arena tiny(buf.data(), 64);
  EXPECT_EQ(p2.configure(g.view, tiny, config), Status::kArenaFull);
}

// A 7 x 7 lattice, 2 m apart, 6 agents with random distinct lattice starts and goals.
struct Lattice {
  HandGraph g;
  Lattice() {
    for (int i = 0; i < 7; ++i) {
      for (int j = 0; j < 7; ++j) g.add(2.0f * j, 2.0f * i);
    }
    for (uint32_t i = 0; i < 7; ++i) {
      for (uint32_t j = 0; j < 7; ++j) {
        if (j + 1 < 7) g.connect(7 * i + j, 7 * i + j + 1);
        if (i + 1 < 7) g.connect(7 * i + j, 7 * (i + 1) + j);
      }
    }
    g.finish();
  }
  static std::vector<float> problems(uint64_t seed, int agents) {
    Pcg32 rng(seed);
    std::vector<uint32_t> cells(49);
    for (uint32_t i = 0; i < 49; ++i) cells[i] = i;
    for (uint32_t i = 48; i > 0; --i) std::swap(cells[i], cells[rng.bounded(i + 1)]);
    std::vector<float> out;
    for (int a = 0; a < agents; ++a) {
      for (uint32_t c : {cells[a], cells[agents + a]}) {
        out.push_back(2.0f * (c % 7));
        out.push_back(2.0f * (c / 7));
      }
    }
    return out;
  }
};

PrioritizedParams lattice_params() {
  PrioritizedParams p;
  p.quantum_tdr = 1.0f;
  p.delta_m = 1.4f;
  p.horizon_quanta = 120;
  p.link_k = 1;
  p.link_max_cost = 0.5f;
  p.max_orders = 16;
  return p;
}

TEST(PrioritizedPlanner, LatticeAgentsNeverConflictAllocateNothingAndRepeatBitForBit) {
  Lattice lattice;
  PrioritizedConfig config;
  config.max_agents = 6;
  config.max_horizon_quanta = 128;
  Fixture f(lattice.g.view, config), again(lattice.g.view, config);
  uint32_t exact_total = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    f.agents(Lattice::problems(seed, 6));
    again.agents(f.points);
    PrioritizedStats stats, stats_again;
    PrioritizedParams params = lattice_params();
    params.seed = seed;
    {
      test::AllocCounter counter;
      ASSERT_EQ(f.plan(params, &stats), Status::kOk);
      EXPECT_EQ(counter.allocations(), 0u);
    }
    ASSERT_EQ(again.plan(params, &stats_again), Status::kOk);
    uint64_t hash = kFnv1a64Offset, hash_again = kFnv1a64Offset;
    for (uint32_t a = 0; a < 6; ++a) {
      const AgentPath& p = f.planner.path(a);
      const AgentPath& q = again.planner.path(a);
      hash = fnv1a64(p.states.data(), p.states.size() * sizeof(float), hash);
      hash_again = fnv1a64(q.states.data(), q.states.size() * sizeof(float), hash_again);
      EXPECT_EQ(p.outcome, q.outcome);
      // A path starts at the start and ends at the goal.
      ASSERT_FALSE(p.states.empty());
      EXPECT_EQ(p.states[0], f.points[4 * a]);
      EXPECT_EQ(p.states[2 * p.arrival_quanta + 1], f.points[4 * a + 3]);
    }
    EXPECT_EQ(hash, hash_again) << "seed " << seed;
    exact_total += stats.agents_exact;
    if (stats.agents_exact == 6) {
      EXPECT_GE(brute_force_min_distance(f.planner, 6, params.horizon_quanta), 1.4 - 1e-4) << "seed " << seed;
    }
  }
  EXPECT_GE(exact_total, 55u);  // an open lattice: nearly every agent plans conflict-free
}

TEST(PrioritizedPlanner, AnExhaustedBudgetGivesTimeouts) {
  Lattice lattice;
  PrioritizedConfig config;
  config.max_agents = 6;
  config.max_horizon_quanta = 128;
  Fixture f(lattice.g.view, config);
  f.agents(Lattice::problems(3, 6));
  Budget budget;
  budget.max_iterations = 5;
  PrioritizedStats stats;
  ASSERT_EQ(f.plan(lattice_params(), &stats, budget), Status::kOk);
  EXPECT_EQ(stats.budget_stop, Status::kIterationLimit);
  uint32_t timeouts = 0;
  for (uint32_t a = 0; a < 6; ++a) timeouts += f.planner.path(a).outcome == SearchOutcome::kTimeout;
  EXPECT_GE(timeouts, 5u);
}

TEST(ReservationTable, ClosestApproachIsContinuous) {
  // Two points crossing head-on between samples: the samples are 2 m apart, the pass is 0.
  EXPECT_NEAR(closest_approach_sq(-1, 0, 1, 0, 1, 0, -1, 0), 0.0f, 1e-6f);
  EXPECT_NEAR(closest_approach_sq(0, 0, 0, 0, 3, 4, 3, 4), 25.0f, 1e-5f);
  std::vector<uint8_t> buf(ReservationTable::arena_bytes(2, 8));
  Arena arena(buf.data(), buf.size());
  ReservationTable table;
  ASSERT_EQ(table.configure(arena, 2, 8), Status::kOk);
  ASSERT_EQ(table.reset(8, 1.4f), Status::kOk);
  const ReservedSample path[] = {{0, 0, 1, 2}, {2, 0, 2, 3}, {4, 0, 3, 3}};
  ASSERT_EQ(table.reserve(Span<const ReservedSample>(path, 3)), Status::kOk);
  EXPECT_FALSE(table.segment_free(3, 0, 1, 0, 0));    // head-on through it
  EXPECT_TRUE(table.segment_free(0, 5, 2, 5, 0));
  EXPECT_FALSE(table.segment_free(4, 1, 4, 1, 7));    // it is parked at (4, 0)
  EXPECT_TRUE(table.swap_conflict(3, 2, 0, 2));
  EXPECT_FALSE(table.swap_conflict(3, 2, 2, 4));
  EXPECT_EQ(table.last_time_near(0, 0.5f), 1);
  EXPECT_EQ(table.last_time_near(4, 0), 8);  // parked: until the horizon
  EXPECT_EQ(table.last_time_near(20, 0), -1);
  EXPECT_EQ(table.reserve(Span<const ReservedSample>()), Status::kInvalidArgument);
  ASSERT_EQ(table.reserve(Span<const ReservedSample>(path, 1)), Status::kOk);
  EXPECT_EQ(table.reserve(Span<const ReservedSample>(path, 1)), Status::kCapacityExceeded);
  EXPECT_EQ(table.reset(9, 1.4f), Status::kInvalidArgument);
}

}  // namespace
}  // namespace xd::planners
