#include "optimal_steps.h"

#include <cmath>

namespace xd::eval {

OptimalSteps::OptimalSteps(const sim::WallMap& layout, float clearance_m, float step_m)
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

int OptimalSteps::nearest_free_node(sim::Vec2 xy) const {
  // The nearest free node within one pitch (a point right at the clearance limit may round
  // onto a node just inside it).
  int best_node = -1;
  float best = INFINITY;
  const int s0 = node_of(xy);
  if (s0 < 0) return -1;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = s0 % width_ + dx, y = s0 / width_ + dy;
      if (!free(x, y)) continue;
      const sim::Vec2 p = position(y * width_ + x);
      const float d = std::hypot(p.x - xy.x, p.y - xy.y);
      if (d < best) best = d, best_node = y * width_ + x;
    }
  }
  return best_node;
}

bool OptimalSteps::move_ok(int x, int y, int dx, int dy) const {
  if ((dx == 0 && dy == 0) || !free(x + dx, y + dy)) return false;
  // Every move needs its midpoint clear: no corner cutting on diagonals.
  const int half_w = 2 * width_ - 1;
  return free_half_[static_cast<size_t>(2 * y + dy) * half_w + (2 * x + dx)] != 0;
}

void OptimalSteps::seed_goal(sim::Vec2 goal, float success_radius_m, std::vector<int32_t>* dist,
                             std::vector<int>* queue) const {
  dist->assign(free_.size(), -1);
  queue->clear();
  const int reach = static_cast<int>(std::ceil(success_radius_m / step_m_));
  const int g0 = node_of(goal);
  if (g0 < 0) return;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      const int x = g0 % width_ + dx, y = g0 / width_ + dy;
      if (!free(x, y)) continue;
      const sim::Vec2 p = position(y * width_ + x);
      if (std::hypot(p.x - goal.x, p.y - goal.y) > success_radius_m) continue;
      (*dist)[static_cast<size_t>(y) * width_ + x] = 0;
      queue->push_back(y * width_ + x);
    }
  }
}

int OptimalSteps::steps(sim::Vec2 start, sim::Vec2 goal, float success_radius_m) const {
  const int start_node = nearest_free_node(start);
  if (start_node < 0) return -1;
  std::vector<int32_t> dist;
  std::vector<int> queue;
  seed_goal(goal, success_radius_m, &dist, &queue);
  // Breadth first from the goal region until the start's node is labelled.
  for (size_t head = 0; head < queue.size(); ++head) {
    const int n = queue[head];
    if (n == start_node) return dist[static_cast<size_t>(n)];
    const int x = n % width_, y = n / width_;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!move_ok(x, y, dx, dy)) continue;
        const size_t m = static_cast<size_t>(y + dy) * width_ + (x + dx);
        if (dist[m] >= 0) continue;
        dist[m] = dist[static_cast<size_t>(n)] + 1;
        queue.push_back(static_cast<int>(m));
      }
    }
  }
  return -1;
}

std::vector<int32_t> OptimalSteps::goal_field(sim::Vec2 goal, float success_radius_m) const {
  std::vector<int32_t> dist;
  std::vector<int> queue;
  seed_goal(goal, success_radius_m, &dist, &queue);
  if (queue.empty()) return {};
  for (size_t head = 0; head < queue.size(); ++head) {
    const int n = queue[head];
    const int x = n % width_, y = n / width_;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!move_ok(x, y, dx, dy)) continue;
        const size_t m = static_cast<size_t>(y + dy) * width_ + (x + dx);
        if (dist[m] >= 0) continue;
        dist[m] = dist[static_cast<size_t>(n)] + 1;
        queue.push_back(static_cast<int>(m));
      }
    }
  }
  return dist;
}

sim::Vec2 OptimalSteps::descent_step(const std::vector<int32_t>& field, sim::Vec2 xy) const {
  if (field.size() != free_.size()) return {0.0f, 0.0f};
  const int n = nearest_free_node(xy);
  if (n < 0 || field[static_cast<size_t>(n)] < 0) return {0.0f, 0.0f};
  if (field[static_cast<size_t>(n)] == 0) {  // a goal-region node: go onto it (the point may be just outside)
    const sim::Vec2 p = position(n);
    return {p.x - xy.x, p.y - xy.y};
  }
  const int x = n % width_, y = n / width_;
  int best = -1;
  int32_t best_value = field[static_cast<size_t>(n)];
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (!move_ok(x, y, dx, dy)) continue;
      const int m = (y + dy) * width_ + (x + dx);
      const int32_t v = field[static_cast<size_t>(m)];
      if (v >= 0 && v < best_value) best_value = v, best = m;
    }
  }
  if (best < 0) return {0.0f, 0.0f};
  const sim::Vec2 p = position(best);
  return {p.x - xy.x, p.y - xy.y};
}

}  // namespace xd::eval
