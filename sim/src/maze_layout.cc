#include "xd/sim/maze_layout.h"

#include <cmath>
#include <cstring>
#include <deque>
#include <utility>

namespace xd::sim {
namespace {

// Copied cell for cell from ogbench/locomaze/maze.py (MazeEnv.__init__).
constexpr uint8_t kMedium[8 * 8] = {
    1, 1, 1, 1, 1, 1, 1, 1,  //
    1, 0, 0, 1, 1, 0, 0, 1,  //
    1, 0, 0, 1, 0, 0, 0, 1,  //
    1, 1, 0, 0, 0, 1, 1, 1,  //
    1, 0, 0, 1, 0, 0, 0, 1,  //
    1, 0, 1, 0, 0, 1, 0, 1,  //
    1, 0, 0, 0, 1, 0, 0, 1,  //
    1, 1, 1, 1, 1, 1, 1, 1,  //
};
constexpr uint8_t kLarge[9 * 12] = {
    1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,  //
    1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1,  //
    1, 0, 1, 1, 0, 1, 0, 1, 0, 1, 0, 1,  //
    1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1,  //
    1, 0, 1, 1, 1, 1, 0, 1, 1, 1, 0, 1,  //
    1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 0, 1,  //
    1, 1, 0, 1, 0, 1, 0, 1, 0, 1, 1, 1,  //
    1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,  //
    1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,  //
};
constexpr uint8_t kGiant[12 * 16] = {
    1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,  //
    1, 0, 1, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1,  //
    1, 0, 1, 0, 1, 1, 0, 1, 0, 1, 0, 0, 1, 1, 0, 1,  //
    1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,  //
    1, 0, 1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 0, 1, 0, 1,  //
    1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1,  //
    1, 1, 1, 0, 1, 0, 1, 0, 0, 1, 0, 1, 0, 1, 1, 1,  //
    1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,  //
    1, 0, 1, 0, 1, 0, 1, 1, 1, 1, 1, 1, 0, 1, 0, 1,  //
    1, 0, 1, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1,  //
    1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1,  //
    1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1,  //
};

constexpr int kNeighbourDi[4] = {-1, 0, 1, 0};
constexpr int kNeighbourDj[4] = {0, -1, 0, 1};

}  // namespace

bool parse_maze_kind(const char* name, MazeKind* out) {
  if (name == nullptr) return false;
  if (std::strcmp(name, "medium") == 0) {
    *out = MazeKind::kMedium;
  } else if (std::strcmp(name, "large") == 0) {
    *out = MazeKind::kLarge;
  } else if (std::strcmp(name, "giant") == 0) {
    *out = MazeKind::kGiant;
  } else {
    return false;
  }
  return true;
}

const char* maze_kind_name(MazeKind kind) {
  switch (kind) {
    case MazeKind::kMedium: return "medium";
    case MazeKind::kLarge: return "large";
    case MazeKind::kGiant: return "giant";
  }
  return "unknown";
}

const MazeLayout& MazeLayout::get(MazeKind kind) {
  static const MazeLayout medium(MazeKind::kMedium, 8, 8, kMedium);
  static const MazeLayout large(MazeKind::kLarge, 9, 12, kLarge);
  static const MazeLayout giant(MazeKind::kGiant, 12, 16, kGiant);
  switch (kind) {
    case MazeKind::kMedium: return medium;
    case MazeKind::kLarge: return large;
    case MazeKind::kGiant: break;
  }
  return giant;
}

MazeLayout::MazeLayout(MazeKind kind, int rows, int cols, const uint8_t* grid)
    : kind_(kind), rows_(rows), cols_(cols), grid_(grid, grid + rows * cols) {
  for (int i = 0; i < rows_; ++i) {
    for (int j = 0; j < cols_; ++j) {
      const Cell c{i, j};
      if (is_wall(c)) {
        walls_.push_back(WallBox{cell_center(c), kCellSize_m / 2});
        continue;
      }
      free_cells_.push_back(c);
      const bool up = is_free({i - 1, j}), down = is_free({i + 1, j});
      const bool left = is_free({i, j - 1}), right = is_free({i, j + 1});
      const bool vertical_hallway = up && down && !left && !right;
      const bool horizontal_hallway = left && right && !up && !down;
      if (!vertical_hallway && !horizontal_hallway) vertex_cells_.push_back(c);
    }
  }
  std::vector<WallRect> boxes;
  for (const WallBox& w : walls_) boxes.push_back(WallRect{w.center, w.half_extent_m, w.half_extent_m});
  const Vec2 spawn = free_cells_.empty() ? Vec2{0.0f, 0.0f} : cell_center(free_cells_.front());
  wall_map_ = WallMap(std::move(boxes), min_corner(), max_corner(), spawn, kCellSize_m / 2);
  // All-pairs BFS over free cells: each row of the table is one BFS from a source cell.
  const int n = rows_ * cols_;
  bfs_.assign(static_cast<size_t>(n) * n, -1);
  std::deque<Cell> queue;
  for (const Cell& source : free_cells_) {
    int16_t* dist = &bfs_[static_cast<size_t>(index(source)) * n];
    dist[index(source)] = 0;
    queue.push_back(source);
    while (!queue.empty()) {
      const Cell c = queue.front();
      queue.pop_front();
      for (int k = 0; k < 4; ++k) {
        const Cell next{c.i + kNeighbourDi[k], c.j + kNeighbourDj[k]};
        if (is_wall(next) || dist[index(next)] >= 0) continue;
        dist[index(next)] = static_cast<int16_t>(dist[index(c)] + 1);
        queue.push_back(next);
      }
    }
  }
}

bool MazeLayout::is_wall(Cell c) const {
  if (c.i < 0 || c.j < 0 || c.i >= rows_ || c.j >= cols_) return true;
  return grid_[index(c)] != 0;
}

Vec2 MazeLayout::cell_center(Cell c) {
  return {kCellSize_m * c.j - kCellOffset_m, kCellSize_m * c.i - kCellOffset_m};
}

Cell MazeLayout::cell_of(Vec2 xy) {
  const float half = kCellSize_m / 2;
  return {static_cast<int>(std::floor((xy.y + kCellOffset_m + half) / kCellSize_m)),
          static_cast<int>(std::floor((xy.x + kCellOffset_m + half) / kCellSize_m))};
}

int MazeLayout::bfs_distance(Cell from, Cell to) const {
  if (is_wall(from) || is_wall(to)) return -1;
  return bfs_[static_cast<size_t>(index(from)) * (rows_ * cols_) + index(to)];
}

}  // namespace xd::sim
