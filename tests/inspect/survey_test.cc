// The drone inspection survey end to end on the shipped drone pack (packs/drone/): a short
// mission flown by both methods, with coverage, contact, heap and determinism checked.
#include "xd/inspect/survey.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "xd/planners/inspection_mission.h"
#include "xd/planners/part_clearance.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/bridge.h"
#include "xd/sim/drone_world.h"

namespace xd::inspect {
namespace {

constexpr const char* kPack = XD_DRONE_PACK;

uint64_t flown_hash(const SurveyResult& r) {
  return fnv1a64(r.flown.data(), r.flown.size() * sizeof(sim::Vec3));
}

class Survey : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string error;
    context_ = SurveyContext::open(kPack, 1, &error).release();
    ASSERT_NE(context_, nullptr) << error;
  }
  static void TearDownTestSuite() { delete context_; }

  // A fixed number of tour rounds under a generous budget: the tour, hence the flight, does
  // not depend on the machine's speed.
  static SurveyParams params(SurveyMethod method, uint32_t pois) {
    SurveyParams p;
    p.method = method;
    p.pois = pois;
    p.tour_budget_ms = 60000;
    p.tour_rounds = 50;
    return p;
  }
  static SurveyContext* context_;
};
SurveyContext* Survey::context_ = nullptr;

// GIVEN the drone pack and 8 POIs WHEN the mission is flown with guided diffusion THEN the
// flown path sees most POIs, no contact lasts 1 s (the paper's tolerance), every plan call and
// the tour allocate nothing, and each window's plan was exact.
TEST_F(Survey, XDiffuserFliesTheTourWithoutHeap) {
  SurveyResult r;
  std::string error;
  ASSERT_TRUE(context_->run(params(SurveyMethod::kXDiffuser, 8), &r, &error)) << error;
  EXPECT_EQ(r.pois, 8u);
  EXPECT_GE(r.coverage, 0.75) << "seen " << r.coverage;
  EXPECT_LT(r.longest_contact_s, 1.0);
  EXPECT_EQ(r.heap_allocations, 0u);
  EXPECT_GT(r.windows, 2u);
  EXPECT_EQ(r.windows_not_exact, 0u);
  ASSERT_EQ(r.coverage_over_time.size(), r.flown.size());
  for (size_t i = 1; i < r.coverage_over_time.size(); ++i) {
    ASSERT_GE(r.coverage_over_time[i], r.coverage_over_time[i - 1]);  // seen stays seen
  }
  EXPECT_FLOAT_EQ(r.coverage_over_time.back(), static_cast<float>(r.coverage));
}

// Same pack, parameters and seeds: the same flight, bit for bit (tour, plans, tracking).
TEST_F(Survey, SameInputsGiveTheSameFlight) {
  SurveyResult a, b;
  std::string error;
  ASSERT_TRUE(context_->run(params(SurveyMethod::kXDiffuser, 4), &a, &error)) << error;
  ASSERT_TRUE(context_->run(params(SurveyMethod::kXDiffuser, 4), &b, &error)) << error;
  EXPECT_EQ(flown_hash(a), flown_hash(b));
  EXPECT_EQ(a.tour_cost, b.tour_cost);
  SurveyParams other = params(SurveyMethod::kXDiffuser, 4);
  other.plan_seed = 2;  // other denoiser noise: another flight over the same tour
  ASSERT_TRUE(context_->run(other, &b, &error)) << error;
  EXPECT_EQ(a.tour_cost, b.tour_cost);
  EXPECT_NE(flown_hash(a), flown_hash(b));
}

// The graph baseline flies the same tour's waypoints, interpolated, with no plan calls; the
// tour agrees with the exact Held-Karp reference to within 5 % at 4 POIs.
TEST_F(Survey, GraphBaselineFliesTheSameTour) {
  SurveyResult x, g;
  std::string error;
  ASSERT_TRUE(context_->run(params(SurveyMethod::kXDiffuser, 4), &x, &error)) << error;
  ASSERT_TRUE(context_->run(params(SurveyMethod::kGraph, 4), &g, &error)) << error;
  EXPECT_EQ(x.tour_cost, g.tour_cost);
  EXPECT_EQ(g.windows, 0u);
  EXPECT_TRUE(g.plan_ms.empty());
  ASSERT_TRUE(std::isfinite(g.held_karp_cost));
  EXPECT_LE(g.tour_cost, 1.05 * g.held_karp_cost);
  EXPECT_GE(g.coverage, 0.5);
}

// GIVEN the pack's graph WHEN a mission is built THEN it carries route blocks for exactly the
// edges whose segment passes within the clearance of a part (checked again here with denser
// samples) and the parts themselves; the tour flown on it walks no edge that touches the bridge.
TEST_F(Survey, PackMissionBlocksTheEdgesThatCrossTheBridgeAndTheTourAvoidsThem) {
  SurveyParams p = params(SurveyMethod::kGraph, 16);
  PackMission mission;
  std::string error;
  ASSERT_TRUE(context_->build_mission(p, &mission, &error)) << error;
  std::vector<uint32_t> words((mission.blob.size() + 3) / 4);
  memcpy(words.data(), mission.blob.data(), mission.blob.size());
  planners::InspectionMission m;
  const char* why = nullptr;
  ASSERT_EQ(planners::open_inspection_mission(
                ByteSpan(reinterpret_cast<const uint8_t*>(words.data()), mission.blob.size()), &m, &why),
            Status::kOk)
      << why;
  const planners::CostGraph g = context_->cost_graph();
  ASSERT_EQ(m.blocked_edge_count, g.neighbors.size());
  sim::Bridge bridge;
  ASSERT_EQ(sim::generate_bridge(sim::BridgeParams{}, &bridge), Status::kOk);
  EXPECT_EQ(m.part_count, bridge.parts.size());
  EXPECT_FLOAT_EQ(m.clearance_m, p.route_clearance_m);
  const sim::BridgeCollider collider(bridge.parts);
  auto at = [&](uint32_t v) { return context_->vertex_position(v); };
  uint32_t blocked = 0, disagreements = 0;
  for (uint32_t u = 0; u < g.vertex_count; ++u) {
    for (uint32_t e = g.row_offsets[u]; e < g.row_offsets[u + 1]; e += 7) {  // every 7th edge
      const uint32_t w = g.neighbors[e];
      const bool is_blocked = ((m.blocked_edges[e >> 3] >> (e & 7u)) & 1u) != 0;
      blocked += is_blocked;
      const int samples = 2 + static_cast<int>(sim::distance(at(u), at(w)) / 0.01f);
      const bool free = collider.segment_free(at(u), at(w), p.route_clearance_m, samples);
      // 5 cm sampling can miss a graze of under 2 mm that 1 cm sampling finds: nothing else.
      if (free == is_blocked) {
        disagreements += 1;
        EXPECT_TRUE(is_blocked == false &&
                    collider.segment_free(at(u), at(w), p.route_clearance_m - 0.002f, samples))
            << "edge " << u << " -> " << w << (is_blocked ? " blocked but free" : " free but crossing");
      }
    }
  }
  EXPECT_GT(blocked, 0u);
  EXPECT_LE(disagreements, 3u);
  SurveyResult r;
  ASSERT_TRUE(context_->run(p, &r, &error)) << error;
  EXPECT_GT(r.blocked_edges, 0u);
  for (size_t k = 1; k < r.tour_positions.size(); ++k) {
    const sim::Vec3 a = r.tour_positions[k - 1], b = r.tour_positions[k];
    EXPECT_TRUE(collider.segment_free(a, b, p.route_clearance_m - 0.002f,
                                      2 + static_cast<int>(sim::distance(a, b) / 0.01f)))
        << "walk step " << k;
  }
  // Without route blocks the same tour crosses the bridge somewhere (what the blocks are for).
  p.route_clearance_m = 0.0f;
  ASSERT_TRUE(context_->run(p, &r, &error)) << error;
  EXPECT_EQ(r.blocked_edges, 0u);
  uint32_t crossing = 0;
  for (size_t k = 1; k < r.tour_positions.size(); ++k) {
    const sim::Vec3 a = r.tour_positions[k - 1], b = r.tour_positions[k];
    crossing += collider.segment_free(a, b, 0.2f, 2 + static_cast<int>(sim::distance(a, b) / 0.01f)) ? 0 : 1;
  }
  EXPECT_GT(crossing, 0u);
}

// GIVEN guided diffusion with the clearance check WHEN 8 POIs are flown THEN every flown
// reference knot of a plan keeps the clearance (a window that does not is replaced by the
// tour's interpolation and counted), with zero heap.
float p_clearance() { return SurveyParams{}.route_clearance_m; }

TEST_F(Survey, PlansCloserThanTheClearanceAreNotFlown) {
  SurveyResult r;
  std::string error;
  ASSERT_TRUE(context_->run(params(SurveyMethod::kXDiffuser, 8), &r, &error)) << error;
  EXPECT_EQ(r.heap_allocations, 0u);
  EXPECT_GT(r.blocked_edges, 0u);
  ASSERT_GT(r.windows, r.windows_too_close);  // some plans were flown
  EXPECT_GE(r.plan_reference_min_distance_m, p_clearance());
  EXPECT_GT(r.control_effort, 0.0);
}

// GIVEN every mission of the survey's protocol (n = 4 ... 128 POIs, POI seeds 1-3) WHEN built
// THEN no POI is without a viewpoint group; the groups name graph vertices or the mission's
// sampled viewpoints; every sampled viewpoint keeps 0.2 m (radius + margin) from every part
// (point-to-box distance) and lies within the observe radius of a POI whose group holds it.
// Without sampled viewpoints the same missions do leave POIs without a group.
TEST_F(Survey, EverySurveyMissionHasAViewpointGroupForEveryPoi) {
  uint32_t without_sampling = 0;
  for (uint32_t n : {4u, 8u, 16u, 32u, 64u, 128u}) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      SurveyParams p = params(SurveyMethod::kXDiffuser, n);
      p.poi_seed = seed;
      PackMission mission;
      std::string error;
      ASSERT_TRUE(context_->build_mission(p, &mission, &error)) << error;
      EXPECT_EQ(mission.stats.pois_without_viewpoint, 0u) << "n " << n << " seed " << seed;
      planners::InspectionMission m;
      const char* why = nullptr;
      ASSERT_EQ(
          planners::open_inspection_mission(ByteSpan(mission.blob.data(), mission.blob.size()), &m, &why),
          Status::kOk)
          << why;
      ASSERT_EQ(m.poi_count, n);
      EXPECT_GT(m.viewpoint_count, 0u);
      for (uint32_t g = 0; g < m.poi_count; ++g) {
        ASSERT_GT(m.groups.offsets[g + 1], m.groups.offsets[g])
            << "POI " << g << " of n " << n << " seed " << seed;
        for (uint32_t k = m.groups.offsets[g]; k < m.groups.offsets[g + 1]; ++k) {
          const uint32_t id = m.groups.members[k];
          ASSERT_LT(id, m.vertex_count + m.viewpoint_count);
          if (id < m.vertex_count) continue;
          const float* at = m.viewpoint_positions_m.data() + size_t{id - m.vertex_count} * 3;
          const float* poi = m.poi_positions_m.data() + size_t{g} * 3;
          const float d =
              std::sqrt((at[0] - poi[0]) * (at[0] - poi[0]) + (at[1] - poi[1]) * (at[1] - poi[1]) +
                        (at[2] - poi[2]) * (at[2] - poi[2]));
          EXPECT_LE(d, p.plan_observe_radius_m + 1e-4f);
        }
      }
      for (uint32_t j = 0; j < m.viewpoint_count; ++j) {
        for (uint32_t part = 0; part < m.part_count; ++part) {
          EXPECT_GE(
              planners::box_distance_m(m.part_boxes.data() + size_t{part} * planners::kMissionPartFloats,
                                       m.viewpoint_positions_m.data() + size_t{j} * 3),
              0.2f - 1e-3f);  // the drone's radius and the data's margin, at the least
        }
      }
      if (n == 128 && seed == 1) {  // deterministic: the same bytes again
        PackMission again;
        ASSERT_TRUE(context_->build_mission(p, &again, &error)) << error;
        EXPECT_EQ(fnv1a64(again.blob.data(), again.blob.size()),
                  fnv1a64(mission.blob.data(), mission.blob.size()));
      }
      p.viewpoints_per_poi = 0;
      ASSERT_TRUE(context_->build_mission(p, &mission, &error)) << error;
      without_sampling += mission.stats.pois_without_viewpoint;
    }
  }
  EXPECT_GT(without_sampling, 0u);
}

TEST_F(Survey, BadParametersAreRefusedWithAReason) {
  SurveyResult r;
  std::string error;
  SurveyParams p = params(SurveyMethod::kXDiffuser, 0);
  EXPECT_FALSE(context_->run(p, &r, &error));
  EXPECT_NE(error.find("pois"), std::string::npos);
  p = params(SurveyMethod::kXDiffuser, 4);
  p.guidance = std::nanf("");
  EXPECT_FALSE(context_->run(p, &r, &error));
  // The shipped pack has int8 weights only: float networks would fly every window's fallback.
  ASSERT_FALSE(context_->has_float_networks());
  p = params(SurveyMethod::kXDiffuser, 4);
  p.float_networks = true;
  EXPECT_FALSE(context_->run(p, &r, &error));
  EXPECT_NE(error.find("int8 weights only"), std::string::npos) << error;
}

// GIVEN the seed-1 drone pack WHEN another bridge is asked for THEN refused (it flew that
// bridge); without a seed, the pack's own bridge.
TEST(SurveyOpen, TheBridgeIsThePacks) {
  std::string error;
  EXPECT_EQ(SurveyContext::open(kPack, 2, &error), nullptr);
  EXPECT_NE(error.find("--bridge-seed 2 is not the bridge of"), std::string::npos) << error;
  const std::unique_ptr<SurveyContext> own = SurveyContext::open(kPack, std::nullopt, &error);
  ASSERT_NE(own, nullptr) << error;
  EXPECT_EQ(own->bridge_seed(), 1u);
}

TEST(SurveyOpen, AMazePackOrAMissingFileIsRefused) {
  std::string error;
  EXPECT_EQ(SurveyContext::open(XD_MAZE_PACK, 1, &error), nullptr);
  EXPECT_NE(error.find("drone"), std::string::npos) << error;
  EXPECT_EQ(SurveyContext::open("/nonexistent/drone.xdp", 1, &error), nullptr);
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace xd::inspect
