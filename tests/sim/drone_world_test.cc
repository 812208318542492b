// The drone world: bridge generation, libccd collisions, dynamics, contact time, datasets.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "xd/rtcore/hash.h"
#include "xd/sim/bridge.h"
#include "xd/sim/drone_data.h"
#include "xd/sim/drone_svg.h"
#include "xd/sim/drone_world.h"

namespace xd::sim {
namespace {

uint64_t mesh_hash(const TriangleMesh& m) {
  return fnv1a64(m.vertices.data(), m.vertices.size() * sizeof(Vec3)) ^
         fnv1a64(m.triangles.data(), m.triangles.size() * sizeof(m.triangles[0]));
}

const ConvexPart& first_of_kind(const Bridge& b, const char* kind) {
  for (const ConvexPart& p : b.parts) {
    if (std::string(p.kind) == kind) return p;
  }
  ADD_FAILURE() << "no part of kind " << kind;
  return b.parts[0];
}

TEST(Bridge, SameSeedSameMeshOtherSeedOtherMesh) {
  Bridge a, b, c;
  ASSERT_EQ(generate_bridge(BridgeParams{7}, &a), Status::kOk);
  ASSERT_EQ(generate_bridge(BridgeParams{7}, &b), Status::kOk);
  ASSERT_EQ(generate_bridge(BridgeParams{8}, &c), Status::kOk);
  EXPECT_EQ(mesh_hash(a.mesh), mesh_hash(b.mesh));
  EXPECT_NE(mesh_hash(a.mesh), mesh_hash(c.mesh));
  EXPECT_GE(a.parts.size(), 1u + 2u + 2u + 2u * (1u + 5u + 4u));  // deck, girders, piers, two trusses
  EXPECT_EQ(a.mesh.vertex_part.size(), a.mesh.vertices.size());
}

TEST(Bridge, EveryPartAndVertexInsideTheWorldBox) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{3}, &b), Status::kOk);
  for (const Vec3& v : b.mesh.vertices) {
    EXPECT_GE(v.x, -1e-4f);
    EXPECT_GE(v.y, -1e-4f);
    EXPECT_GE(v.z, -1e-4f);
    EXPECT_LE(v.x, 10.0f);
    EXPECT_LE(v.y, 10.0f);
    EXPECT_LE(v.z, 10.0f);
  }
  for (const auto& t : b.mesh.triangles) {
    for (uint32_t i : t) EXPECT_LT(i, b.mesh.vertices.size());
  }
}

TEST(Bridge, RejectsBadParams) {
  Bridge b;
  EXPECT_EQ(generate_bridge(BridgeParams{1, 2.0f}, &b), Status::kInvalidArgument);
  EXPECT_EQ(generate_bridge(BridgeParams{1, 10.0f, 0.0f}, &b), Status::kInvalidArgument);
}

TEST(Bridge, OffRoundTripAndObjWritten) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{5}, &b), Status::kOk);
  const std::string off = ::testing::TempDir() + "bridge_rt.off",
                    obj = ::testing::TempDir() + "bridge_rt.obj";
  std::string error;
  ASSERT_EQ(write_off(b.mesh, off, &error), Status::kOk) << error;
  ASSERT_EQ(write_obj(b.mesh, obj, &error), Status::kOk) << error;
  TriangleMesh back;
  ASSERT_EQ(read_off(off, &back, &error), Status::kOk) << error;
  ASSERT_EQ(back.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(back.triangles, b.mesh.triangles);
  for (size_t i = 0; i < back.vertices.size(); ++i)
    EXPECT_NEAR(back.vertices[i].x, b.mesh.vertices[i].x, 1e-4f);
  FILE* f = std::fopen(off.c_str(), "w");
  std::fputs("OFF\n3 1 0\n0 0 0\n1 0 0\n", f);  // truncated
  std::fclose(f);
  EXPECT_EQ(read_off(off, &back, &error), Status::kCorrupt);
}

// GIVEN the bridge files of gen-data-drone WHEN a write fails THEN the reason comes back (the
// stdio writer did not check each write) and a missing directory is named.
TEST(Bridge, AFailedWriteOfItsFilesIsReported) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{5}, &b), Status::kOk);
  std::string error;
  EXPECT_EQ(write_off(b.mesh, "/dev/full", &error), Status::kIoError);
  EXPECT_NE(error.find("/dev/full: cannot write"), std::string::npos) << error;
  EXPECT_EQ(write_obj(b.mesh, "/dev/full", &error), Status::kIoError);
  const std::string missing = ::testing::TempDir() + "no-such-dir/b.parts";
  EXPECT_EQ(write_parts(b.parts, missing, &error), Status::kIoError);
  EXPECT_NE(error.find("cannot create a temporary file beside it"), std::string::npos) << error;
}

TEST(Collider, SphereAgainstTheDeckTopSurface) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{2}, &b), Status::kOk);
  const ConvexPart& deck = first_of_kind(b, "deck");
  const BridgeCollider collider(b.parts);
  // Between two truss panels' verticals: off the deck's centre line, above its top face.
  const float top = deck.center.z + deck.half_extent_m.z;
  const Vec3 above{deck.center.x + 0.37f, deck.center.y, top};
  EXPECT_TRUE(collider.sphere_collides(deck.center, 0.15f));
  EXPECT_TRUE(collider.sphere_collides(above + Vec3{0, 0, 0.10f}, 0.15f));
  EXPECT_FALSE(collider.sphere_collides(above + Vec3{0, 0, 0.20f}, 0.15f));
  EXPECT_NEAR(collider.penetration_depth_m(above + Vec3{0, 0, 0.10f}, 0.15f), 0.05f, 2e-3f);
  EXPECT_EQ(collider.penetration_depth_m(above + Vec3{0, 0, 0.20f}, 0.15f), 0.0f);
  EXPECT_FALSE(collider.sphere_collides({0.5f, 0.5f, 9.5f}, 0.15f));
  // A segment through the deck is blocked, one above it is free.
  EXPECT_FALSE(collider.segment_free(above + Vec3{0, 0, 1.0f}, above + Vec3{0, 0, -1.0f}, 0.15f, 5));
  EXPECT_TRUE(collider.segment_free({0.5f, 0.5f, 9.5f}, {9.5f, 0.5f, 9.5f}, 0.15f, 5));
}

TEST(Collider, PenetrationDepthIsHowFarTheSphereMustMoveEvenAtTheEndOfALongMember) {
  // A long box (a chord), turned about z, alone: where libccd's MPR estimate, taken along the
  // line between the centres, can be far off for a sphere near the chord's end.
  ConvexPart chord;
  chord.kind = "chord";
  chord.center = {5.0f, 5.0f, 5.0f};
  const float c = cosf(0.3f), s = sinf(0.3f);
  chord.axes = {Vec3{c, s, 0.0f}, Vec3{-s, c, 0.0f}, Vec3{0.0f, 0.0f, 1.0f}};
  chord.half_extent_m = {3.5f, 0.1f, 0.1f};
  const BridgeCollider collider({chord});
  const Vec3 end = chord.center + 3.5f * chord.axes[0];
  // Just inside the end face, on the axis: out through that face, 2 cm + r.
  const Vec3 inside = end - 0.02f * chord.axes[0];
  EXPECT_TRUE(collider.sphere_collides(inside, 0.15f));
  EXPECT_NEAR(collider.penetration_depth_m(inside, 0.15f), 0.17f, 1e-4f);
  // Beside the end, 0.1 m off the side face: r - 0.1.
  const Vec3 beside = end - 0.05f * chord.axes[0] + 0.2f * chord.axes[1];
  EXPECT_TRUE(collider.sphere_collides(beside, 0.15f));
  EXPECT_NEAR(collider.penetration_depth_m(beside, 0.15f), 0.05f, 1e-4f);
  // Off the corner edge: r minus the distance to the edge.
  const Vec3 corner = end + 0.06f * chord.axes[0] + 0.18f * chord.axes[1];
  EXPECT_TRUE(collider.sphere_collides(corner, 0.15f));
  EXPECT_NEAR(collider.penetration_depth_m(corner, 0.15f), 0.15f - 0.1f, 1e-4f);
  // Deep inside: the nearest face, never more than r + the smallest half extent.
  EXPECT_NEAR(collider.penetration_depth_m(chord.center, 0.15f), 0.25f, 1e-4f);
  EXPECT_EQ(collider.penetration_depth_m(end + 0.2f * chord.axes[0], 0.15f), 0.0f);
}

TEST(DroneWorld, DoubleIntegratorWithClippedAcceleration) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{2}, &b), Status::kOk);
  DroneWorld world(b, DroneParams{}, 2);
  world.set_state(0, {{1, 1, 9}, {1, 0, 0}});
  world.set_state(1, {{9, 9, 9}, {0, 0, 0}});
  const Vec3 a[2] = {{10, -1, 0}, {0, 0, -5}};
  world.step(a);
  EXPECT_FLOAT_EQ(world.state(0).position_m.x, 1.0f + 0.05f * 1.0f);
  EXPECT_FLOAT_EQ(world.state(0).velocity_mps.x, 1.0f + 0.05f * 3.0f);  // clipped to 3
  EXPECT_FLOAT_EQ(world.state(0).velocity_mps.y, -0.05f);
  EXPECT_FLOAT_EQ(world.state(1).velocity_mps.z, -0.15f);
  EXPECT_FLOAT_EQ(world.state(1).position_m.z, 9.0f);  // position moves with the old velocity
  EXPECT_EQ(world.contact_steps(0), 0u);
}

TEST(DroneWorld, ContactTimeCountsStepsInsideAPart) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{2}, &b), Status::kOk);
  const ConvexPart& deck = first_of_kind(b, "deck");
  DroneWorld world(b, DroneParams{}, 1);
  world.set_state(0, {deck.center, {0, 0, 0}});
  const Vec3 zero{};
  for (int i = 0; i < 4; ++i) world.step(&zero);
  EXPECT_EQ(world.contact_steps(0), 4u);
  EXPECT_FLOAT_EQ(world.contact_s(0), 0.2f);
  EXPECT_GT(world.max_penetration_m(0), 0.15f);
  world.set_state(0, {{0.5f, 0.5f, 9.5f}, {0, 0, 0}});
  world.reset_counters();
  world.step(&zero);
  EXPECT_FALSE(world.in_contact(0));
  EXPECT_EQ(world.contact_steps(0), 0u);
}

TEST(DroneData, RolloutsReplayWithoutContactAndAreDeterministic) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{1}, &b), Status::kOk);
  DroneDataRecipe recipe;
  recipe.episodes = 12;
  Dataset d1, d2;
  DroneDataStats stats;
  ASSERT_EQ(generate_drone_dataset(b, DroneParams{}, recipe, 9, &d1, &stats), Status::kOk);
  ASSERT_EQ(generate_drone_dataset(b, DroneParams{}, recipe, 9, &d2, nullptr), Status::kOk);
  EXPECT_EQ(d1.observations, d2.observations);
  EXPECT_EQ(d1.actions, d2.actions);
  ASSERT_EQ(d1.episodes(), 12u);
  EXPECT_EQ(d1.observation_dim, 6u);
  EXPECT_EQ(d1.action_dim, 3u);
  EXPECT_EQ(d1.rows(), 12u * 200u);
  EXPECT_GE(stats.attempts, 12u);
  EXPECT_GT(stats.grid_free_vertices, 0u);
  EXPECT_LT(stats.grid_free_vertices, stats.grid_vertices);
  // Replaying the stored actions through the world reproduces every state, without contact.
  DroneWorld world(b, DroneParams{}, 1);
  float max_speed = 0.0f;
  for (size_t e = 0; e < d1.episodes(); ++e) {
    const float* o = d1.observation(d1.episode_begin(e));
    world.set_state(0, {{o[0], o[1], o[2]}, {o[3], o[4], o[5]}});
    world.reset_counters();
    for (uint32_t r = d1.episode_begin(e); r < d1.episode_end(e); ++r) {
      const float* s = d1.observation(r);
      ASSERT_EQ(world.state(0).position_m.x, s[0]);
      ASSERT_EQ(world.state(0).velocity_mps.z, s[5]);
      const float* a = d1.actions.data() + r * 3;
      for (int k = 0; k < 3; ++k) ASSERT_LE(a[k] * a[k], 9.0f + 1e-5f);
      const Vec3 acc{a[0], a[1], a[2]};
      world.step(&acc);
      max_speed = std::max(max_speed, norm(world.state(0).velocity_mps));
    }
    EXPECT_EQ(world.contact_steps(0), 0u) << "episode " << e;
  }
  EXPECT_GT(max_speed, 0.5f);  // the drones really fly
}

TEST(DroneSvg, DrawsPartsPoisAndTour) {
  Bridge b;
  ASSERT_EQ(generate_bridge(BridgeParams{1}, &b), Status::kOk);
  DroneScene scene;
  scene.title = "t";
  scene.pois = {{1, 1, 1}, {2, 2, 2}};
  scene.poi_seen = {1, 0};
  scene.tour = {{1, 1, 1}, {3, 3, 3}, {1, 1, 1}};
  for (OrthoView v : {OrthoView::kTop, OrthoView::kSide, OrthoView::kFront}) {
    const std::string svg = render_drone_svg(b, scene, v);
    size_t polygons = 0;
    for (size_t at = svg.find("<polygon"); at != std::string::npos; at = svg.find("<polygon", at + 1))
      ++polygons;
    EXPECT_EQ(polygons, b.parts.size());
    EXPECT_NE(svg.find("#2ca02c"), std::string::npos);
    EXPECT_NE(svg.find("#d62728"), std::string::npos);
    EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  }
  OrthoView parsed;
  EXPECT_TRUE(parse_ortho_view("side", &parsed));
  EXPECT_EQ(parsed, OrthoView::kSide);
  EXPECT_FALSE(parse_ortho_view("diagonal", &parsed));
}

}  // namespace
}  // namespace xd::sim
