// Viewpoints: farthest-point sampling, CGAL line of sight against the bridge mesh, groups.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "xd/inspect/viewpoints.h"
#include "xd/sim/bridge.h"

namespace xd::inspect {
namespace {

const sim::ConvexPart& deck_of(const sim::Bridge& b) {
  for (const sim::ConvexPart& p : b.parts) {
    if (std::string(p.kind) == "deck") return p;
  }
  ADD_FAILURE() << "no deck";
  return b.parts[0];
}

TEST(FarthestPointSampling, EachPickIsTheFarthestFromThoseBefore) {
  std::vector<sim::Vec3> pts;
  for (int i = 0; i < 200; ++i) {
    pts.push_back({static_cast<float>(i % 10), static_cast<float>((i / 10) % 5), static_cast<float>(i / 50)});
  }
  std::vector<uint8_t> eligible(pts.size(), 1);
  eligible[7] = 0;
  const std::vector<uint32_t> a = farthest_point_sampling(pts, eligible, 16, 3);
  EXPECT_EQ(a, farthest_point_sampling(pts, eligible, 16, 3));
  ASSERT_EQ(a.size(), 16u);
  for (size_t k = 1; k < a.size(); ++k) {
    EXPECT_NE(a[k], 7u);
    const auto nearest_chosen = [&](uint32_t p) {
      float d = INFINITY;
      for (size_t j = 0; j < k; ++j) d = std::min(d, sim::distance(pts[p], pts[a[j]]));
      return d;
    };
    const float picked = nearest_chosen(a[k]);
    for (uint32_t p = 0; p < pts.size(); ++p) {
      if (eligible[p]) {
        EXPECT_LE(nearest_chosen(p), picked) << "pick " << k;
      }
    }
  }
  // More asked than distinct points: it stops.
  EXPECT_EQ(farthest_point_sampling({{0, 0, 0}, {0, 0, 0}, {1, 0, 0}}, {1, 1, 1}, 5, 1).size(), 2u);
  EXPECT_TRUE(farthest_point_sampling(pts, std::vector<uint8_t>(pts.size(), 0), 4, 1).empty());
}

TEST(LineOfSight, TheDeckBlocksAndOpenAirDoesNot) {
  sim::Bridge b;
  ASSERT_EQ(sim::generate_bridge(sim::BridgeParams{1}, &b), Status::kOk);
  const LineOfSight sight(b.mesh);
  EXPECT_EQ(sight.triangle_count(), b.mesh.triangles.size());
  const sim::ConvexPart& deck = deck_of(b);
  const sim::Vec3 c = deck.center;
  const float top = c.z + deck.half_extent_m.z, bottom = c.z - deck.half_extent_m.z;
  const sim::Vec3 below{c.x + 0.37f, c.y, bottom - 0.5f}, above{c.x + 0.37f, c.y, top + 0.5f};
  EXPECT_FALSE(sight.clear(below, above));
  EXPECT_TRUE(sight.clear({0.2f, 0.2f, 9.0f}, {9.8f, 0.2f, 9.0f}));
}

TEST(ViewpointGroups, RadiusAndOcclusionBothCount) {
  sim::Bridge b;
  ASSERT_EQ(sim::generate_bridge(sim::BridgeParams{1}, &b), Status::kOk);
  const LineOfSight sight(b.mesh);
  const sim::ConvexPart& deck = deck_of(b);
  const float top = deck.center.z + deck.half_extent_m.z, bottom = deck.center.z - deck.half_extent_m.z;
  const sim::Vec3 poi{deck.center.x + 0.37f, deck.center.y, top};  // on the deck's top face
  const std::vector<sim::Vec3> positions = {
      {poi.x, poi.y, top + 0.6f},         // 0: above, 0.6 m: sees it
      {poi.x, poi.y, bottom - 0.3f},      // 1: under the deck, within 1 m: occluded
      {poi.x, poi.y, top + 1.5f},         // 2: above but 1.5 m away: too far
      {poi.x + 0.5f, poi.y, top + 0.5f},  // 3: oblique, 0.71 m: sees it
  };
  const auto groups = viewpoint_groups(sight, {poi}, positions, ViewpointParams{});
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0], (std::vector<uint32_t>{0, 3}));
}

TEST(ViewpointGroups, BuriedMeshVerticesAreNotCandidatePois) {
  sim::Bridge b;
  ASSERT_EQ(sim::generate_bridge(sim::BridgeParams{1}, &b), Status::kOk);
  const std::vector<uint8_t> visible = visible_mesh_vertices(b);
  ASSERT_EQ(visible.size(), b.mesh.vertices.size());
  size_t buried = 0;
  for (uint32_t v = 0; v < visible.size(); ++v) {
    EXPECT_EQ(visible[v] == 0, sim::vertex_inside_other_part(b, v, 1e-3f));
    buried += visible[v] == 0;
  }
  EXPECT_GT(buried, 0u);  // truss bars overlap at their joints
  EXPECT_LT(buried, visible.size() / 2);
}

}  // namespace
}  // namespace xd::inspect
