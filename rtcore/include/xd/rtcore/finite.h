// The one finite check of the real-time libraries (rtcore/, planners/, hal/): no libm, so the
// same on every target, and exact under -ffast-math's absence (the build never enables it).
// x - x is NaN exactly for NaN and +-inf, and x == x is false exactly for NaN. Cost: O(1).
#pragma once

namespace xd {

inline bool is_nan(float x) { return !(x == x); }
inline bool is_nan(double x) { return !(x == x); }
// False for NaN and +-inf.
inline bool is_finite(float x) { return x == x && x - x == 0.0f; }
inline bool is_finite(double x) { return x == x && x - x == 0.0; }

}  // namespace xd
