// Private to planners/: small numeric helpers shared by the planner modules.
#pragma once
#include <stdint.h>

#include "xd/rtcore/det_math.h"
#include "xd/rtcore/finite.h"

namespace xd::planners::detail {

// The planner modules' name for rtcore's one finite check (xd/rtcore/finite.h).
using xd::is_finite;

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
