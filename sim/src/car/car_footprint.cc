#include "xd/sim/car_footprint.h"

#include <cmath>

namespace xd::sim {
namespace {

// Separating-axis test of two convex quadrilaterals (corners in order): they overlap unless
// the projections onto one edge normal of either are disjoint. Touching counts as overlap.
bool quads_overlap(const double a[4][2], const double b[4][2]) {
  const double(*polys[2])[2] = {a, b};
  for (const auto* poly : polys) {
    for (int e = 0; e < 4; ++e) {
      const double nx = -(poly[(e + 1) % 4][1] - poly[e][1]);
      const double ny = poly[(e + 1) % 4][0] - poly[e][0];
      double amin = INFINITY, amax = -INFINITY, bmin = INFINITY, bmax = -INFINITY;
      for (int k = 0; k < 4; ++k) {
        const double pa = a[k][0] * nx + a[k][1] * ny, pb = b[k][0] * nx + b[k][1] * ny;
        amin = std::fmin(amin, pa);
        amax = std::fmax(amax, pa);
        bmin = std::fmin(bmin, pb);
        bmax = std::fmax(bmax, pb);
      }
      if (amax < bmin || bmax < amin) return false;
    }
  }
  return true;
}

}  // namespace

void car_corners(const planners::CarModel& model, const CarPose& pose, double margin_m, double out_xy[4][2]) {
  const double rear = -model.rear_overhang_m - margin_m;
  const double front = model.length_m - model.rear_overhang_m + margin_m;
  const double half = 0.5 * model.width_m + margin_m;
  const double local[4][2] = {{rear, -half}, {front, -half}, {front, half}, {rear, half}};
  const double c = std::cos(pose.heading_rad), s = std::sin(pose.heading_rad);
  for (int k = 0; k < 4; ++k) {
    out_xy[k][0] = pose.x_m + c * local[k][0] - s * local[k][1];
    out_xy[k][1] = pose.y_m + s * local[k][0] + c * local[k][1];
  }
}

bool car_hits_walls(const MazeLayout& layout, const planners::CarModel& model, const CarPose& pose,
                    double margin_m) {
  double body[4][2];
  car_corners(model, pose, margin_m, body);
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const auto& p : body) {
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return true;
    xmin = std::fmin(xmin, p[0]);
    xmax = std::fmax(xmax, p[0]);
    ymin = std::fmin(ymin, p[1]);
    ymax = std::fmax(ymax, p[1]);
  }
  // A body this large is outside every maze anyway; the bound keeps the loop short.
  if (xmax - xmin > 4 * kCellSize_m || ymax - ymin > 4 * kCellSize_m) return true;
  const Cell lo = MazeLayout::cell_of(Vec2{static_cast<float>(xmin), static_cast<float>(ymin)});
  const Cell hi = MazeLayout::cell_of(Vec2{static_cast<float>(xmax), static_cast<float>(ymax)});
  for (int i = lo.i; i <= hi.i; ++i) {
    for (int j = lo.j; j <= hi.j; ++j) {
      if (layout.is_free(Cell{i, j})) continue;
      const Vec2 c = MazeLayout::cell_center(Cell{i, j});
      const double h = 0.5 * kCellSize_m;
      const double box[4][2] = {
          {c.x - h, c.y - h}, {c.x + h, c.y - h}, {c.x + h, c.y + h}, {c.x - h, c.y + h}};
      if (quads_overlap(body, box)) return true;
    }
  }
  return false;
}

bool cars_overlap(const planners::CarModel& model, const CarPose& a, const CarPose& b, double margin_m) {
  double pa[4][2], pb[4][2];
  car_corners(model, a, margin_m, pa);
  car_corners(model, b, margin_m, pb);
  return quads_overlap(pa, pb);
}

}  // namespace xd::sim
