#include "path_metrics.h"

#include <cmath>
#include <cstddef>

namespace xd::eval {

double mean_squared_jerk(const std::vector<sim::Vec2>& path, double dt_s) {
  if (path.size() < 4 || !(dt_s > 0.0)) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i + 2 < path.size(); ++i) {
    const double jx = path[i + 2].x - 3.0 * path[i + 1].x + 3.0 * path[i].x - path[i - 1].x;
    const double jy = path[i + 2].y - 3.0 * path[i + 1].y + 3.0 * path[i].y - path[i - 1].y;
    sum += jx * jx + jy * jy;
  }
  const double dt3 = dt_s * dt_s * dt_s;
  return sum / static_cast<double>(path.size() - 3) / (dt3 * dt3);
}

double menger_curvature_per_m(sim::Vec2 a, sim::Vec2 b, sim::Vec2 c) {
  const double abx = b.x - a.x, aby = b.y - a.y, acx = c.x - a.x, acy = c.y - a.y, bcx = c.x - b.x,
               bcy = c.y - b.y;
  const double sides = std::hypot(abx, aby) * std::hypot(acx, acy) * std::hypot(bcx, bcy);
  if (!(sides > 0.0)) return 0.0;
  return 2.0 * std::fabs(abx * acy - aby * acx) / sides;  // 4 x area = 2 x |cross|
}

KnotCurvature sharp_knots(const float* states, uint32_t steps, uint32_t dim, double max_curvature_per_m,
                          double min_spacing_m) {
  KnotCurvature out;
  if (states == nullptr || dim < 2) return out;
  for (uint32_t i = 1; i + 1 < steps; ++i) {
    const float* p = states + size_t{i - 1} * dim;
    const float* q = states + size_t{i} * dim;
    const float* r = states + size_t{i + 1} * dim;
    const sim::Vec2 a{p[0], p[1]}, b{q[0], q[1]}, c{r[0], r[1]};
    if (std::hypot(b.x - a.x, b.y - a.y) < min_spacing_m || std::hypot(c.x - b.x, c.y - b.y) < min_spacing_m)
      continue;
    if ((b.x - a.x) * (c.x - b.x) + (b.y - a.y) * (c.y - b.y) < 0.0) {
      ++out.cusps;
      continue;
    }
    ++out.knots;
    if (menger_curvature_per_m(a, b, c) > max_curvature_per_m) ++out.sharp;
  }
  return out;
}

}  // namespace xd::eval
