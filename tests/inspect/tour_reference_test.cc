// The onboard covering tour against the host references (Held-Karp over groups, the CBC
// single-commodity-flow MILP), and IRIS files, on this project's own small instances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "xd/inspect/exact_tour.h"
#include "xd/inspect/iris.h"
#include "xd/planners/covering_tour.h"
#include "xd/rtcore/random.h"

namespace xd::inspect {
namespace {

// A random geometric instance: n points in the unit square, each joined to its k nearest,
// Euclidean weights; `pois` POIs, each seen by the vertices within `radius` of a random point.
IrisInstance random_instance(uint32_t n, uint32_t k, uint32_t pois, float radius, uint64_t seed) {
  Pcg32 rng(seed, 77);
  std::vector<float> x(n), y(n);
  for (uint32_t i = 0; i < n; ++i) {
    x[i] = rng.uniform_f();
    y[i] = rng.uniform_f();
  }
  std::vector<UndirectedEdge> edges;
  for (uint32_t i = 0; i < n; ++i) {
    std::vector<std::pair<float, uint32_t>> d;
    for (uint32_t j = 0; j < n; ++j) {
      if (j != i) d.push_back({(x[i] - x[j]) * (x[i] - x[j]) + (y[i] - y[j]) * (y[i] - y[j]), j});
    }
    std::sort(d.begin(), d.end());
    for (uint32_t t = 0; t < k && t < d.size(); ++t) {
      if (i < d[t].second)
        edges.push_back({i, d[t].second, std::sqrt(d[t].first)});
      else
        edges.push_back({d[t].second, i, std::sqrt(d[t].first)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const UndirectedEdge& a, const UndirectedEdge& b) {
    return a.u != b.u ? a.u < b.u : a.v < b.v;
  });
  edges.erase(
      std::unique(edges.begin(), edges.end(),
                  [](const UndirectedEdge& a, const UndirectedEdge& b) { return a.u == b.u && a.v == b.v; }),
      edges.end());
  IrisInstance inst;
  inst.vertex_count = n;
  build_csr(n, edges, &inst.row_offsets, &inst.neighbors, &inst.costs);
  inst.vertex_pois.resize(n);
  inst.conf.resize(n);
  for (uint32_t i = 0; i < n; ++i) inst.conf[i] = {x[i], y[i]};
  for (uint32_t p = 0; p < pois; ++p) {
    const float px = rng.uniform_f(), py = rng.uniform_f();
    uint32_t nearest = 0;
    float best = 1e9f;
    for (uint32_t i = 0; i < n; ++i) {
      const float d = std::sqrt((x[i] - px) * (x[i] - px) + (y[i] - py) * (y[i] - py));
      if (d < radius) inst.vertex_pois[i].push_back(p);
      if (d < best) best = d, nearest = i;
    }
    if (best >= radius) inst.vertex_pois[nearest].push_back(p);  // never an empty group
  }
  inst.poi_count = pois;
  return inst;
}

struct Onboard {
  std::vector<uint8_t> buffer;
  planners::TourResult result;
  std::vector<uint32_t> walk;
};

Onboard onboard_tour(const IrisInstance& inst, const GroupSet& groups, uint32_t root, uint32_t rounds = 0) {
  Onboard o;
  const planners::TourLimits limits{inst.vertex_count, static_cast<uint32_t>(groups.poi_ids.size()),
                                    static_cast<uint32_t>(groups.members.size()) + 1,
                                    8 * inst.vertex_count + 8};
  o.buffer.resize(planners::CoveringTourSolver::arena_bytes(limits));
  Arena arena(o.buffer.data(), o.buffer.size());
  planners::CoveringTourSolver solver;
  EXPECT_EQ(solver.configure(limits, arena), Status::kOk);
  planners::TourOptions options;
  options.perturbation_rounds = rounds;
  EXPECT_EQ(solver.solve(inst.graph(), groups.view(), root, Budget{}, &o.result, options), Status::kOk);
  o.walk.assign(o.result.walk.begin(), o.result.walk.end());
  return o;
}

TEST(IrisFiles, WriteReadRoundTripAndErrors) {
  const IrisInstance inst = random_instance(30, 4, 5, 0.2f, 3);
  const std::string prefix = ::testing::TempDir() + "iris_rt";
  std::string error;
  ASSERT_EQ(write_iris(prefix, inst, &error), Status::kOk) << error;
  IrisInstance back;
  ASSERT_EQ(read_iris(prefix, &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.vertex_count, inst.vertex_count);
  EXPECT_EQ(back.poi_count, inst.poi_count);
  EXPECT_EQ(back.undirected_edge_count(), inst.undirected_edge_count());
  EXPECT_EQ(back.vertex_pois, inst.vertex_pois);
  ASSERT_EQ(back.conf.size(), 30u);
  EXPECT_FLOAT_EQ(back.conf[7][1], inst.conf[7][1]);
  // A hand-written instance in the benchmark's own layout (7 edge fields, weight last).
  {
    FILE* v = std::fopen((prefix + "_vertex").c_str(), "w");
    std::fputs("0 12 3\n1 10 2 0 1\n2 11 4 1\n", v);
    std::fclose(v);
    FILE* e = std::fopen((prefix + "_edge").c_str(), "w");
    std::fputs("0 1 1 1 0 0 2.5\n1 2 1 1 0 0 1.25\n", e);
    std::fclose(e);
    std::remove((prefix + "_conf").c_str());
  }
  ASSERT_EQ(read_iris(prefix, &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.vertex_count, 3u);
  EXPECT_EQ(back.poi_count, 2u);
  EXPECT_EQ(back.vertex_pois[1], (std::vector<uint32_t>{0, 1}));
  EXPECT_TRUE(back.conf.empty());
  const GroupSet groups = groups_for_pois(back, all_pois(back));
  EXPECT_EQ(groups.members, (std::vector<uint32_t>{1, 1, 2}));
  ExactTour exact;
  ASSERT_EQ(held_karp_tour(back.graph(), groups.view(), 0, 1e9, &exact), Status::kOk);
  EXPECT_DOUBLE_EQ(exact.cost, 5.0);  // 0 -> 1 and back: vertex 1 sees both POIs
  FILE* e = std::fopen((prefix + "_edge").c_str(), "w");
  std::fputs("0 7 1 1 0 0 2.5\n", e);  // vertex 7 does not exist
  std::fclose(e);
  EXPECT_EQ(read_iris(prefix, &back, &error), Status::kCorrupt);
  EXPECT_NE(error.find("_edge:1"), std::string::npos) << error;
  EXPECT_EQ(read_iris(prefix + "_missing", &back, &error), Status::kIoError);
}

// Measured on these 20 seeded instances (60 vertices, 6-8 groups): the local search alone is
// +0.26 % above Held-Karp on average, +3.3 % at worst (bound here: 10 %); with 200
// ruin-and-recreate rounds it reaches the optimum on all 20 (bound here: the 5 % target).
TEST(CoveringTourReference, OnboardWithinFivePercentOfHeldKarp) {
  double worst = 0.0, sum = 0.0, worst_r = 0.0, sum_r = 0.0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const IrisInstance inst = random_instance(60, 5, 6 + seed % 3, 0.12f, seed);
    const GroupSet groups = groups_for_pois(inst, all_pois(inst));
    const Onboard o = onboard_tour(inst, groups, 0);
    const Onboard r = onboard_tour(inst, groups, 0, 200);
    EXPECT_LE(r.result.cost, o.result.cost);
    double walk_cost = 0.0;
    std::string why;
    ASSERT_TRUE(check_closed_walk(inst.graph(), o.walk, 0, &walk_cost, &why)) << why;
    EXPECT_NEAR(walk_cost, o.result.cost, 1e-3 * (1.0 + walk_cost));
    ASSERT_TRUE(check_closed_walk(inst.graph(), r.walk, 0, &walk_cost, &why)) << why;
    ExactTour exact;
    ASSERT_EQ(held_karp_tour(inst.graph(), groups.view(), 0, 1e9, &exact), Status::kOk);
    EXPECT_DOUBLE_EQ(covered_fraction(groups.view(), o.walk, inst.vertex_count),
                     1.0 - static_cast<double>(exact.groups_unreachable) / groups.poi_ids.size());
    EXPECT_GE(o.result.cost, exact.cost - 1e-4) << "seed " << seed;  // Held-Karp is a lower bound
    const double ratio = o.result.cost / exact.cost - 1.0, ratio_r = r.result.cost / exact.cost - 1.0;
    worst = std::max(worst, ratio);
    sum += ratio;
    worst_r = std::max(worst_r, ratio_r);
    sum_r += ratio_r;
    EXPECT_LE(ratio, 0.10) << "seed " << seed;
    EXPECT_LE(ratio_r, 0.05) << "seed " << seed;
  }
  std::printf(
      "onboard vs Held-Karp over 20 instances: local search mean +%.2f %%, worst +%.2f %%; "
      "with 200 rounds mean +%.2f %%, worst +%.2f %%\n",
      100 * sum / 20, 100 * worst, 100 * sum_r / 20, 100 * worst_r);
}

TEST(CoveringTourReference, MilpOptimumEqualsHeldKarpOnTinyInstances) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const IrisInstance inst = random_instance(14, 3, 3 + seed % 2, 0.15f, 100 + seed);
    const GroupSet groups = groups_for_pois(inst, all_pois(inst));
    ExactTour exact;
    ASSERT_EQ(held_karp_tour(inst.graph(), groups.view(), 0, 1e9, &exact), Status::kOk);
    if (exact.stops.size() == 1) continue;  // the root covers all: the MILP must still leave it
    const Onboard o = onboard_tour(inst, groups, 0);
    MilpOptions options;
    options.timeout_s = 30.0;
    options.warm_walk = o.walk;
    MilpResult milp;
    ASSERT_EQ(solve_scf_milp(inst.graph(), groups.view(), 0, options, &milp), Status::kOk);
    ASSERT_TRUE(milp.has_solution);
    EXPECT_TRUE(milp.proven_optimal);
    EXPECT_NEAR(milp.cost, exact.cost, 1e-4 * (1.0 + exact.cost)) << "seed " << seed;
    EXPECT_LE(milp.cost, o.result.cost + 1e-4);
    double walk_cost = 0.0;
    std::string why;
    ASSERT_TRUE(check_closed_walk(inst.graph(), milp.walk, 0, &walk_cost, &why)) << why;
    EXPECT_NEAR(walk_cost, milp.cost, 1e-3);
    EXPECT_DOUBLE_EQ(covered_fraction(groups.view(), milp.walk, inst.vertex_count), 1.0);
    // Without the warm start CBC reaches the same optimum on instances this small.
    MilpResult cold;
    options.warm_walk.clear();
    ASSERT_EQ(solve_scf_milp(inst.graph(), groups.view(), 0, options, &cold), Status::kOk);
    EXPECT_NEAR(cold.cost, exact.cost, 1e-4 * (1.0 + exact.cost));
  }
}

TEST(CoveringTourReference, TimedOutMilpReportsACoherentBoundAndGap) {
  const IrisInstance inst = random_instance(150, 6, 12, 0.08f, 11);
  const GroupSet groups = groups_for_pois(inst, all_pois(inst));
  const Onboard o = onboard_tour(inst, groups, 0);
  MilpOptions options;
  options.timeout_s = 0.5;
  options.warm_walk = o.walk;
  MilpResult milp;
  ASSERT_EQ(solve_scf_milp(inst.graph(), groups.view(), 0, options, &milp), Status::kOk);
  ASSERT_TRUE(milp.has_solution);  // at least the warm start
  EXPECT_LE(milp.cost, o.result.cost + 1e-4);
  EXPECT_LE(milp.bound, milp.cost + 1e-6);
  EXPECT_GE(milp.gap, 0.0);
  EXPECT_LE(milp.gap, 1.0);
  EXPECT_EQ(milp.proven_optimal, milp.gap == 0.0);
  double walk_cost = 0.0;
  std::string why;
  ASSERT_TRUE(check_closed_walk(inst.graph(), milp.walk, 0, &walk_cost, &why)) << why;
}

TEST(CoveringTourReference, HeldKarpRefusesTooMuchWork) {
  const IrisInstance inst = random_instance(60, 5, 12, 0.1f, 5);
  const GroupSet groups = groups_for_pois(inst, all_pois(inst));
  ExactTour exact;
  EXPECT_EQ(held_karp_tour(inst.graph(), groups.view(), 0, 1e3, &exact), Status::kUnsupported);
}

TEST(IrisFiles, RandomPoiSubsetIsSeededAndSorted) {
  const IrisInstance inst = random_instance(30, 4, 20, 0.2f, 3);
  const std::vector<uint32_t> a = random_pois(inst, 8, 5), b = random_pois(inst, 8, 5),
                              c = random_pois(inst, 8, 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  ASSERT_EQ(a.size(), 8u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(random_pois(inst, 50, 1).size(), 20u);
}

}  // namespace
}  // namespace xd::inspect
