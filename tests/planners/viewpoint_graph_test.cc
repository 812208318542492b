// The onboard insertion of a mission's viewpoints into the pack graph (viewpoint_graph.h), on a
// synthetic 6-D pack whose TDR distance is the Euclidean distance in metres.
#include "xd/planners/viewpoint_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "synthetic_pack.h"
#include "xd/planners/covering_tour.h"
#include "xd/planners/part_clearance.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

class ViewpointGraphTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(test::build_open_box_pack(&pack_, 400, 3, 6), "");
    const ByteSpan bytes(pack_.data(), pack_.size());
    size_t size = 0;
    ASSERT_EQ(Planner::arena_bytes(bytes, PlannerConfig{}, &size), Status::kOk);
    planner_buffer_.resize(size);
    planner_arena_ = std::make_unique<Arena>(planner_buffer_.data(), planner_buffer_.size());
    ASSERT_EQ(planner_.configure(bytes, *planner_arena_, PlannerConfig{}), Status::kOk);
  }
  const GraphView& base() const { return planner_.pack().graph(); }
  InspectionMission mission(const std::vector<float>& xyz, uint32_t k, float max_cost) const {
    InspectionMission m;
    m.vertex_count = base().vertex_count;
    m.viewpoint_count = static_cast<uint32_t>(xyz.size() / 3);
    m.viewpoint_positions_m = Span<const float>(xyz.data(), xyz.size());
    m.viewpoint_link_k = k;
    m.viewpoint_link_max_cost = max_cost;
    return m;
  }

  std::vector<uint8_t> pack_, planner_buffer_;
  std::unique_ptr<Arena> planner_arena_;
  Planner planner_;
};

uint64_t graph_hash(const GraphView& g) {
  uint64_t h = fnv1a64(g.row_offsets.data(), g.row_offsets.size_bytes());
  h = fnv1a64(g.neighbors.data(), g.neighbors.size_bytes(), h);
  h = fnv1a64(g.costs.data(), g.costs.size_bytes(), h);
  return fnv1a64(g.states.data(), g.states.size_bytes(), h);
}

// GIVEN three viewpoints WHEN they are inserted THEN each is vertex V + j with its k nearest
// base vertices (by the TDR distance, here metres) as links stored both ways, the CSR is valid,
// the base edges keep their costs, nothing is allocated, and a second build is bit-identical.
TEST_F(ViewpointGraphTest, ViewpointsBecomeLinkedVerticesWithNoHeapAndTheSameBytesTwice) {
  const std::vector<float> xyz = {2.0f, 3.0f, 4.0f, 7.5f, 1.5f, 6.0f, 5.0f, 5.0f, 5.0f};
  const InspectionMission m = mission(xyz, 5, 1e3f);
  const ViewpointGraphLimits limits{4, 8};
  std::vector<uint8_t> buffer(ViewpointGraph::arena_bytes(base(), limits));
  Arena arena(buffer.data(), buffer.size());
  ViewpointGraph vg;
  ASSERT_EQ(vg.configure(base(), limits, arena), Status::kOk);
  arena.seal();
  ViewpointGraphStats stats;
  uint64_t hashes[2] = {};
  {
    test::AllocCounter counter;
    for (uint64_t& h : hashes) {
      ASSERT_EQ(vg.build(planner_, m, Span<const uint8_t>(), Budget{}, &stats), Status::kOk);
      h = graph_hash(vg.graph());
    }
    EXPECT_EQ(counter.allocations(), 0u);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  const GraphView& g = vg.graph();
  const uint32_t v = base().vertex_count;
  ASSERT_EQ(g.vertex_count, v + 3);
  EXPECT_EQ(stats.viewpoints, 3u);
  EXPECT_EQ(stats.links, 15u);
  EXPECT_EQ(stats.viewpoints_unlinked, 0u);
  EXPECT_EQ(g.edge_count(), base().edge_count() + 30);
  EXPECT_EQ(validate_cost_graph(vg.cost_graph()), Status::kOk);
  for (uint32_t j = 0; j < 3; ++j) {
    const uint32_t id = v + j;
    EXPECT_EQ(g.state(id)[0], xyz[j * 3]);
    EXPECT_EQ(g.state(id)[3], 0.0f);  // a hover state
    ASSERT_EQ(g.row_offsets[id + 1] - g.row_offsets[id], 5u);
    // The links are the 5 nearest base vertices in metres (the pack's TDR is the distance).
    std::vector<float> d;
    for (uint32_t u = 0; u < v; ++u) {
      const float* s = base().state(u);
      d.push_back(std::sqrt(
          (s[0] - xyz[j * 3]) * (s[0] - xyz[j * 3]) + (s[1] - xyz[j * 3 + 1]) * (s[1] - xyz[j * 3 + 1]) +
          (s[2] - xyz[j * 3 + 2]) * (s[2] - xyz[j * 3 + 2]) + s[3] * s[3] + s[4] * s[4] + s[5] * s[5]));
    }
    std::vector<float> sorted = d;
    std::sort(sorted.begin(), sorted.end());
    for (uint32_t e = g.row_offsets[id]; e < g.row_offsets[id + 1]; ++e) {
      const uint32_t u = g.neighbors[e];
      ASSERT_LT(u, v);
      EXPECT_LE(d[u], sorted[4] + 0.1f);     // the int8 encoder may swap near ties
      EXPECT_NEAR(g.costs[e], d[u], 0.05f);  // the int8 encoder's error
      bool back = false;                     // stored both ways, with the same cost
      for (uint32_t f = g.row_offsets[u]; f < g.row_offsets[u + 1]; ++f)
        back = back || (g.neighbors[f] == id && g.costs[f] == g.costs[e]);
      EXPECT_TRUE(back);
    }
  }
  // The base rows start with their own edges, unchanged.
  for (uint32_t u = 0; u < v; u += 37) {
    const uint32_t deg = base().row_offsets[u + 1] - base().row_offsets[u];
    for (uint32_t i = 0; i < deg; ++i) {
      EXPECT_EQ(g.neighbors[g.row_offsets[u] + i], base().neighbors[base().row_offsets[u] + i]);
      EXPECT_EQ(g.costs[g.row_offsets[u] + i], base().costs[base().row_offsets[u] + i]);
    }
  }
}

// GIVEN base route blocks and a part between a viewpoint and some of its neighbours WHEN
// inserted THEN the base blocks move with their edges and the links within the clearance of the
// part are left out (a viewpoint walled in is unlinked); a cost cap below every distance leaves
// it unlinked too.
TEST_F(ViewpointGraphTest, BlocksMoveWithTheirEdgesAndLinksNearAPartAreLeftOut) {
  const std::vector<float> xyz = {5.0f, 5.0f, 5.0f, 2.0f, 2.0f, 2.0f};
  InspectionMission m = mission(xyz, 8, 1e3f);
  // A slab 0.1 m thick at x = 5.3 .. 5.5 m, 2 m wide: it cuts the links of viewpoint 0 to its
  // east; a box around viewpoint 1 with a hole for it.
  const std::vector<float> boxes = {5.4f, 5.0f, 5.0f, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.05f, 1.0f, 1.0f,
                                    2.0f, 2.0f, 2.0f, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.2f,  0.2f, 0.2f};
  m.part_count = 2;
  m.part_boxes = Span<const float>(boxes.data(), boxes.size());
  m.clearance_m = 0.2f;
  std::vector<uint8_t> blocked((base().edge_count() + 7) / 8, 0);
  for (size_t i = 0; i < blocked.size(); ++i) blocked[i] = static_cast<uint8_t>((i * 37u + 11u) & 0xffu);
  const ViewpointGraphLimits limits{2, 8};
  std::vector<uint8_t> buffer(ViewpointGraph::arena_bytes(base(), limits));
  Arena arena(buffer.data(), buffer.size());
  ViewpointGraph vg;
  ASSERT_EQ(vg.configure(base(), limits, arena), Status::kOk);
  ViewpointGraphStats stats;
  ASSERT_EQ(vg.build(planner_, m, Span<const uint8_t>(blocked.data(), blocked.size()), Budget{}, &stats),
            Status::kOk);
  const CostGraph cg = vg.cost_graph();
  const GraphView& g = vg.graph();
  const uint32_t v = base().vertex_count;
  const CostGraph base_cg{v, base().row_offsets, base().neighbors, base().costs,
                          Span<const uint8_t>(blocked.data(), blocked.size())};
  for (uint32_t u = 0; u < v; ++u) {  // each base edge keeps its bit; links follow, unblocked
    const uint32_t deg = base().row_offsets[u + 1] - base().row_offsets[u];
    for (uint32_t i = 0; i < deg; ++i)
      ASSERT_EQ(cg.usable(g.row_offsets[u] + i), base_cg.usable(base().row_offsets[u] + i)) << u;
    for (uint32_t e = g.row_offsets[u] + deg; e < g.row_offsets[u + 1]; ++e) EXPECT_TRUE(cg.usable(e));
  }
  EXPECT_GT(stats.links_too_close, 0u);
  ASSERT_GT(g.row_offsets[v + 1], g.row_offsets[v]);
  for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) {
    // Every kept link keeps the clearance from the slab, sampled 5 mm apart.
    const float* a = g.state(v);
    const float* b = g.state(g.neighbors[e]);
    for (int i = 0; i <= 1000; ++i) {
      const float t = i / 1000.0f;
      const float p[3] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
      ASSERT_GE(box_distance_m(boxes.data(), p), 0.2f - 1e-3f) << "link " << e << " at t " << t;
    }
  }
  EXPECT_EQ(g.row_offsets[v + 2] - g.row_offsets[v + 1], 0u) << "viewpoint 1 sits inside a part's clearance";
  EXPECT_EQ(stats.viewpoints_unlinked, 1u);
  // A cost cap below every distance: no links at all.
  m.part_count = 0;
  m.part_boxes = Span<const float>();
  m.viewpoint_link_max_cost = 1e-6f;
  ASSERT_EQ(vg.build(planner_, m, Span<const uint8_t>(), Budget{}, &stats), Status::kOk);
  EXPECT_EQ(stats.links, 0u);
  EXPECT_EQ(stats.viewpoints_unlinked, 2u);
}

// GIVEN limits for 2 viewpoints and k 4 WHEN a mission has 3, or asks for k 5, or is for
// another graph, or the budget is cancelled THEN a clear Status, and the graph stays the base.
TEST_F(ViewpointGraphTest, RefusesMoreThanItsCapacityAndAnotherGraph) {
  const std::vector<float> xyz = {2, 2, 2, 3, 3, 3, 4, 4, 4};
  const ViewpointGraphLimits limits{2, 4};
  std::vector<uint8_t> buffer(ViewpointGraph::arena_bytes(base(), limits));
  Arena arena(buffer.data(), buffer.size());
  ViewpointGraph vg;
  ViewpointGraphStats stats;
  EXPECT_EQ(vg.build(planner_, mission(xyz, 4, 1e3f), Span<const uint8_t>(), Budget{}, &stats),
            Status::kNotConfigured);
  std::vector<uint8_t> small(buffer.size() / 2);
  Arena small_arena(small.data(), small.size());
  EXPECT_EQ(vg.configure(base(), limits, small_arena), Status::kArenaFull);
  EXPECT_EQ(vg.configure(base(), ViewpointGraphLimits{0, 4}, arena), Status::kInvalidArgument);
  EXPECT_EQ(vg.configure(base(), ViewpointGraphLimits{2, kMaxViewpointLinkK + 1}, arena),
            Status::kInvalidArgument);
  ASSERT_EQ(vg.configure(base(), limits, arena), Status::kOk);
  EXPECT_EQ(vg.build(planner_, mission(xyz, 4, 1e3f), Span<const uint8_t>(), Budget{}, &stats),
            Status::kCapacityExceeded);
  EXPECT_EQ(vg.graph().vertex_count, base().vertex_count);
  const std::vector<float> two(xyz.begin(), xyz.begin() + 6);
  EXPECT_EQ(vg.build(planner_, mission(two, 5, 1e3f), Span<const uint8_t>(), Budget{}, &stats),
            Status::kCapacityExceeded);
  InspectionMission other = mission(two, 4, 1e3f);
  other.vertex_count = base().vertex_count + 1;
  EXPECT_EQ(vg.build(planner_, other, Span<const uint8_t>(), Budget{}, &stats), Status::kInvalidArgument);
  const std::vector<uint8_t> short_blocks(1);
  EXPECT_EQ(vg.build(planner_, mission(two, 4, 1e3f), Span<const uint8_t>(short_blocks.data(), 1), Budget{},
                     &stats),
            Status::kInvalidArgument);
  const std::vector<float> nan_xyz = {2, 2, NAN, 3, 3, 3};
  EXPECT_EQ(vg.build(planner_, mission(nan_xyz, 4, 1e3f), Span<const uint8_t>(), Budget{}, &stats),
            Status::kInvalidArgument);
  std::atomic<bool> cancel{true};
  Budget cancelled;
  cancelled.cancel = &cancel;
  EXPECT_EQ(vg.build(planner_, mission(two, 4, 1e3f), Span<const uint8_t>(), cancelled, &stats),
            Status::kCancelled);
  EXPECT_EQ(vg.graph().vertex_count, base().vertex_count);
  ASSERT_EQ(vg.build(planner_, mission(two, 4, 1e3f), Span<const uint8_t>(), Budget{}, &stats), Status::kOk);
  EXPECT_EQ(vg.graph().vertex_count, base().vertex_count + 2);
}

}  // namespace
}  // namespace xd::planners
