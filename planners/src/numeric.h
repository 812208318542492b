// Private to planners/: small numeric helpers shared by the planner modules.
#pragma once
#include <stdint.h>

#include "xd/rtcore/det_math.h"

namespace xd::planners::detail {

// False for NaN and +-inf (no libm: x - x is NaN exactly for those).
inline bool is_finite(float x) { return x == x && x - x == 0.0f; }

// ||a - b|| over dim floats, accumulated in double; deterministic (det_sqrt).
inline float euclidean_distance(const float* a, const float* b, uint32_t dim) {
  double sum = 0.0;
  for (uint32_t i = 0; i < dim; ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    sum += d * d;
  }
  return static_cast<float>(det_sqrt(sum));
}

}  // namespace xd::planners::detail
