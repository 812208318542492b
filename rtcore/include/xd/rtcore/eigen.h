// The one way rtcore/ and planners/ include Eigen: in no-malloc mode with a check that traps
// in release builds too. Eigen's own EIGEN_NO_MALLOC check is an assert, which NDEBUG silently
// removes; here eigen_assert routes to xd::panic, which is always on.
//
// Include this in .cc files only, never from a public header, and before any other Eigen
// header, so that host code that uses Eigen with the heap is not affected.
#pragma once

#if defined(EIGEN_WORLD_VERSION)
#error "xd/rtcore/eigen.h must be included before any other Eigen header"
#endif

#include "xd/rtcore/check.h"

#define EIGEN_NO_MALLOC 1
#define EIGEN_MPL2_ONLY 1
#define eigen_assert(x) ((x) ? static_cast<void>(0) : ::xd::panic(__FILE__, __LINE__, "eigen: " #x))

#include <Eigen/Core>
