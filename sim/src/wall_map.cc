#include "xd/sim/wall_map.h"

#include <algorithm>
#include <cmath>

namespace xd::sim {
namespace {

constexpr int kBucketsPerSide = 128;  // the finer side of the grid; the other has fewer

bool usable(const WallRect& w) {
  return std::isfinite(w.center.x) && std::isfinite(w.center.y) && std::isfinite(w.half_x_m) &&
         std::isfinite(w.half_y_m) && w.half_x_m > 0.0f && w.half_y_m > 0.0f;
}

}  // namespace

WallMap::WallMap(std::vector<WallRect> walls, Vec2 min_corner, Vec2 max_corner, Vec2 spawn, float bucket_m)
    : min_(min_corner), max_(max_corner), spawn_(spawn) {
  for (const WallRect& w : walls) {
    if (usable(w)) walls_.push_back(w);
  }
  const float extent = std::max(max_.x - min_.x, max_.y - min_.y);
  bucket_m_ = bucket_m > 0.0f ? bucket_m : std::max(extent / kBucketsPerSide, 0.05f);
  if (!(extent > 0.0f) || !std::isfinite(extent)) {
    buckets_x_ = buckets_y_ = 0;
    return;
  }
  buckets_x_ = std::max(1, static_cast<int>(std::ceil((max_.x - min_.x) / bucket_m_)));
  buckets_y_ = std::max(1, static_cast<int>(std::ceil((max_.y - min_.y) / bucket_m_)));
  // Two passes (count, then fill) into one flat array: boxes per bucket in the boxes' order.
  const size_t n = static_cast<size_t>(buckets_x_) * buckets_y_;
  bucket_start_.assign(n + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill(bucket_start_.begin(), bucket_start_.end() - 1);
    for (size_t k = 0; k < walls_.size(); ++k) {
      const WallRect& w = walls_[k];
      const int x0 = bucket_x(w.center.x - w.half_x_m), x1 = bucket_x(w.center.x + w.half_x_m);
      const int y0 = bucket_y(w.center.y - w.half_y_m), y1 = bucket_y(w.center.y + w.half_y_m);
      for (int by = y0; by <= y1; ++by) {
        for (int bx = x0; bx <= x1; ++bx) {
          const size_t b = static_cast<size_t>(by) * buckets_x_ + bx;
          if (pass == 0) {
            ++bucket_start_[b + 1];
          } else {
            bucket_items_[fill[b]++] = static_cast<uint32_t>(k);
          }
        }
      }
    }
    if (pass == 0) {
      for (size_t b = 0; b < n; ++b) bucket_start_[b + 1] += bucket_start_[b];
      bucket_items_.assign(bucket_start_[n], 0);
    }
  }
}

// Boxes outside the bounds are clamped into the edge buckets: a point's nearest box is then
// still in a bucket no farther than the box itself, which is what the ring search needs.
int WallMap::bucket_x(float x) const {
  const float b = std::floor((x - min_.x) / bucket_m_);
  return b < 0.0f ? 0 : (b >= static_cast<float>(buckets_x_) ? buckets_x_ - 1 : static_cast<int>(b));
}

int WallMap::bucket_y(float y) const {
  const float b = std::floor((y - min_.y) / bucket_m_);
  return b < 0.0f ? 0 : (b >= static_cast<float>(buckets_y_) ? buckets_y_ - 1 : static_cast<int>(b));
}

float WallMap::box_distance_sq(const WallRect& w, Vec2 xy) const {
  const float dx = std::fmax(std::fabs(xy.x - w.center.x) - w.half_x_m, 0.0f);
  const float dy = std::fmax(std::fabs(xy.y - w.center.y) - w.half_y_m, 0.0f);
  return dx * dx + dy * dy;
}

float WallMap::distance_to_walls_m(Vec2 xy) const {
  if (!std::isfinite(xy.x) || !std::isfinite(xy.y) || !inside_bounds(xy) || buckets_x_ == 0) return 0.0f;
  const int cx = bucket_x(xy.x), cy = bucket_y(xy.y);
  const int max_ring = std::max(buckets_x_, buckets_y_);
  float best_sq = INFINITY;
  // Ring r holds the buckets at Chebyshev distance r from the point's bucket. Every box not
  // registered in rings 0..r is at least r buckets away, so the search may stop there.
  for (int r = 0; r <= max_ring; ++r) {
    const int y0 = std::max(cy - r, 0), y1 = std::min(cy + r, buckets_y_ - 1);
    const int x0 = std::max(cx - r, 0), x1 = std::min(cx + r, buckets_x_ - 1);
    for (int by = y0; by <= y1; ++by) {
      const bool edge_row = by == cy - r || by == cy + r;
      for (int bx = x0; bx <= x1; ++bx) {
        if (!edge_row && bx != cx - r && bx != cx + r) continue;  // inner buckets: done in earlier rings
        const size_t b = static_cast<size_t>(by) * buckets_x_ + bx;
        for (uint32_t i = bucket_start_[b]; i < bucket_start_[b + 1]; ++i) {
          best_sq = std::min(best_sq, box_distance_sq(walls_[bucket_items_[i]], xy));
        }
      }
    }
    const float reach = static_cast<float>(r) * bucket_m_;  // every unseen box is at least this far
    if (best_sq <= reach * reach) break;
  }
  return std::isfinite(best_sq) ? std::sqrt(best_sq) : INFINITY;
}

}  // namespace xd::sim
