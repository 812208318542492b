#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "xd/rtcore/det_math.h"
#include "xd/rtcore/finite.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/status.h"

namespace xd {
namespace {

// The first outputs of the PCG reference demo (pcg32-demo, pcg32_srandom_r(&rng, 42, 54)).
TEST(Pcg32, MatchesThePcgReferenceSequence) {
  Pcg32 rng(42, 54);
  const uint32_t expected[6] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u, 0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
  for (uint32_t e : expected) EXPECT_EQ(rng.next_u32(), e);
}

// Hash constants pin the streams: any change to the generator, the uniform mapping or the
// Gaussian (including det_log) changes them. Recorded from this implementation on x86-64;
// the Cortex-M build checks the same constants.
constexpr uint64_t kUniformHash = 0x0ca21e6cd5f231f4ull;
constexpr uint64_t kGaussianHash = 0x3d9c19d46025bbb8ull;

TEST(Pcg32, UniformStreamHashIsPinned) {
  Pcg32 rng(2026, 1);
  uint64_t hash = kFnv1a64Offset;
  for (int i = 0; i < 10000; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    hash = fnv1a64(&u, sizeof(u), hash);
  }
  EXPECT_EQ(hash, kUniformHash) << std::hex << hash;
}

TEST(Gaussian, StreamHashIsPinnedAndMomentsAreStandard) {
  Pcg32 rng(2026, 2);
  Gaussian gauss;
  uint64_t hash = kFnv1a64Offset;
  double sum = 0, sum_sq = 0, sum_4 = 0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const double z = gauss.next(rng);
    if (i < 10000) hash = fnv1a64(&z, sizeof(z), hash);
    sum += z;
    sum_sq += z * z;
    sum_4 += z * z * z * z;
  }
  EXPECT_EQ(hash, kGaussianHash) << std::hex << hash;
  const double mean = sum / kN, var = sum_sq / kN - mean * mean;
  // Standard errors at n = 2e5: mean 0.0022, variance 0.0032, 4th moment 0.024; bounds ~5 sigma.
  EXPECT_NEAR(mean, 0.0, 0.011);
  EXPECT_NEAR(var, 1.0, 0.016);
  EXPECT_NEAR(sum_4 / kN, 3.0, 0.12);
}

TEST(Pcg32, BoundedIsInRangeAndCoversIt) {
  Pcg32 rng(5);
  int counts[7] = {};
  for (int i = 0; i < 70000; ++i) {
    const uint32_t r = rng.bounded(7);
    ASSERT_LT(r, 7u);
    ++counts[r];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);  // ~5 sigma
  EXPECT_EQ(rng.bounded(0), 0u);
}

TEST(DetMath, LogAndExpAgreeWithLibmToAFewUlp) {
  for (double x : {1e-300, 1e-10, 0.001, 0.5, 0.7071, 1.0, 1.5, 2.0, 3.14159, 1e5, 1e300}) {
    EXPECT_NEAR(det_log(x), std::log(x), 4e-16 * std::fabs(std::log(x)) + 1e-300) << x;
  }
  for (double x : {-700.0, -20.0, -1.0, -1e-8, 0.0, 0.5, 1.0, 10.0, 300.0, 700.0}) {
    EXPECT_NEAR(det_exp(x), std::exp(x), 4e-16 * std::exp(x)) << x;
  }
  EXPECT_TRUE(std::isnan(det_log(-1.0)));
  EXPECT_TRUE(std::isinf(det_log(0.0)));
  EXPECT_EQ(det_exp(-800.0), 0.0);
  EXPECT_EQ(det_sqrt(2.25), 1.5);
}

// The one finite check (rtcore/planners/hal): agrees with libm on the edge cases, without it.
TEST(Finite, AgreesWithLibmOnNanInfinitiesExtremesAndSubnormals) {
  const float fs[] = {0.0f,   -0.0f, 1.0f, -3.5f,    3.4028235e38f, -3.4028235e38f,
                      1e-45f, NAN,   -NAN, INFINITY, -INFINITY};
  for (float x : fs) {
    EXPECT_EQ(is_finite(x), static_cast<bool>(std::isfinite(x))) << x;
    EXPECT_EQ(is_nan(x), static_cast<bool>(std::isnan(x))) << x;
    const double d = x;
    EXPECT_EQ(is_finite(d), static_cast<bool>(std::isfinite(d))) << d;
    EXPECT_EQ(is_nan(d), static_cast<bool>(std::isnan(d))) << d;
  }
  EXPECT_TRUE(is_finite(1.7976931348623157e308));
  EXPECT_FALSE(is_finite(1.7976931348623157e308 * 2.0));
}

TEST(Crc32, StandardCheckValueAndChaining) {
  const char* text = "123456789";
  EXPECT_EQ(crc32(text, 9), 0xCBF43926u);
  EXPECT_EQ(crc32_update(crc32(text, 4), text + 4, 5), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Fnv1a, PublishedTestVectors) {
  EXPECT_EQ(fnv1a32("", 0), 0x811c9dc5u);
  EXPECT_EQ(fnv1a32("a", 1), 0xe40c292cu);
  EXPECT_EQ(fnv1a32("foobar", 6), 0xbf9cf968u);
  EXPECT_EQ(fnv1a64("a", 1), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar", 6), 0x85944171f73967e8ull);
}

TEST(Status, NamesAreDistinctAndStable) {
  EXPECT_STREQ(status_name(Status::kOk), "kOk");
  EXPECT_STREQ(status_name(Status::kArenaFull), "kArenaFull");
  EXPECT_STREQ(status_name(static_cast<Status>(-999)), "kUnknownStatus");
  for (int v = -17; v < 0; ++v) EXPECT_LT(static_cast<int>(static_cast<Status>(v)), 0);
}

Status fails_then_returns() {
  XD_RETURN_IF_ERROR(Status::kCorrupt);
  return Status::kOk;
}

TEST(Status, ReturnIfErrorPropagates) { EXPECT_EQ(fails_then_returns(), Status::kCorrupt); }

}  // namespace
}  // namespace xd
