// PartClearance: the onboard check that a plan keeps its distance from the inspected structure.
//
// The mission file carries the structure's convex parts as oriented boxes (inspection_mission.h,
// 15 floats each: centre, three orthonormal axes, half extents) and the clearance the drone's
// centre must keep from every part (its radius plus a margin). A denoised window is checked
// knot by knot before it is flown; a window that comes too close is not flown (the caller falls
// back to the tour's own interpolation, whose edges the host checked).
//
// Cost: O(knots x parts) point-to-box distances (a few dozen multiply-adds each; 104 knots x 33
// parts is ~3,400 of them). No heap, no exceptions, no state.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/span.h"

namespace xd::planners {

// Distance from point p (xyz) to the oriented box (15 floats), 0 inside it.
float box_distance_m(const float* box, const float* p);

struct ClearanceCheck {
  uint32_t first_violation = 0;  // index of the first knot closer than the clearance; = count if none
  float min_distance_m = 0.0f;   // smallest knot-to-part distance seen (up to the first violation)
  bool ok = true;
};

// Knot i's position is knots[i * stride .. i * stride + 2]. part_boxes holds part_count x 15
// floats. Stops at the first knot closer than clearance_m to any part. No parts or no knots: ok.
ClearanceCheck check_part_clearance(const float* knots, uint32_t count, size_t stride,
                                    Span<const float> part_boxes, float clearance_m);

}  // namespace xd::planners
