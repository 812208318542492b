#include "xd/planners/route_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "alloc_counter.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"

namespace xd::planners {
namespace {

// A test graph whose embedding is the position itself, so TDR cost = Euclidean length.
struct TestGraph {
  std::vector<float> states, embeddings, costs;
  std::vector<uint32_t> offsets, neighbors;
  GraphView view;
  uint32_t n = 0;

  // Random points in [0, 10]^2 connected to all neighbours within `radius`, except across the
  // "wall" x = 5 when wall_gap is false.
  TestGraph(uint32_t count, float radius, uint64_t seed, bool wall_gap = true) : n(count) {
    Pcg32 rng(seed);
    for (uint32_t i = 0; i < n; ++i) {
      states.push_back(static_cast<float>(rng.uniform(0, 10)));
      states.push_back(static_cast<float>(rng.uniform(0, 10)));
    }
    embeddings = states;
    offsets.push_back(0);
    for (uint32_t i = 0; i < n; ++i) {
      for (uint32_t j = 0; j < n; ++j) {
        if (i == j) continue;
        const float dx = states[2 * i] - states[2 * j], dy = states[2 * i + 1] - states[2 * j + 1];
        const float d = std::sqrt(dx * dx + dy * dy);
        const bool crosses = (states[2 * i] < 5) != (states[2 * j] < 5);
        if (d <= radius && (wall_gap || !crosses)) {
          neighbors.push_back(j);
          costs.push_back(d);
        }
      }
      offsets.push_back(static_cast<uint32_t>(neighbors.size()));
    }
    view.vertex_count = n;
    view.state_dim = 2;
    view.embed_dim = 2;
    view.states = Span<const float>(states.data(), states.size());
    view.embeddings = Span<const float>(embeddings.data(), embeddings.size());
    view.row_offsets = Span<const uint32_t>(offsets.data(), offsets.size());
    view.neighbors = Span<const uint32_t>(neighbors.data(), neighbors.size());
    view.costs = Span<const float>(costs.data(), costs.size());
  }

  // Plain O(V^2) Dijkstra with virtual start/goal links, the reference for A*. Links and edges
  // for which blocked(state_a, state_b) is true are left out (raw states; nullptr: none).
  double reference_cost(const float* s, const float* g, uint32_t k, float max_link,
                        const EdgeBlocks* blocked = nullptr) const {
    auto cut = [&](const float* a, const float* b) {
      return blocked != nullptr && blocked->pair_blocked(a, b);
    };
    const uint32_t start = n, goal = n + 1;
    std::vector<std::vector<std::pair<uint32_t, double>>> adj(n + 2);
    for (uint32_t v = 0; v < n; ++v) {
      for (uint32_t e = offsets[v]; e < offsets[v + 1]; ++e) {
        if (!cut(&states[2 * v], &states[2 * neighbors[e]])) adj[v].push_back({neighbors[e], costs[e]});
      }
    }
    auto knn = [&](const float* q) {
      std::vector<std::pair<double, uint32_t>> d;
      for (uint32_t v = 0; v < n; ++v) {
        if (cut(q, &states[2 * v])) continue;
        const double dist = std::hypot(double{q[0]} - embeddings[2 * v], double{q[1]} - embeddings[2 * v + 1]);
        if (dist <= max_link) d.push_back({dist, v});
      }
      std::sort(d.begin(), d.end());
      d.resize(std::min<size_t>(d.size(), k));
      return d;
    };
    for (auto [d, v] : knn(s)) adj[start].push_back({v, d});
    for (auto [d, v] : knn(g)) adj[v].push_back({goal, d});
    const double direct = std::hypot(double{s[0]} - g[0], double{s[1]} - g[1]);
    if (direct <= max_link && !cut(s, g)) adj[start].push_back({goal, direct});
    std::vector<double> dist(n + 2, std::numeric_limits<double>::infinity());
    std::vector<bool> done(n + 2, false);
    dist[start] = 0;
    for (;;) {
      uint32_t best = n + 2;
      for (uint32_t v = 0; v < n + 2; ++v) {
        if (!done[v] && dist[v] < std::numeric_limits<double>::infinity() && (best == n + 2 || dist[v] < dist[best])) best = v;
      }
      if (best == n + 2) break;
      done[best] = true;
      for (auto [to, c] : adj[best]) dist[to] = std::min(dist[to], dist[best] + c);
    }
    return dist[goal];
  }
};

class RouteSearchTest : public ::testing::Test {
 protected:
  void configure(const TestGraph& g, uint32_t k = 8) {
    buffer_.assign(RouteSearch::arena_bytes(g.n, k), 0);
    arena_ = std::make_unique<Arena>(buffer_.data(), buffer_.size());
    ASSERT_EQ(search_.configure(g.view, *arena_, k), Status::kOk);
    arena_->seal();
  }
  std::vector<uint8_t> buffer_;
  std::unique_ptr<Arena> arena_;
  RouteSearch search_;
};

TEST_F(RouteSearchTest, AStarMatchesReferenceDijkstraOnRandomGraphs) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    TestGraph g(300, 1.2f, seed);
    configure(g);
    Pcg32 rng(seed + 100);
    for (int trial = 0; trial < 10; ++trial) {
      const float s[2] = {static_cast<float>(rng.uniform(0, 10)), static_cast<float>(rng.uniform(0, 10))};
      const float goal[2] = {static_cast<float>(rng.uniform(0, 10)), static_cast<float>(rng.uniform(0, 10))};
      InsertionParams p;
      p.k = 8;
      p.max_link_cost = 1.5f;
      Route route;
      SearchStats stats;
      const SearchOutcome outcome = search_.search(s, goal, p, Budget{}, &route, &stats);
      const double expect = g.reference_cost(s, goal, 8, 1.5f);
      if (std::isinf(expect)) {
        EXPECT_NE(outcome, SearchOutcome::kExact);
        continue;
      }
      ASSERT_EQ(outcome, SearchOutcome::kExact) << "seed " << seed << " trial " << trial;
      EXPECT_NEAR(route.total_cost(), expect, 1e-3 * expect + 1e-4);
      EXPECT_EQ(route.vertices[0], search_.start_id());
      EXPECT_EQ(route.vertices[route.size() - 1], search_.goal_id());
      for (uint32_t i = 1; i < route.size(); ++i) EXPECT_GE(route.cumulative_cost[i], route.cumulative_cost[i - 1]);
    }
  }
}

TEST_F(RouteSearchTest, SeparatedComponentsAreUnreachableWithBestSoFar) {
  TestGraph g(300, 1.2f, 7, /*wall_gap=*/false);
  configure(g);
  const float s[2] = {1, 5}, goal[2] = {9, 5};
  InsertionParams p;
  p.k = 8;
  p.max_link_cost = 1.5f;
  Route route;
  SearchStats stats;
  EXPECT_EQ(search_.search(s, goal, p, Budget{}, &route, &stats), SearchOutcome::kUnreachable);
  ASSERT_GT(route.size(), 1u);
  const uint32_t last = route.vertices[route.size() - 1];
  EXPECT_LT(g.states[2 * last], 5.0f);  // stays on the start's side
  EXPECT_GT(g.states[2 * last], 3.5f);  // and gets as close to the goal as it can
}

TEST_F(RouteSearchTest, BudgetGivesApproximateOrTimeout) {
  TestGraph g(400, 1.0f, 3);
  configure(g);
  const float s[2] = {0.5f, 0.5f}, goal[2] = {9.5f, 9.5f};
  InsertionParams p;
  p.k = 8;
  p.max_link_cost = 1.5f;
  Route route;
  SearchStats stats;
  Budget budget;
  budget.max_iterations = 20;
  EXPECT_EQ(search_.search(s, goal, p, budget, &route, &stats), SearchOutcome::kApproximate);
  EXPECT_EQ(stats.expansions, 20u);
  EXPECT_EQ(stats.budget_stop, Status::kIterationLimit);
  EXPECT_GT(route.size(), 1u);
  budget.max_iterations = 0;
  EXPECT_EQ(search_.search(s, goal, p, budget, &route, &stats), SearchOutcome::kTimeout);
  EXPECT_EQ(route.size(), 0u);

  ManualClock clock;
  Budget timed;
  timed.clock = &clock;
  timed.deadline = Deadline::after(clock, 0);  // already expired
  EXPECT_EQ(search_.search(s, goal, p, timed, &route, &stats), SearchOutcome::kTimeout);
  EXPECT_EQ(stats.budget_stop, Status::kDeadlineExceeded);
}

TEST_F(RouteSearchTest, InvalidStartsAndGoals) {
  TestGraph g(200, 1.2f, 4);
  configure(g);
  InsertionParams p;
  p.k = 8;
  p.max_link_cost = 1.0f;
  Route route;
  SearchStats stats;
  const float ok[2] = {5, 5};
  const float nan_state[2] = {std::nanf(""), 1};
  const float far[2] = {100, 100};
  EXPECT_EQ(search_.search(nan_state, ok, p, Budget{}, &route, &stats), SearchOutcome::kInvalidStart);
  EXPECT_EQ(search_.search(far, ok, p, Budget{}, &route, &stats), SearchOutcome::kInvalidStart);
  EXPECT_EQ(search_.search(ok, nan_state, p, Budget{}, &route, &stats), SearchOutcome::kInvalidGoal);
  EXPECT_EQ(search_.search(ok, far, p, Budget{}, &route, &stats), SearchOutcome::kInvalidGoal);
  const float inf_state[2] = {std::numeric_limits<float>::infinity(), 0};
  EXPECT_EQ(search_.search(ok, inf_state, p, Budget{}, &route, &stats), SearchOutcome::kInvalidGoal);
  EXPECT_EQ(route.size(), 0u);
}

TEST_F(RouteSearchTest, SearchAllocatesNothingAndIsDeterministic) {
  TestGraph g(500, 1.0f, 11);
  configure(g);
  InsertionParams p;
  p.k = 8;
  p.max_link_cost = 1.5f;
  uint64_t hashes[2] = {};
  for (uint64_t& hash : hashes) {
    Pcg32 rng(5);
    test::AllocCounter counter;
    hash = kFnv1a64Offset;
    for (int trial = 0; trial < 20; ++trial) {
      const float s[2] = {static_cast<float>(rng.uniform(0, 10)), static_cast<float>(rng.uniform(0, 10))};
      const float goal[2] = {static_cast<float>(rng.uniform(0, 10)), static_cast<float>(rng.uniform(0, 10))};
      Route route;
      SearchStats stats;
      (void)search_.search(s, goal, p, Budget{}, &route, &stats);
      hash = fnv1a64(route.vertices.data(), route.vertices.size_bytes(), hash);
      hash = fnv1a64(route.cumulative_cost.data(), route.cumulative_cost.size_bytes(), hash);
    }
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
}

// EdgeBlocks on the test graph (positions = embeddings), with their own arena.
struct Blocks {
  explicit Blocks(const TestGraph& g)
      : buffer(EdgeBlocks::arena_bytes(g.view.edge_count())), arena(buffer.data(), buffer.size()) {
    EXPECT_EQ(blocks.configure(g.view, arena), Status::kOk);
    arena.seal();
  }
  std::vector<uint8_t> buffer;
  Arena arena;
  EdgeBlocks blocks;
};

bool near(const float* x, const float* c, float r) {
  return std::hypot(double{x[0]} - c[0], double{x[1]} - c[1]) <= r;
}

TEST(EdgeBlocks, BlockMarksExactlyTheEdgesBetweenTheTwoBallsInBothDirections) {
  TestGraph g(300, 1.2f, 21);
  Blocks b(g);
  const float a[2] = {4.0f, 5.0f}, c[2] = {5.8f, 5.2f};
  uint32_t added = 0;
  {
    test::AllocCounter counter;
    ASSERT_EQ(b.blocks.block(a, c, 0.8f, &added), Status::kOk);  // 0.8 < half of 1.81: kept
    EXPECT_EQ(counter.allocations(), 0u);
  }
  uint32_t expected = 0;
  for (uint32_t v = 0; v < g.n; ++v) {
    for (uint32_t e = g.offsets[v]; e < g.offsets[v + 1]; ++e) {
      const float* x = &g.states[2 * v];
      const float* y = &g.states[2 * g.neighbors[e]];
      const bool between = (near(x, a, 0.8f) && near(y, c, 0.8f)) || (near(x, c, 0.8f) && near(y, a, 0.8f));
      EXPECT_EQ(b.blocks.edge_blocked(e), between) << "edge " << v << " -> " << g.neighbors[e];
      expected += between ? 1 : 0;
    }
  }
  EXPECT_GT(expected, 0u);  // the balls are chosen to hold linked vertices
  EXPECT_EQ(added, expected);
  EXPECT_EQ(b.blocks.edges_blocked(), expected);
  EXPECT_EQ(b.blocks.count(), 1u);
  // The same block again marks nothing new; links follow the same rule as edges.
  ASSERT_EQ(b.blocks.block(c, a, 0.8f, &added), Status::kOk);
  EXPECT_EQ(added, 0u);
  const float in_a[2] = {4.6f, 5.0f}, in_c[2] = {5.2f, 5.2f}, elsewhere[2] = {1.0f, 1.0f};
  EXPECT_TRUE(b.blocks.pair_blocked(in_a, in_c));
  EXPECT_TRUE(b.blocks.pair_blocked(in_c, in_a));
  EXPECT_FALSE(b.blocks.pair_blocked(in_a, elsewhere));
  EXPECT_FALSE(b.blocks.pair_blocked(in_a, in_a));  // within one ball: not across the block
  b.blocks.clear();
  EXPECT_EQ(b.blocks.count(), 0u);
  EXPECT_EQ(b.blocks.edges_blocked(), 0u);
  for (uint32_t e = 0; e < g.view.edge_count(); ++e) EXPECT_FALSE(b.blocks.edge_blocked(e));
  // A radius beyond half the distance is capped there: the balls never overlap.
  const float near_a[2] = {4.5f, 5.0f};  // 0.5 apart: r = 0.25
  ASSERT_EQ(b.blocks.block(a, near_a, 5.0f, nullptr), Status::kOk);
  const float x[2] = {4.1f, 5.0f}, y[2] = {3.9f, 5.0f}, z[2] = {4.6f, 5.0f}, w[2] = {4.25f, 5.3f};
  EXPECT_FALSE(b.blocks.pair_blocked(x, y));  // both within 0.25 of a
  EXPECT_TRUE(b.blocks.pair_blocked(x, z));   // z is 0.1 from (4.5, 5)
  EXPECT_FALSE(b.blocks.pair_blocked(w, z));  // w is 0.39 from both centres: in neither ball
}

TEST(EdgeBlocks, RefusesBadInputAndKeepsItsBlocksWhenFull) {
  TestGraph g(100, 1.5f, 22);
  Blocks b(g);
  const float a[2] = {1, 1}, c[2] = {2, 2}, nan_state[2] = {std::nanf(""), 0};
  uint32_t added = 7;
  EXPECT_EQ(b.blocks.block(nan_state, c, 1.0f, &added), Status::kInvalidArgument);
  EXPECT_EQ(added, 0u);
  EXPECT_EQ(b.blocks.block(a, c, 0.0f, nullptr), Status::kInvalidArgument);
  EXPECT_EQ(b.blocks.block(a, c, std::numeric_limits<float>::infinity(), nullptr), Status::kInvalidArgument);
  EXPECT_EQ(b.blocks.block(a, nullptr, 1.0f, nullptr), Status::kInvalidArgument);
  EXPECT_EQ(b.blocks.block(a, a, 1.0f, nullptr), Status::kInvalidArgument);  // no edge to block
  EXPECT_EQ(b.blocks.count(), 0u);
  for (uint32_t i = 0; i < EdgeBlocks::kMaxBlocks; ++i)
    ASSERT_EQ(b.blocks.block(a, c, 0.5f, nullptr), Status::kOk);
  const uint32_t edges = b.blocks.edges_blocked();
  EXPECT_EQ(b.blocks.block(c, a, 3.0f, nullptr), Status::kCapacityExceeded);
  EXPECT_EQ(b.blocks.count(), EdgeBlocks::kMaxBlocks);
  EXPECT_EQ(b.blocks.edges_blocked(), edges);
  EdgeBlocks unconfigured;
  EXPECT_EQ(unconfigured.block(a, c, 1.0f, nullptr), Status::kNotConfigured);
  std::vector<uint8_t> small(4);
  Arena tiny(small.data(), small.size());
  EXPECT_EQ(unconfigured.configure(g.view, tiny), Status::kArenaFull);
}

TEST_F(RouteSearchTest, BlockedEdgesAndLinksAreAvoidedAsIfAbsent) {
  for (uint64_t seed = 31; seed <= 34; ++seed) {
    TestGraph g(300, 1.2f, seed);
    configure(g);
    Blocks b(g);
    InsertionParams p;
    p.k = 8;
    p.max_link_cost = 1.2f;
    const float s[2] = {1.0f, 5.0f}, goal[2] = {9.0f, 5.0f};
    Route route;
    SearchStats stats;
    ASSERT_EQ(search_.search(s, goal, p, Budget{}, &route, &stats), SearchOutcome::kExact);
    const float unblocked = route.total_cost();
    // Block the route's edge across x = 5, with balls that take in its neighbours too.
    uint32_t cross = 0;
    for (uint32_t i = 1; i < route.size(); ++i) {
      if (g.states[2 * route.vertices[i - 1]] < 5 && g.states[2 * route.vertices[i]] >= 5) cross = i;
    }
    ASSERT_GT(cross, 0u);
    const float* u = &g.states[2 * route.vertices[cross - 1]];
    const float* v = &g.states[2 * route.vertices[cross]];
    ASSERT_EQ(b.blocks.block(u, v, 0.7f, nullptr), Status::kOk);
    SearchBlocks blocked{&b.blocks, s, goal};
    ASSERT_EQ(search_.search(s, goal, p, Budget{}, &route, &stats, blocked), SearchOutcome::kExact);
    EXPECT_NEAR(route.total_cost(), g.reference_cost(s, goal, 8, 1.2f, &b.blocks), 1e-3) << "seed " << seed;
    EXPECT_GE(route.total_cost(), unblocked);
    for (uint32_t i = 2; i + 1 < route.size(); ++i) {  // graph edges only (not the virtual ends)
      EXPECT_FALSE(
          b.blocks.pair_blocked(&g.states[2 * route.vertices[i - 1]], &g.states[2 * route.vertices[i]]));
    }
  }
}

// Vertices at x = 1, 2, ..., 6 on y = 0, each linked to the next; embedding = position.
struct LineGraph {
  LineGraph() {
    for (uint32_t i = 0; i < 6; ++i) states.insert(states.end(), {static_cast<float>(i + 1), 0.0f});
    offsets.push_back(0);
    for (uint32_t i = 0; i < 6; ++i) {
      if (i > 0) neighbors.push_back(i - 1), costs.push_back(1.0f);
      if (i < 5) neighbors.push_back(i + 1), costs.push_back(1.0f);
      offsets.push_back(static_cast<uint32_t>(neighbors.size()));
    }
    view.vertex_count = 6;
    view.state_dim = view.embed_dim = 2;
    view.states = view.embeddings = Span<const float>(states.data(), states.size());
    view.row_offsets = Span<const uint32_t>(offsets.data(), offsets.size());
    view.neighbors = Span<const uint32_t>(neighbors.data(), neighbors.size());
    view.costs = Span<const float>(costs.data(), costs.size());
  }
  std::vector<float> states, costs;
  std::vector<uint32_t> offsets, neighbors;
  GraphView view;
};

TEST(RouteSearchBlocks, AStartWhoseEveryLinkIsBlockedIsInvalid) {
  LineGraph g;
  std::vector<uint8_t> buffer(RouteSearch::arena_bytes(6, 4) + EdgeBlocks::arena_bytes(g.view.edge_count()));
  Arena arena(buffer.data(), buffer.size());
  RouteSearch search;
  EdgeBlocks blocks;
  ASSERT_EQ(search.configure(g.view, arena, 4), Status::kOk);
  ASSERT_EQ(blocks.configure(g.view, arena), Status::kOk);
  InsertionParams p;
  p.k = 4;
  p.max_link_cost = 1.5f;  // the start (0, 0) links to vertex (1, 0) only
  const float s[2] = {0, 0}, goal[2] = {6, 0};
  Route route;
  SearchStats stats;
  SearchBlocks blocked{&blocks, s, goal};
  ASSERT_EQ(search.search(s, goal, p, Budget{}, &route, &stats, blocked), SearchOutcome::kExact);
  EXPECT_GE(route.size(), 7u);  // start, the vertices (the goal links to the last two), goal
  // Block the middle edge (3, 0) - (4, 0): nothing else joins the halves.
  const float left[2] = {3, 0}, right[2] = {4, 0};
  ASSERT_EQ(blocks.block(left, right, 0.4f, nullptr), Status::kOk);
  EXPECT_EQ(search.search(s, goal, p, Budget{}, &route, &stats, blocked), SearchOutcome::kUnreachable);
  EXPECT_EQ(route.vertices[route.size() - 1], 2u);  // the nearest vertex it reached: (3, 0)
  // Block the start's one link: the start is refused.
  blocks.clear();
  const float before[2] = {-0.2f, 0}, first[2] = {1.2f, 0};
  ASSERT_EQ(blocks.block(before, first, 0.7f, nullptr), Status::kOk);
  EXPECT_EQ(search.search(s, goal, p, Budget{}, &route, &stats, blocked), SearchOutcome::kInvalidStart);
  EXPECT_EQ(stats.start_links, 0u);
  // Blocks without the raw states to test the links against: refused, not guessed.
  SearchBlocks no_states{&blocks, nullptr, nullptr};
  EXPECT_EQ(search.search(s, goal, p, Budget{}, &route, &stats, no_states), SearchOutcome::kInvalidStart);
  // Empty blocks search the graph as stored.
  blocks.clear();
  EXPECT_EQ(search.search(s, goal, p, Budget{}, &route, &stats, blocked), SearchOutcome::kExact);
}

TEST(RouteSearchConfigure, RejectsInconsistentGraphsAndSmallArenas) {
  TestGraph g(50, 2.0f, 1);
  RouteSearch search;
  std::vector<uint8_t> small(64);
  Arena tiny(small.data(), small.size());
  EXPECT_EQ(search.configure(g.view, tiny, 8), Status::kArenaFull);
  GraphView broken = g.view;
  broken.row_offsets = broken.row_offsets.first(10);
  std::vector<uint8_t> buffer(RouteSearch::arena_bytes(50, 8));
  Arena arena(buffer.data(), buffer.size());
  EXPECT_EQ(search.configure(broken, arena, 8), Status::kInvalidArgument);
  EXPECT_EQ(search.configure(g.view, arena, 0), Status::kInvalidArgument);
  EXPECT_EQ(search.configure(g.view, arena, 8), Status::kOk);
}

}  // namespace
}  // namespace xd::planners
