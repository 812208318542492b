// The OGBench PointMaze layouts (medium, large, giant), exactly as ogbench/locomaze/maze.py
// defines them: 1 = wall, 0 = free; row i runs along y, column j along x; 4 m cells;
// cell (i, j) is centred at x = 4j - 4, y = 4i - 4; each wall cell is a 4 m x 4 m box.
//
// This is the map. It lives in sim/ only: planners and learners never read it.
// Everything here is immutable after construction; all queries are O(1) except where noted.
#pragma once
#include <stdint.h>

#include <vector>

#include "xd/sim/vec2.h"
#include "xd/sim/wall_map.h"

namespace xd::sim {

enum class MazeKind : uint8_t { kMedium = 0, kLarge = 1, kGiant = 2 };

// "medium", "large", "giant". Returns false (and leaves *out) for anything else.
bool parse_maze_kind(const char* name, MazeKind* out);
const char* maze_kind_name(MazeKind kind);

constexpr float kCellSize_m = 4.0f;
constexpr float kCellOffset_m = 4.0f;  // cell (1, 1) sits at the origin

struct Cell {
  int i = 0;  // row, along y
  int j = 0;  // column, along x
};
inline bool operator==(Cell a, Cell b) { return a.i == b.i && a.j == b.j; }
inline bool operator!=(Cell a, Cell b) { return !(a == b); }

// Axis-aligned box of one wall cell.
struct WallBox {
  Vec2 center;
  float half_extent_m = kCellSize_m / 2;
};

class MazeLayout {
 public:
  // The three layouts are built once on first use and live for the program. Thread-safe
  // (function-local statics).
  static const MazeLayout& get(MazeKind kind);

  MazeKind kind() const { return kind_; }
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  // Cells outside the grid count as walls.
  bool is_wall(Cell c) const;
  bool is_free(Cell c) const { return !is_wall(c); }

  // x = 4j - 4, y = 4i - 4.
  static Vec2 cell_center(Cell c);
  // OGBench's xy_to_ij: i = floor((y + 6) / 4), j = floor((x + 6) / 4). May return a cell
  // outside the grid for points outside the map.
  static Cell cell_of(Vec2 xy);

  // Free cells in row-major order, and OGBench's "vertex cells": free cells that are not a
  // straight hallway (free above and below with walls left and right, or the transpose).
  const std::vector<Cell>& free_cells() const { return free_cells_; }
  const std::vector<Cell>& vertex_cells() const { return vertex_cells_; }
  const std::vector<WallBox>& walls() const { return walls_; }
  // The same walls as the geometry MazeWorld, the evaluator and the pictures take (one box per
  // wall cell, bounds = the grid, spawn = the first free cell's centre).
  const WallMap& wall_map() const { return wall_map_; }

  // BFS distance in cells between two free cells over 4-neighbours; -1 if either is a wall
  // or unreachable. O(1): all pairs are tabulated at construction (<= 192^2 entries).
  int bfs_distance(Cell from, Cell to) const;

  // Euclidean distance from xy to the nearest wall box surface (0 inside a wall or outside the
  // grid): wall_map().distance_to_walls_m. A disk of radius r at xy is in free space iff this is >= r.
  float distance_to_walls_m(Vec2 xy) const { return wall_map_.distance_to_walls_m(xy); }

  // The bounding box of the whole grid, walls included, in metres.
  Vec2 min_corner() const { return {-kCellOffset_m - kCellSize_m / 2, -kCellOffset_m - kCellSize_m / 2}; }
  Vec2 max_corner() const {
    return {kCellSize_m * cols_ - kCellOffset_m - kCellSize_m / 2, kCellSize_m * rows_ - kCellOffset_m - kCellSize_m / 2};
  }

 private:
  MazeLayout(MazeKind kind, int rows, int cols, const uint8_t* grid);
  int index(Cell c) const { return c.i * cols_ + c.j; }

  MazeKind kind_;
  int rows_;
  int cols_;
  std::vector<uint8_t> grid_;         // rows x cols, 1 = wall
  std::vector<int16_t> bfs_;          // (rows*cols)^2, -1 = unreachable
  std::vector<Cell> free_cells_;
  std::vector<Cell> vertex_cells_;
  std::vector<WallBox> walls_;
  WallMap wall_map_;
};

}  // namespace xd::sim
