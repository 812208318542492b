#include "xd/sim/occupancy_map.h"

#include <cmath>
#include <cstdio>
#include <utility>

namespace xd::sim {
namespace {

constexpr float kFrame_m = 1.0f;  // thickness of the closing frame outside the map

Status reject(std::string* error, const std::string& why) {
  if (error != nullptr) *error = why;
  return Status::kInvalidArgument;
}

std::string number(double v) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

}  // namespace

MapCell OccupancyMap::at(int col, int row) const {
  if (col < 0 || row < 0 || col >= width || row >= height) return MapCell::kOccupied;
  return cells[static_cast<size_t>(row) * width + col];
}

Vec2 OccupancyMap::cell_center(int col, int row) const {
  return {static_cast<float>(origin_m.x + (col + 0.5) * resolution_m),
          static_cast<float>(origin_m.y + (row + 0.5) * resolution_m)};
}

Vec2 OccupancyMap::max_corner() const {
  return {static_cast<float>(origin_m.x + width * resolution_m),
          static_cast<float>(origin_m.y + height * resolution_m)};
}

std::string threshold_error(const OccupancyThresholds& t) {
  if (!std::isfinite(t.free) || !std::isfinite(t.occupied) || !(t.free >= 0.0) || !(t.occupied <= 1.0) ||
      !(t.free < t.occupied)) {
    return "thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1 (free_thresh " + number(t.free) +
           ", occupied_thresh " + number(t.occupied) + ")";
  }
  return "";
}

std::string map_geometry_error(int64_t width, int64_t height, double resolution_m, double origin_x_m,
                               double origin_y_m) {
  if (!std::isfinite(resolution_m) || !(resolution_m > 0.0)) {
    return "resolution must be a finite number > 0 metres per cell (got " + number(resolution_m) + ")";
  }
  if (!std::isfinite(origin_x_m) || !std::isfinite(origin_y_m)) return "origin must be finite";
  if (width <= 0 || height <= 0) return "the map has no cells";
  if (width > kMaxMapCells || height > kMaxMapCells || width * height > kMaxMapCells) {
    return std::to_string(width) + " x " + std::to_string(height) + " cells: over the limit of " +
           std::to_string(kMaxMapCells) + " cells (2048 x 2048)";
  }
  const double nodes_x = std::floor(width * resolution_m / kMapLatticePitch_m) + 1;
  const double nodes_y = std::floor(height * resolution_m / kMapLatticePitch_m) + 1;
  if (!(nodes_x * nodes_y <= static_cast<double>(kMaxMapLatticeNodes))) {
    return number(width * resolution_m) + " m x " + number(height * resolution_m) +
           " m: too large for the evaluator's 0.2 m optimum lattice (" + number(nodes_x * nodes_y) +
           " nodes, limit " + std::to_string(kMaxMapLatticeNodes) + ")";
  }
  if (std::fabs(origin_x_m) > 1e6 || std::fabs(origin_y_m) > 1e6) {
    return "origin is more than 1000 km from 0: float metres would lose centimetres";
  }
  return "";
}

Status classify_image(const GrayImage& image, const OccupancyThresholds& thresholds, OccupancyMap* out,
                      std::string* error) {
  if (out == nullptr) return Status::kInvalidArgument;
  const std::string bad = threshold_error(thresholds);
  if (!bad.empty()) return reject(error, bad);
  if (image.width <= 0 || image.height <= 0 ||
      static_cast<int64_t>(image.width) * image.height > kMaxMapCells ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height) {
    return reject(error, "image of " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                             " pixels is empty, over the limit or inconsistent");
  }
  out->width = image.width;
  out->height = image.height;
  out->cells.assign(image.pixels.size(), MapCell::kUnknown);
  for (int r = 0; r < image.height; ++r) {
    const uint8_t* src = &image.pixels[static_cast<size_t>(r) * image.width];
    MapCell* dst = &out->cells[static_cast<size_t>(image.height - 1 - r) * image.width];  // row 0 = bottom
    for (int c = 0; c < image.width; ++c) {
      const int v = thresholds.negate ? 255 - src[c] : src[c];
      const double p = (255 - v) / 255.0;
      dst[c] = p > thresholds.occupied ? MapCell::kOccupied
                                       : (p < thresholds.free ? MapCell::kFree : MapCell::kUnknown);
    }
  }
  return Status::kOk;
}

std::vector<WallRect> merge_blocked_cells(const OccupancyMap& map) {
  std::vector<WallRect> boxes;
  if (map.width <= 0 || map.height <= 0 || map.cells.size() != static_cast<size_t>(map.width) * map.height) {
    return boxes;
  }
  std::vector<uint8_t> covered(map.cells.size(), 0);
  auto open = [&](int c, int r) {
    return map.cells[static_cast<size_t>(r) * map.width + c] != MapCell::kFree &&
           covered[static_cast<size_t>(r) * map.width + c] == 0;
  };
  const double res = map.resolution_m;
  for (int r = 0; r < map.height; ++r) {
    for (int c = 0; c < map.width; ++c) {
      if (!open(c, r)) continue;
      int w = 1;
      while (c + w < map.width && open(c + w, r)) ++w;
      int h = 1;
      for (; r + h < map.height; ++h) {
        bool full = true;
        for (int k = 0; k < w && full; ++k) full = open(c + k, r + h);
        if (!full) break;
      }
      for (int dr = 0; dr < h; ++dr) {
        for (int k = 0; k < w; ++k) covered[static_cast<size_t>(r + dr) * map.width + c + k] = 1;
      }
      WallRect box;
      box.center = {static_cast<float>(map.origin_m.x + (c + 0.5 * w) * res),
                    static_cast<float>(map.origin_m.y + (r + 0.5 * h) * res)};
      box.half_x_m = static_cast<float>(0.5 * w * res);
      box.half_y_m = static_cast<float>(0.5 * h * res);
      boxes.push_back(box);
    }
  }
  return boxes;
}

Status build_wall_map(const OccupancyMap& map, float clearance_m, WallMap* out, std::string* error) {
  if (out == nullptr) return Status::kInvalidArgument;
  const std::string bad =
      map_geometry_error(map.width, map.height, map.resolution_m, map.origin_m.x, map.origin_m.y);
  if (!bad.empty()) return reject(error, bad);
  if (map.cells.size() != static_cast<size_t>(map.width) * map.height)
    return reject(error, "cells do not match the size");
  std::vector<WallRect> boxes = merge_blocked_cells(map);
  const Vec2 lo = map.origin_m, hi = map.max_corner();
  const float w = hi.x - lo.x, h = hi.y - lo.y;
  // The frame: left and right full height (corners included), bottom and top between them.
  boxes.push_back({{lo.x - kFrame_m / 2, lo.y + h / 2}, kFrame_m / 2, h / 2 + kFrame_m});
  boxes.push_back({{hi.x + kFrame_m / 2, lo.y + h / 2}, kFrame_m / 2, h / 2 + kFrame_m});
  boxes.push_back({{lo.x + w / 2, lo.y - kFrame_m / 2}, w / 2, kFrame_m / 2});
  boxes.push_back({{lo.x + w / 2, hi.y + kFrame_m / 2}, w / 2, kFrame_m / 2});
  const WallMap probe(boxes, lo, hi, lo);
  for (int r = 0; r < map.height; ++r) {
    for (int c = 0; c < map.width; ++c) {
      if (map.blocked(c, r)) continue;
      const Vec2 p = map.cell_center(c, r);
      if (probe.distance_to_walls_m(p) >= clearance_m) {
        *out = WallMap(std::move(boxes), lo, hi, p);
        return Status::kOk;
      }
    }
  }
  return reject(error, "no free space: no free cell where the point's " + number(clearance_m) +
                           " m disk fits (are free and occupied swapped? see negate)");
}

}  // namespace xd::sim
