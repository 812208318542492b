// Point-to-oriented-box distances for the plans' clearance check.
#include "xd/planners/part_clearance.h"

#include <math.h>

#include "xd/planners/inspection_mission.h"

namespace xd::planners {

float box_distance_m(const float* box, const float* p) {
  const float d[3] = {p[0] - box[0], p[1] - box[1], p[2] - box[2]};
  float outside_sq = 0.0f;
  for (int a = 0; a < 3; ++a) {
    const float* axis = box + 3 + 3 * a;
    const float along = d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2];
    const float excess = fabsf(along) - box[12 + a];
    if (excess > 0.0f) outside_sq += excess * excess;
  }
  return sqrtf(outside_sq);
}

ClearanceCheck check_part_clearance(const float* knots, uint32_t count, size_t stride,
                                    Span<const float> part_boxes, float clearance_m) {
  ClearanceCheck out;
  out.first_violation = count;
  out.min_distance_m = INFINITY;
  const size_t parts = part_boxes.size() / kMissionPartFloats;
  if (knots == nullptr) return out;
  for (uint32_t i = 0; i < count; ++i) {
    const float* p = knots + static_cast<size_t>(i) * stride;
    for (size_t k = 0; k < parts; ++k) {
      const float d = box_distance_m(part_boxes.data() + k * kMissionPartFloats, p);
      if (d < out.min_distance_m) out.min_distance_m = d;
      // NaN knots fail too: the comparison is written so that they do.
      if (!(d >= clearance_m)) {
        out.first_violation = i;
        out.ok = false;
        return out;
      }
    }
  }
  return out;
}

}  // namespace xd::planners
