// The onboard covering-tour solver and the mission file: validity, no heap, budget, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "alloc_counter.h"
#include "xd/planners/covering_tour.h"
#include "xd/planners/inspection_mission.h"
#include "xd/planners/part_clearance.h"
#include "xd/planners/waypoints.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

// A w x h 4-connected grid with costs 1 + (u + v) % 3 (deterministic, not uniform).
struct GridGraph {
  uint32_t n = 0;
  std::vector<uint32_t> offsets, nbr;
  std::vector<float> cost;
  CostGraph view() const {
    return CostGraph{n, Span<const uint32_t>(offsets.data(), offsets.size()),
                     Span<const uint32_t>(nbr.data(), nbr.size()),
                     Span<const float>(cost.data(), cost.size()), Span<const uint8_t>()};
  }
};

GridGraph grid(uint32_t w, uint32_t h) {
  GridGraph g;
  g.n = w * h;
  g.offsets.push_back(0);
  for (uint32_t v = 0; v < g.n; ++v) {
    const uint32_t x = v % w, y = v / w;
    const auto add = [&](uint32_t u) {
      g.nbr.push_back(u);
      g.cost.push_back(1.0f + static_cast<float>((u + v) % 3));
    };
    if (x > 0) add(v - 1);
    if (x + 1 < w) add(v + 1);
    if (y > 0) add(v - w);
    if (y + 1 < h) add(v + w);
    g.offsets.push_back(static_cast<uint32_t>(g.nbr.size()));
  }
  return g;
}

struct Groups {
  std::vector<uint32_t> offsets{0}, members;
  void add(std::vector<uint32_t> m) {
    members.insert(members.end(), m.begin(), m.end());
    offsets.push_back(static_cast<uint32_t>(members.size()));
  }
  VertexGroups view() const {
    return VertexGroups{static_cast<uint32_t>(offsets.size() - 1),
                        Span<const uint32_t>(offsets.data(), offsets.size()),
                        Span<const uint32_t>(members.data(), members.size())};
  }
};

// Corner regions of a 10 x 10 grid and a few scattered singletons.
Groups corner_groups() {
  Groups g;
  g.add({9, 18, 19});
  g.add({90, 91, 80});
  g.add({99, 98, 89});
  g.add({44, 45, 54, 55});
  g.add({27});
  g.add({72, 73});
  return g;
}

struct Fixture {
  alignas(16) static inline uint8_t buffer[1 << 20];
  Arena arena{buffer, sizeof buffer};
  CoveringTourSolver solver;
  Status configure(uint32_t vertices, uint32_t groups) {
    return solver.configure(TourLimits{vertices, groups, 256, 4096}, arena);
  }
};

void expect_valid_walk(const GridGraph& g, const VertexGroups& groups, const TourResult& r, uint32_t root) {
  ASSERT_GE(r.walk.size(), 1u);
  EXPECT_EQ(r.walk[0], root);
  EXPECT_EQ(r.walk[r.walk.size() - 1], root);
  EXPECT_EQ(r.cumulative_cost[0], 0.0f);
  for (size_t k = 1; k < r.walk.size(); ++k) {
    bool adjacent = false;
    for (uint32_t e = g.offsets[r.walk[k - 1]]; e < g.offsets[r.walk[k - 1] + 1]; ++e)
      adjacent |= g.nbr[e] == r.walk[k];
    ASSERT_TRUE(adjacent) << "step " << k;
    EXPECT_GT(r.cumulative_cost[k], r.cumulative_cost[k - 1]);
  }
  EXPECT_FLOAT_EQ(r.cost, r.cumulative_cost[r.walk.size() - 1]);
  uint32_t covered = 0;
  for (uint32_t p = 0; p < groups.group_count; ++p) {
    bool hit = false;
    for (uint32_t m = groups.offsets[p]; m < groups.offsets[p + 1]; ++m) {
      for (uint32_t v : r.walk) hit |= v == groups.members[m];
    }
    covered += hit;
  }
  EXPECT_EQ(covered, r.groups_covered);
}

TEST(CoveringTour, CoversEveryGroupWithAClosedWalkAndNoHeap) {
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  Fixture f;
  ASSERT_EQ(f.configure(g.n, 8), Status::kOk);
  f.arena.seal();
  TourResult r;
  Status s;
  {
    test::AllocCounter counter;
    s = f.solver.solve(g.view(), groups.view(), 0, Budget{}, &r);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  ASSERT_EQ(s, Status::kOk);
  EXPECT_EQ(r.outcome, TourOutcome::kLocalOptimum);
  EXPECT_EQ(r.groups_covered, 6u);
  EXPECT_EQ(r.covered_fraction(), 1.0f);
  EXPECT_GT(r.improving_moves + r.dijkstra_runs, 0u);
  expect_valid_walk(g, groups.view(), r, 0);
}

TEST(CoveringTour, PerturbationRoundsNeverWorsenTheTourAndAllocateNothing) {
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  Fixture plain, perturbed;
  ASSERT_EQ(plain.configure(g.n, 8), Status::kOk);
  ASSERT_EQ(perturbed.configure(g.n, 8), Status::kOk);
  perturbed.arena.seal();
  TourResult a, b;
  ASSERT_EQ(plain.solver.solve(g.view(), groups.view(), 37, Budget{}, &a), Status::kOk);
  TourOptions options;
  options.perturbation_rounds = 60;
  Status s;
  {
    test::AllocCounter counter;
    s = perturbed.solver.solve(g.view(), groups.view(), 37, Budget{}, &b, options);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  ASSERT_EQ(s, Status::kOk);
  EXPECT_EQ(b.perturbation_rounds, 60u);
  EXPECT_EQ(b.outcome, TourOutcome::kLocalOptimum);
  EXPECT_LE(b.cost, a.cost);
  EXPECT_EQ(b.groups_covered, 6u);
  expect_valid_walk(g, groups.view(), b, 37);
  // The budget cuts the rounds short and the best tour so far comes back.
  Budget some;
  some.max_iterations = 40;
  ASSERT_EQ(perturbed.solver.solve(g.view(), groups.view(), 37, some, &b, options), Status::kOk);
  EXPECT_EQ(b.outcome, TourOutcome::kBudgetStopped);
  EXPECT_LT(b.perturbation_rounds, 60u);
  EXPECT_LE(b.cost, a.cost);
  EXPECT_EQ(b.groups_covered, 6u);
  expect_valid_walk(g, groups.view(), b, 37);
}

TEST(CoveringTour, DeterministicWalk) {
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  uint64_t hashes[2];
  for (uint64_t& h : hashes) {
    Fixture f;
    ASSERT_EQ(f.configure(g.n, 8), Status::kOk);
    TourResult r;
    TourOptions options;
    options.perturbation_rounds = 30;
    ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 37, Budget{}, &r, options), Status::kOk);
    h = fnv1a64(r.walk.data(), r.walk.size_bytes());
  }
  EXPECT_EQ(hashes[0], hashes[1]);
}

TEST(CoveringTour, IterationBudgetGivesIncompleteThenCompleteTours) {
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  Fixture f;
  ASSERT_EQ(f.configure(g.n, 8), Status::kOk);
  Budget tight;
  tight.max_iterations = 3;  // the root and two stops: not all six groups
  TourResult r;
  ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 0, tight, &r), Status::kOk);
  EXPECT_EQ(r.outcome, TourOutcome::kIncomplete);
  EXPECT_EQ(r.budget_stop, Status::kIterationLimit);
  EXPECT_LT(r.groups_covered, 6u);
  expect_valid_walk(g, groups.view(), r, 0);
  Budget some;
  some.max_iterations = 9;  // construction done, local search cut short
  ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 0, some, &r), Status::kOk);
  EXPECT_EQ(r.outcome, TourOutcome::kBudgetStopped);
  EXPECT_EQ(r.groups_covered, 6u);
  expect_valid_walk(g, groups.view(), r, 0);
}

TEST(CoveringTour, UnreachableGroupsAreReportedNotCovered) {
  GridGraph g = grid(4, 4);
  // Vertex 16 is isolated.
  g.n = 17;
  g.offsets.push_back(g.offsets.back());
  Groups groups;
  groups.add({15});
  groups.add({16});
  Fixture f;
  ASSERT_EQ(f.configure(g.n, 4), Status::kOk);
  TourResult r;
  ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 0, Budget{}, &r), Status::kOk);
  EXPECT_EQ(r.groups_unreachable, 1u);
  EXPECT_EQ(r.groups_covered, 1u);
  EXPECT_FLOAT_EQ(r.covered_fraction(), 0.5f);
}

TEST(CoveringTour, RejectsBadInput) {
  const GridGraph g = grid(4, 4);
  Groups groups;
  groups.add({3});
  Fixture f;
  TourResult r;
  EXPECT_EQ(f.solver.solve(g.view(), groups.view(), 0, Budget{}, &r), Status::kNotConfigured);
  ASSERT_EQ(f.configure(g.n, 2), Status::kOk);
  EXPECT_EQ(f.solver.solve(g.view(), groups.view(), 16, Budget{}, &r), Status::kOutOfRange);
  Groups bad;
  bad.add({99});
  EXPECT_EQ(f.solver.solve(g.view(), bad.view(), 0, Budget{}, &r), Status::kInvalidArgument);
  GridGraph neg = g;
  neg.cost[3] = -1.0f;
  EXPECT_EQ(f.solver.solve(neg.view(), groups.view(), 0, Budget{}, &r), Status::kInvalidArgument);
  Groups many;
  for (uint32_t k = 0; k < 3; ++k) many.add({k});
  EXPECT_EQ(f.solver.solve(g.view(), many.view(), 0, Budget{}, &r), Status::kCapacityExceeded);
  CoveringTourSolver other;
  EXPECT_EQ(other.configure(TourLimits{}, f.arena), Status::kInvalidArgument);
}

// GIVEN costs each finite but near FLT_MAX WHEN solved THEN refused up front: their sums
// overflowed to inf (groups looked unreachable, the cost was inf). Scaled to just under
// kMaxCostSum, every group is covered and the cost is finite.
TEST(CoveringTour, CostSumsThatCouldOverflowAreRefused) {
  GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  Fixture f;
  ASSERT_EQ(f.configure(g.n, 8), Status::kOk);
  TourResult r;
  GridGraph huge = g;
  for (float& c : huge.cost) c = 3.0e38f;
  EXPECT_EQ(validate_cost_graph(huge.view()), Status::kInvalidArgument);
  EXPECT_EQ(f.solver.solve(huge.view(), groups.view(), 0, Budget{}, &r), Status::kInvalidArgument);
  double sum = 0.0;
  for (float c : g.cost) sum += c;
  const float scale = static_cast<float>(0.99 * kMaxCostSum / sum);
  for (float& c : g.cost) c *= scale;
  ASSERT_EQ(validate_cost_graph(g.view()), Status::kOk);
  ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 0, Budget{}, &r), Status::kOk);
  EXPECT_EQ(r.groups_unreachable, 0u);
  EXPECT_EQ(r.groups_covered, groups.view().group_count);
  EXPECT_TRUE(std::isfinite(r.cost)) << r.cost;
  expect_valid_walk(g, groups.view(), r, 0);
}

TEST(CoveringTour, WalkBecomesTimedWaypointsThroughCumulativeCost) {
  // The tour plugs into the goal-reaching waypoint code: walk states + cumulative edge cost.
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  Fixture f;
  ASSERT_EQ(f.configure(g.n, 8), Status::kOk);
  TourResult r;
  ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 0, Budget{}, &r), Status::kOk);
  std::vector<float> states;
  for (uint32_t v : r.walk)
    states.insert(states.end(), {static_cast<float>(v % 10), static_cast<float>(v / 10)});
  FixedVector<Waypoint, 256> out;
  WaypointParams p;
  p.interval_tdr = 4.0f;
  p.mode = HorizonMode::kAdaptive;
  p.max_segments = 64;
  WaypointPlan plan;
  ASSERT_EQ(
      make_waypoints(Span<const float>(states.data(), states.size()), r.cumulative_cost, 2, p, &out, &plan),
      Status::kOk);
  ASSERT_GE(out.size(), 3u);
  EXPECT_FLOAT_EQ(out[0].state[0], 0.0f);               // starts at the root ...
  EXPECT_FLOAT_EQ(out[out.size() - 1].state[0], 0.0f);  // ... and comes back to it
  EXPECT_FLOAT_EQ(out[out.size() - 1].state[1], 0.0f);
  EXPECT_FLOAT_EQ(out[out.size() - 1].time_tdr, r.cost);
  for (size_t k = 1; k < out.size(); ++k) EXPECT_GT(out[k].time_env_steps, out[k - 1].time_env_steps);
}

TEST(InspectionMission, RoundTripAndRejectsCorruption) {
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  std::vector<float> pois(6 * 3);
  for (size_t k = 0; k < pois.size(); ++k) pois[k] = 0.5f * static_cast<float>(k);
  InspectionMission m;
  m.poi_count = 6;
  m.vertex_count = g.n;
  m.graph_fingerprint = graph_fingerprint(g.view());
  m.observe_radius_m = 1.0f;
  m.poi_positions_m = Span<const float>(pois.data(), pois.size());
  // Groups must be ascending for the file: sort a copy.
  Groups sorted;
  for (uint32_t p = 0; p < 6; ++p) {
    std::vector<uint32_t> members(groups.members.begin() + groups.offsets[p],
                                  groups.members.begin() + groups.offsets[p + 1]);
    std::sort(members.begin(), members.end());
    sorted.add(members);
  }
  m.groups = sorted.view();
  alignas(16) static uint8_t blob[4096];
  size_t size = 0;
  ASSERT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size), Status::kOk);
  EXPECT_EQ(size, inspection_mission_bytes(6, static_cast<uint32_t>(sorted.members.size())));
  InspectionMission back;
  const char* why = nullptr;
  {
    test::AllocCounter counter;
    ASSERT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk) << why;
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(back.poi_count, 6u);
  EXPECT_EQ(back.graph_fingerprint, m.graph_fingerprint);
  EXPECT_EQ(back.poi_positions_m[17], pois[17]);
  EXPECT_EQ(back.groups.members.size(), sorted.members.size());
  EXPECT_EQ(back.groups.members[3], sorted.members[3]);
  // Unsorted groups are refused by the writer; a flipped byte by the reader; truncation too.
  m.groups = groups.view();
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.groups = sorted.view();
  ASSERT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size), Status::kOk);
  blob[size - 3] ^= 0x40;
  EXPECT_NE(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk);
  blob[size - 3] ^= 0x40;
  EXPECT_EQ(open_inspection_mission(ByteSpan(blob, size - 4), &back, &why), Status::kTruncated);
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, 64), &size), Status::kCapacityExceeded);
}

// Both stored directions of every edge between u and v set in bits.
void block_pair(const GridGraph& g, uint32_t u, uint32_t v, std::vector<uint8_t>* bits) {
  for (uint32_t a : {u, v}) {
    const uint32_t b = a == u ? v : u;
    for (uint32_t e = g.offsets[a]; e < g.offsets[a + 1]; ++e) {
      if (g.nbr[e] == b) (*bits)[e >> 3] |= static_cast<uint8_t>(1u << (e & 7u));
    }
  }
}

TEST(CoveringTour, RouteBlocksAreNeverWalkedAndRaiseTheCostOnlyWhereTheyCut) {
  const GridGraph g = grid(10, 10);
  const Groups groups = corner_groups();
  Fixture f;
  ASSERT_EQ(f.configure(g.n, 6), Status::kOk);
  TourResult free_tour;
  ASSERT_EQ(f.solver.solve(g.view(), groups.view(), 0, Budget{}, &free_tour), Status::kOk);
  const float free_cost = free_tour.cost;
  // A wall between columns 4 and 5 with one gap at the top row (y = 9): the tour must detour.
  std::vector<uint8_t> bits((g.nbr.size() + 7) / 8, 0);
  for (uint32_t y = 0; y < 9; ++y) block_pair(g, y * 10 + 4, y * 10 + 5, &bits);
  CostGraph blocked = g.view();
  blocked.blocked = Span<const uint8_t>(bits.data(), bits.size());
  TourResult r;
  {
    test::AllocCounter counter;
    ASSERT_EQ(f.solver.solve(blocked, groups.view(), 0, Budget{}, &r), Status::kOk);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  expect_valid_walk(g, groups.view(), r, 0);
  EXPECT_EQ(r.groups_covered, 6u);
  for (size_t k = 1; k < r.walk.size(); ++k) {
    const uint32_t a = r.walk[k - 1], b = r.walk[k];
    const bool crosses_wall =
        a / 10 == b / 10 && a / 10 < 9 && ((a % 10 == 4 && b % 10 == 5) || (a % 10 == 5 && b % 10 == 4));
    EXPECT_FALSE(crosses_wall) << "step " << k << ": " << a << " -> " << b;
  }
  EXPECT_GT(r.cost, free_cost);
  // A block that disconnects a group leaves it unreachable instead of walking through.
  std::vector<uint8_t> cut((g.nbr.size() + 7) / 8, 0);
  for (uint32_t v : {9u, 18u, 19u}) {
    for (uint32_t e = g.offsets[v]; e < g.offsets[v + 1]; ++e) {
      const uint32_t w = g.nbr[e];
      if (w != 9 && w != 18 && w != 19) block_pair(g, v, w, &cut);
    }
  }
  blocked.blocked = Span<const uint8_t>(cut.data(), cut.size());
  ASSERT_EQ(f.solver.solve(blocked, groups.view(), 0, Budget{}, &r), Status::kOk);
  EXPECT_EQ(r.groups_unreachable, 1u);
  EXPECT_EQ(r.groups_covered, 5u);
  // A bit array of the wrong size is refused.
  blocked.blocked = Span<const uint8_t>(cut.data(), cut.size() - 1);
  EXPECT_EQ(f.solver.solve(blocked, groups.view(), 0, Budget{}, &r), Status::kInvalidArgument);
}

// A ring of n vertices: vertex v stores its edge to v + 1 at 2 v and to v - 1 at 2 v + 1, each
// undirected edge {v, v + 1} costing 1 + v % 3 both ways.
GridGraph ring(uint32_t n) {
  GridGraph g;
  g.n = n;
  g.offsets.push_back(0);
  for (uint32_t v = 0; v < n; ++v) {
    g.nbr.push_back((v + 1) % n);
    g.cost.push_back(1.0f + static_cast<float>(v % 3));
    g.nbr.push_back((v + n - 1) % n);
    g.cost.push_back(1.0f + static_cast<float>(((v + n - 1) % n) % 3));
    g.offsets.push_back(static_cast<uint32_t>(g.nbr.size()));
  }
  return g;
}

// GIVEN a ring whose vertex 2 has both of its outgoing edges blocked but not the edges into it
// (blocks set in one direction only, as a corrupt mission can carry: the fuzzer's input
// tests/fuzz/corpus/fuzz_inspection_mission/regression-one-way-blocks-sink.xdim), one with a
// single edge blocked one way (still strongly connected: the local search never ended on it,
// regression-one-way-block-endless-search.xdim) and one with an edge costed differently each
// way WHEN validated or solved THEN each is refused with kInvalidArgument; the same blocks in
// both directions are flown (the cut-off group reported unreachable).
TEST(CoveringTour, OneWayEdgesAreRefusedNotWalked) {
  const uint32_t n = 19;
  const GridGraph g = ring(n);
  ASSERT_EQ(validate_cost_graph(g.view()), Status::kOk);
  std::vector<uint8_t> bits((g.nbr.size() + 7) / 8, 0);
  CostGraph one_way = g.view();
  one_way.blocked = Span<const uint8_t>(bits.data(), bits.size());
  Groups groups;
  groups.add({2});
  groups.add({9});
  Fixture f;
  ASSERT_EQ(f.configure(n, 4), Status::kOk);
  TourResult r;
  bits[0] = 0x30;  // edges 4 and 5: 2 -> 3 and 2 -> 1 (vertex 2 a sink)
  EXPECT_EQ(validate_cost_graph(one_way), Status::kInvalidArgument);
  EXPECT_EQ(f.solver.solve(one_way, groups.view(), 0, Budget{}, &r), Status::kInvalidArgument);
  bits[0] = 0x10;  // edge 4 only: 2 -> 3
  EXPECT_EQ(f.solver.solve(one_way, groups.view(), 0, Budget{}, &r), Status::kInvalidArgument);
  bits[0] = 0x30 | 0x84;  // and edges 2 and 7: 1 -> 2 and 3 -> 2, so vertex 2 is cut off both ways
  ASSERT_EQ(validate_cost_graph(one_way), Status::kOk);
  ASSERT_EQ(f.solver.solve(one_way, groups.view(), 0, Budget{}, &r), Status::kOk);
  EXPECT_EQ(r.groups_unreachable, 1u);
  EXPECT_EQ(r.groups_covered, 1u);
  GridGraph uneven = ring(n);
  uneven.cost[4] += 0.5f;  // 2 -> 3 dearer than 3 -> 2
  EXPECT_EQ(validate_cost_graph(uneven.view()), Status::kInvalidArgument);
}

// An axis-aligned box 1 x 2 x 3 m at (5, 5, 5), and one turned 45 degrees about z.
std::vector<float> two_boxes() {
  const float c = 0.70710678f;
  return {5, 5, 5, 1, 0, 0, 0,  1, 0, 0, 0, 1, 0.5f, 1.0f, 1.5f,  //
          0, 0, 0, c, c, 0, -c, c, 0, 0, 0, 1, 1.0f, 0.1f, 0.1f};
}

TEST(InspectionMission, VersionTwoCarriesRouteBlocksAndPartsAndVersionOneStillOpens) {
  const GridGraph g = grid(10, 10);
  std::vector<float> pois = {1, 2, 3};
  const std::vector<uint32_t> offsets = {0, 2}, members = {3, 7};
  InspectionMission m;
  m.poi_count = 1;
  m.vertex_count = g.n;
  m.graph_fingerprint = graph_fingerprint(g.view());
  m.observe_radius_m = 1.0f;
  m.poi_positions_m = Span<const float>(pois.data(), pois.size());
  m.groups =
      VertexGroups{1, Span<const uint32_t>(offsets.data(), 2), Span<const uint32_t>(members.data(), 2)};
  std::vector<uint8_t> bits((g.nbr.size() + 7) / 8, 0);
  block_pair(g, 4, 5, &bits);
  const std::vector<float> boxes = two_boxes();
  m.blocked_edge_count = static_cast<uint32_t>(g.nbr.size());
  m.blocked_edges = Span<const uint8_t>(bits.data(), bits.size());
  m.part_count = 2;
  m.part_boxes = Span<const float>(boxes.data(), boxes.size());
  m.clearance_m = 0.2f;
  alignas(16) static uint8_t blob[4096];
  size_t size = 0;
  ASSERT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size), Status::kOk);
  EXPECT_EQ(size, inspection_mission_bytes(1, 2, m.blocked_edge_count, 2));
  InspectionMission back;
  const char* why = nullptr;
  {
    test::AllocCounter counter;
    ASSERT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk) << why;
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(back.blocked_edge_count, g.nbr.size());
  ASSERT_EQ(back.blocked_edges.size(), bits.size());
  for (size_t k = 0; k < bits.size(); ++k) EXPECT_EQ(back.blocked_edges[k], bits[k]);
  EXPECT_EQ(back.part_count, 2u);
  EXPECT_FLOAT_EQ(back.clearance_m, 0.2f);
  ASSERT_EQ(back.part_boxes.size(), boxes.size());
  EXPECT_EQ(back.part_boxes[29], boxes[29]);
  // A block array of the wrong size, a negative half extent and a clearance out of range are
  // refused by the writer.
  m.blocked_edges = Span<const uint8_t>(bits.data(), bits.size() - 1);
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.blocked_edges = Span<const uint8_t>(bits.data(), bits.size());
  std::vector<float> bad = boxes;
  bad[13] = -1.0f;
  m.part_boxes = Span<const float>(bad.data(), bad.size());
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.part_boxes = Span<const float>(boxes.data(), boxes.size());
  m.clearance_m = NAN;
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.clearance_m = 0.2f;
  // Without blocks or parts the sections are left out and the fields read back empty.
  m.blocked_edge_count = 0;
  m.blocked_edges = Span<const uint8_t>();
  m.part_count = 0;
  m.part_boxes = Span<const float>();
  ASSERT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size), Status::kOk);
  ASSERT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk) << why;
  EXPECT_EQ(back.blocked_edge_count, 0u);
  EXPECT_TRUE(back.blocked_edges.empty());
  EXPECT_EQ(back.part_count, 0u);

  // A version 1 file (20-byte header, four sections), written here as the old encoder did.
  struct V1Header {
    uint32_t poi_count, vertex_count, member_count, fingerprint;
    float radius;
  } h{1, g.n, 2, m.graph_fingerprint, 1.0f};
  BlobWriter writer(MutableByteSpan(blob, sizeof blob), kMissionMagic, kMissionVersionWithoutBlocks, 4);
  ASSERT_EQ(writer.add_section(fourcc("MHDR"), &h, sizeof h), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MPOI"), pois.data(), 12), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MGOF"), offsets.data(), 8), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MGMB"), members.data(), 8), Status::kOk);
  ASSERT_EQ(writer.finish(&size), Status::kOk);
  ASSERT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk) << why;
  EXPECT_EQ(back.poi_count, 1u);
  EXPECT_EQ(back.groups.members[1], 7u);
  EXPECT_EQ(back.blocked_edge_count, 0u);
  EXPECT_EQ(back.part_count, 0u);
  // A version 1 header in a version 2 file is corrupt.
  BlobWriter v2(MutableByteSpan(blob, sizeof blob), kMissionMagic, kMissionVersion, 4);
  ASSERT_EQ(v2.add_section(fourcc("MHDR"), &h, sizeof h), Status::kOk);
  ASSERT_EQ(v2.add_section(fourcc("MPOI"), pois.data(), 12), Status::kOk);
  ASSERT_EQ(v2.add_section(fourcc("MGOF"), offsets.data(), 8), Status::kOk);
  ASSERT_EQ(v2.add_section(fourcc("MGMB"), members.data(), 8), Status::kOk);
  ASSERT_EQ(v2.finish(&size), Status::kOk);
  EXPECT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kCorrupt);
}

// GIVEN a mission with two sampled viewpoints (ids V and V + 1 in the groups) WHEN encoded and
// opened THEN they read back with their link parameters and no heap; bad viewpoints or link
// parameters are refused by the writer, a member past V + M by both; a version 2 file (28-byte
// header, blocks, no viewpoints) written as the old encoder did still opens.
TEST(InspectionMission, VersionThreeCarriesViewpointsAndVersionTwoStillOpens) {
  const GridGraph g = grid(10, 10);
  std::vector<float> pois = {1, 2, 3, 4, 5, 6};
  const std::vector<uint32_t> offsets = {0, 2, 4}, members = {3, g.n, 7, g.n + 1};
  const std::vector<float> viewpoints = {1.5f, 2.0f, 3.0f, 4.0f, 5.5f, 6.0f};
  InspectionMission m;
  m.poi_count = 2;
  m.vertex_count = g.n;
  m.graph_fingerprint = graph_fingerprint(g.view());
  m.observe_radius_m = 1.0f;
  m.poi_positions_m = Span<const float>(pois.data(), pois.size());
  m.groups =
      VertexGroups{2, Span<const uint32_t>(offsets.data(), 3), Span<const uint32_t>(members.data(), 4)};
  m.viewpoint_count = 2;
  m.viewpoint_positions_m = Span<const float>(viewpoints.data(), viewpoints.size());
  m.viewpoint_link_k = 8;
  m.viewpoint_link_max_cost = 24.0f;
  alignas(16) static uint8_t blob[4096];
  size_t size = 0;
  ASSERT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size), Status::kOk);
  EXPECT_EQ(size, inspection_mission_bytes(2, 4, 0, 0, 2));
  InspectionMission back;
  const char* why = nullptr;
  {
    test::AllocCounter counter;
    ASSERT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk) << why;
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(back.viewpoint_count, 2u);
  EXPECT_EQ(back.viewpoint_link_k, 8u);
  EXPECT_EQ(back.viewpoint_link_max_cost, 24.0f);
  ASSERT_EQ(back.viewpoint_positions_m.size(), 6u);
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(back.viewpoint_positions_m[i], viewpoints[i]);
  EXPECT_EQ(back.groups.members[1], g.n);
  EXPECT_EQ(back.groups.members[3], g.n + 1);
  // A member past the viewpoints, a NaN viewpoint, k 0 or above the cap, a cost cap of 0, and
  // link parameters without viewpoints: refused.
  const std::vector<uint32_t> past = {3, g.n, 7, g.n + 2};
  m.groups.members = Span<const uint32_t>(past.data(), 4);
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.groups.members = Span<const uint32_t>(members.data(), 4);
  std::vector<float> nan_xyz = viewpoints;
  nan_xyz[4] = NAN;
  m.viewpoint_positions_m = Span<const float>(nan_xyz.data(), nan_xyz.size());
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.viewpoint_positions_m = Span<const float>(viewpoints.data(), viewpoints.size());
  for (uint32_t k : {0u, kMaxViewpointLinkK + 1}) {
    m.viewpoint_link_k = k;
    EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
              Status::kInvalidArgument);
  }
  m.viewpoint_link_k = 8;
  m.viewpoint_link_max_cost = 0.0f;
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  m.viewpoint_link_max_cost = 24.0f;
  m.viewpoint_count = 1;  // member V + 1 now names no viewpoint
  m.viewpoint_positions_m = Span<const float>(viewpoints.data(), 3);
  EXPECT_EQ(encode_inspection_mission(m, MutableByteSpan(blob, sizeof blob), &size),
            Status::kInvalidArgument);
  // The reader too: a v3 file written by hand with one viewpoint and member V + 1.
  {
    struct V3Header {
      uint32_t poi_count, vertex_count, member_count, fingerprint;
      float radius;
      uint32_t blocked_edge_count;
      float clearance_m;
      uint32_t link_k;
      float link_max_cost;
    } h3{2, g.n, 4, m.graph_fingerprint, 1.0f, 0, 0.0f, 8, 24.0f};
    BlobWriter writer(MutableByteSpan(blob, sizeof blob), kMissionMagic, kMissionVersion, 5);
    ASSERT_EQ(writer.add_section(fourcc("MHDR"), &h3, sizeof h3), Status::kOk);
    ASSERT_EQ(writer.add_section(fourcc("MPOI"), pois.data(), 24), Status::kOk);
    ASSERT_EQ(writer.add_section(fourcc("MGOF"), offsets.data(), 12), Status::kOk);
    ASSERT_EQ(writer.add_section(fourcc("MGMB"), members.data(), 16), Status::kOk);
    ASSERT_EQ(writer.add_section(fourcc("MVPT"), viewpoints.data(), 12), Status::kOk);
    ASSERT_EQ(writer.finish(&size), Status::kOk);
    EXPECT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kCorrupt);
  }

  // A version 2 file: 28-byte header, four sections and route blocks.
  struct V2Header {
    uint32_t poi_count, vertex_count, member_count, fingerprint;
    float radius;
    uint32_t blocked_edge_count;
    float clearance_m;
  } h{1, g.n, 2, m.graph_fingerprint, 1.0f, static_cast<uint32_t>(g.nbr.size()), 0.2f};
  std::vector<uint8_t> bits((g.nbr.size() + 7) / 8, 0);
  block_pair(g, 4, 5, &bits);
  const std::vector<uint32_t> v2_offsets = {0, 2}, v2_members = {3, 7};
  BlobWriter writer(MutableByteSpan(blob, sizeof blob), kMissionMagic, kMissionVersionWithoutViewpoints, 5);
  ASSERT_EQ(writer.add_section(fourcc("MHDR"), &h, sizeof h), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MPOI"), pois.data(), 12), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MGOF"), v2_offsets.data(), 8), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MGMB"), v2_members.data(), 8), Status::kOk);
  ASSERT_EQ(writer.add_section(fourcc("MBLK"), bits.data(), bits.size()), Status::kOk);
  ASSERT_EQ(writer.finish(&size), Status::kOk);
  ASSERT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kOk) << why;
  EXPECT_EQ(back.poi_count, 1u);
  EXPECT_EQ(back.blocked_edge_count, g.nbr.size());
  EXPECT_EQ(back.viewpoint_count, 0u);
  EXPECT_EQ(back.viewpoint_link_k, 0u);
  EXPECT_TRUE(back.viewpoint_positions_m.empty());
  // A version 2 header in a version 3 file is corrupt.
  BlobWriter v3(MutableByteSpan(blob, sizeof blob), kMissionMagic, kMissionVersion, 5);
  ASSERT_EQ(v3.add_section(fourcc("MHDR"), &h, sizeof h), Status::kOk);
  ASSERT_EQ(v3.add_section(fourcc("MPOI"), pois.data(), 12), Status::kOk);
  ASSERT_EQ(v3.add_section(fourcc("MGOF"), v2_offsets.data(), 8), Status::kOk);
  ASSERT_EQ(v3.add_section(fourcc("MGMB"), v2_members.data(), 8), Status::kOk);
  ASSERT_EQ(v3.add_section(fourcc("MBLK"), bits.data(), bits.size()), Status::kOk);
  ASSERT_EQ(v3.finish(&size), Status::kOk);
  EXPECT_EQ(open_inspection_mission(ByteSpan(blob, size), &back, &why), Status::kCorrupt);
}

TEST(PartClearance, PointToBoxDistancesAndTheFirstKnotTooClose) {
  const std::vector<float> boxes = two_boxes();
  const float inside[3] = {5.2f, 5.5f, 4.0f};
  EXPECT_EQ(box_distance_m(boxes.data(), inside), 0.0f);
  const float beside[3] = {6.0f, 5.0f, 5.0f};  // 0.5 m past the x face
  EXPECT_NEAR(box_distance_m(boxes.data(), beside), 0.5f, 1e-6f);
  const float corner[3] = {5.5f + 0.3f, 6.0f + 0.4f, 5.0f};  // off the x and y faces: 0.5 m
  EXPECT_NEAR(box_distance_m(boxes.data(), corner), 0.5f, 1e-6f);
  // The turned box: 1 m along (1, 1)/sqrt 2 is its end face; (0.6, -0.6) is 0.849 m across its
  // 0.1 m half width.
  const float end[3] = {0.7071068f * 1.5f, 0.7071068f * 1.5f, 0.0f};
  EXPECT_NEAR(box_distance_m(boxes.data() + 15, end), 0.5f, 1e-5f);
  const float side[3] = {0.6f, -0.6f, 0.0f};
  EXPECT_NEAR(box_distance_m(boxes.data() + 15, side), 0.84852814f - 0.1f, 1e-5f);

  // Knots (x, y, z, vx, vy, vz) walking towards the first box along x: 2.0, 1.0, 0.6, 0.3 m off.
  std::vector<float> knots;
  for (float gap : {2.0f, 1.0f, 0.6f, 0.3f}) knots.insert(knots.end(), {5.5f + gap, 5, 5, 0, 0, 0});
  const Span<const float> parts(boxes.data(), boxes.size());
  ClearanceCheck c;
  {
    test::AllocCounter counter;
    c = check_part_clearance(knots.data(), 4, 6, parts, 0.5f);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.first_violation, 3u);
  EXPECT_NEAR(c.min_distance_m, 0.3f, 1e-5f);
  c = check_part_clearance(knots.data(), 3, 6, parts, 0.5f);  // the first three keep 0.6 m
  EXPECT_TRUE(c.ok);
  EXPECT_EQ(c.first_violation, 3u);
  EXPECT_NEAR(c.min_distance_m, 0.6f, 1e-5f);
  knots[6] = NAN;  // a NaN knot never passes
  c = check_part_clearance(knots.data(), 3, 6, parts, 0.5f);
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.first_violation, 1u);
  EXPECT_TRUE(check_part_clearance(knots.data(), 4, 6, Span<const float>(), 0.5f).ok);  // no parts
}

}  // namespace
}  // namespace xd::planners
