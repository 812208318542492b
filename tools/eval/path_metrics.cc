#include "path_metrics.h"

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

}  // namespace xd::eval
