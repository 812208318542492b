// The drone inspection survey end to end on the shipped drone pack (packs/drone/): a short
// mission flown by both methods, with coverage, contact, heap and determinism checked.
#include "xd/inspect/survey.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "xd/rtcore/hash.h"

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
