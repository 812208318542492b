// The walls of a 2-D world as axis-aligned boxes in metres, and the one clearance query the
// simulator, the evaluator and the pictures share. The OGBench mazes (maze_layout.h: one 4 m
// box per wall cell) and occupancy-grid maps (occupancy_map.h: merged boxes of the blocked
// cells) both become a WallMap; MazeWorld (maze_world.h) builds its Box2D bodies from it.
//
// Everything is immutable after construction. distance_to_walls_m is exact and uses a bucket
// grid over the bounds: it looks at the boxes in growing rings of buckets around the point and
// stops once no unseen box can be nearer, so its cost is about the number of boxes near the
// point, not the number of boxes. Host only (allocates at construction). Thread-safe to read.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <vector>

#include "xd/sim/vec2.h"

namespace xd::sim {

// A box: centre and half extents along x and y (metres, > 0).
struct WallRect {
  Vec2 center;
  float half_x_m = 0.0f;
  float half_y_m = 0.0f;
};

class WallMap {
 public:
  WallMap() = default;
  // walls: the boxes (non-positive or non-finite ones are dropped); [min_corner, max_corner):
  // the area a point may be in, everything outside counts as wall; spawn: where a new agent
  // is put before it is placed (a point with clearance, chosen by the map's builder).
  // bucket_m: the bucket size of the acceleration grid (0: chosen from the bounds).
  WallMap(std::vector<WallRect> walls, Vec2 min_corner, Vec2 max_corner, Vec2 spawn, float bucket_m = 0.0f);

  const std::vector<WallRect>& walls() const { return walls_; }
  Vec2 min_corner() const { return min_; }
  Vec2 max_corner() const { return max_; }
  Vec2 spawn() const { return spawn_; }
  bool inside_bounds(Vec2 xy) const {
    return xy.x >= min_.x && xy.y >= min_.y && xy.x < max_.x && xy.y < max_.y;
  }

  // Euclidean distance from xy to the nearest box surface: 0 inside a box, outside the bounds
  // or for a non-finite xy. A disk of radius r at xy is in free space iff this is >= r.
  float distance_to_walls_m(Vec2 xy) const;

 private:
  float box_distance_sq(const WallRect& w, Vec2 xy) const;
  int bucket_x(float x) const;
  int bucket_y(float y) const;

  std::vector<WallRect> walls_;
  Vec2 min_, max_, spawn_;
  float bucket_m_ = 1.0f;
  int buckets_x_ = 0, buckets_y_ = 0;
  std::vector<uint32_t> bucket_start_;  // CSR: boxes of bucket b are bucket_items_[start[b] .. start[b+1])
  std::vector<uint32_t> bucket_items_;
};

}  // namespace xd::sim
