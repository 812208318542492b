// Eigen inside rtcore/planners must trap on a heap allocation in every build type: Eigen's own
// EIGEN_NO_MALLOC check is an assert that NDEBUG removes, so xd/rtcore/eigen.h routes it to
// xd::panic. This file includes Eigen exactly as rtcore code does.
#include "xd/rtcore/eigen.h"

#include <gtest/gtest.h>

namespace {

// A dynamic-size product with no .noalias() needs a heap temporary.
__attribute__((noinline)) float allocating_product(const float* a, const float* x, int n) {
  const Eigen::Map<const Eigen::MatrixXf> m(a, n, n);
  const Eigen::Map<const Eigen::VectorXf> v(x, n);
  const Eigen::VectorXf y = m * v;  // allocates: must trap
  return y.sum();
}

__attribute__((noinline)) float fixed_size_product(const float* a, const float* x) {
  const Eigen::Map<const Eigen::Matrix4f> m(a);
  const Eigen::Map<const Eigen::Vector4f> v(x);
  const Eigen::Vector4f y = m * v;  // fixed size: on the stack
  return y.sum();
}

TEST(EigenNoMallocDeathTest, DynamicAllocationTrapsEvenWithNdebug) {
  static float a[64 * 64], x[64];
  for (int i = 0; i < 64; ++i) x[i] = 1.0f;
  EXPECT_DEATH((void)allocating_product(a, x, 64), "");
}

TEST(EigenNoMalloc, FixedSizeMathRuns) {
  float a[16], x[4] = {1, 1, 1, 1};
  for (int i = 0; i < 16; ++i) a[i] = static_cast<float>(i);
  EXPECT_FLOAT_EQ(fixed_size_product(a, x), 120.0f);
}

}  // namespace
