#include "optimal_steps.h"

#include <cmath>
#include <deque>

namespace xd::eval {

OptimalSteps::OptimalSteps(const sim::MazeLayout& layout, float clearance_m, float step_m)
    : origin_(layout.min_corner()), step_m_(step_m) {
  const sim::Vec2 hi = layout.max_corner();
  width_ = static_cast<int>(std::floor((hi.x - origin_.x) / step_m)) + 1;
  height_ = static_cast<int>(std::floor((hi.y - origin_.y) / step_m)) + 1;
  free_.assign(static_cast<size_t>(width_) * height_, 0);
  const int half_w = 2 * width_ - 1, half_h = 2 * height_ - 1;
  free_half_.assign(static_cast<size_t>(half_w) * half_h, 0);
  for (int y = 0; y < half_h; ++y) {
    for (int x = 0; x < half_w; ++x) {
      const sim::Vec2 p{origin_.x + 0.5f * step_m * x, origin_.y + 0.5f * step_m * y};
      const bool ok = layout.distance_to_walls_m(p) >= clearance_m;
      free_half_[static_cast<size_t>(y) * half_w + x] = ok ? 1 : 0;
      if (x % 2 == 0 && y % 2 == 0) free_[static_cast<size_t>(y / 2) * width_ + x / 2] = ok ? 1 : 0;
    }
  }
}

bool OptimalSteps::free(int x, int y) const {
  return x >= 0 && y >= 0 && x < width_ && y < height_ && free_[static_cast<size_t>(y) * width_ + x] != 0;
}

int OptimalSteps::node_of(sim::Vec2 xy) const {
  const int x = static_cast<int>(std::lround((xy.x - origin_.x) / step_m_));
  const int y = static_cast<int>(std::lround((xy.y - origin_.y) / step_m_));
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
  return y * width_ + x;
}

sim::Vec2 OptimalSteps::position(int node) const {
  return {origin_.x + step_m_ * static_cast<float>(node % width_), origin_.y + step_m_ * static_cast<float>(node / width_)};
}

int OptimalSteps::steps(sim::Vec2 start, sim::Vec2 goal, float success_radius_m) const {
  // The start's node: the nearest free one within one pitch (a start right at the clearance
  // limit may round onto a node just inside it).
  int start_node = -1;
  float best = INFINITY;
  const int s0 = node_of(start);
  if (s0 < 0) return -1;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = s0 % width_ + dx, y = s0 / width_ + dy;
      if (!free(x, y)) continue;
      const sim::Vec2 p = position(y * width_ + x);
      const float d = std::hypot(p.x - start.x, p.y - start.y);
      if (d < best) best = d, start_node = y * width_ + x;
    }
  }
  if (start_node < 0) return -1;
  std::vector<int32_t> dist(free_.size(), -1);
  std::deque<int> queue;
  const int reach = static_cast<int>(std::ceil(success_radius_m / step_m_));
  const int g0 = node_of(goal);
  if (g0 < 0) return -1;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      const int x = g0 % width_ + dx, y = g0 / width_ + dy;
      if (!free(x, y)) continue;
      const sim::Vec2 p = position(y * width_ + x);
      if (std::hypot(p.x - goal.x, p.y - goal.y) > success_radius_m) continue;
      dist[static_cast<size_t>(y) * width_ + x] = 0;
      queue.push_back(y * width_ + x);
    }
  }
  const int half_w = 2 * width_ - 1;
  while (!queue.empty()) {
    const int n = queue.front();
    queue.pop_front();
    if (n == start_node) return dist[static_cast<size_t>(n)];
    const int x = n % width_, y = n / width_;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || !free(x + dx, y + dy)) continue;
        // Every move needs its midpoint clear: no corner cutting on diagonals.
        if (free_half_[static_cast<size_t>(2 * y + dy) * half_w + (2 * x + dx)] == 0) continue;
        const size_t m = static_cast<size_t>(y + dy) * width_ + (x + dx);
        if (dist[m] >= 0) continue;
        dist[m] = dist[static_cast<size_t>(n)] + 1;
        queue.push_back(static_cast<int>(m));
      }
    }
  }
  return -1;
}

}  // namespace xd::eval
