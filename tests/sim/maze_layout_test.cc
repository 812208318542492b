// Geometry of the OGBench layouts: cell <-> xy, walls exactly where the grid says, BFS.
#include <gtest/gtest.h>

#include <cmath>

#include "xd/sim/maze_layout.h"

namespace xd::sim {
namespace {

const MazeKind kAllMazes[] = {MazeKind::kMedium, MazeKind::kLarge, MazeKind::kGiant};

TEST(MazeLayout, SizesAndFreeCellCountsMatchOgbench) {
  // facts.md A.1: medium 8x8 with 26 free cells, large 9x12 with 46, giant 12x16 with 86.
  EXPECT_EQ(MazeLayout::get(MazeKind::kMedium).rows(), 8);
  EXPECT_EQ(MazeLayout::get(MazeKind::kMedium).cols(), 8);
  EXPECT_EQ(MazeLayout::get(MazeKind::kMedium).free_cells().size(), 26u);
  EXPECT_EQ(MazeLayout::get(MazeKind::kLarge).rows(), 9);
  EXPECT_EQ(MazeLayout::get(MazeKind::kLarge).cols(), 12);
  EXPECT_EQ(MazeLayout::get(MazeKind::kLarge).free_cells().size(), 46u);
  EXPECT_EQ(MazeLayout::get(MazeKind::kGiant).rows(), 12);
  EXPECT_EQ(MazeLayout::get(MazeKind::kGiant).cols(), 16);
  EXPECT_EQ(MazeLayout::get(MazeKind::kGiant).free_cells().size(), 86u);
}

TEST(MazeLayout, CellToXyAndBack) {
  EXPECT_FLOAT_EQ(MazeLayout::cell_center({1, 1}).x, 0.0f);
  EXPECT_FLOAT_EQ(MazeLayout::cell_center({1, 1}).y, 0.0f);
  EXPECT_FLOAT_EQ(MazeLayout::cell_center({10, 14}).x, 52.0f);  // x = 4j - 4
  EXPECT_FLOAT_EQ(MazeLayout::cell_center({10, 14}).y, 36.0f);  // y = 4i - 4
  for (MazeKind kind : kAllMazes) {
    const MazeLayout& m = MazeLayout::get(kind);
    for (int i = 0; i < m.rows(); ++i) {
      for (int j = 0; j < m.cols(); ++j) {
        const Vec2 c = MazeLayout::cell_center({i, j});
        // Any point strictly inside the 4 m cell maps back to it.
        for (float dx : {-1.99f, 0.0f, 1.99f}) {
          for (float dy : {-1.99f, 0.0f, 1.99f}) {
            const Cell back = MazeLayout::cell_of({c.x + dx, c.y + dy});
            EXPECT_EQ(back.i, i);
            EXPECT_EQ(back.j, j);
          }
        }
      }
    }
  }
}

TEST(MazeLayout, WallBoxesAreExactlyTheWallCells) {
  for (MazeKind kind : kAllMazes) {
    const MazeLayout& m = MazeLayout::get(kind);
    EXPECT_EQ(m.walls().size() + m.free_cells().size(), static_cast<size_t>(m.rows() * m.cols()));
    for (const WallBox& w : m.walls()) {
      EXPECT_EQ(w.half_extent_m, 2.0f);
      EXPECT_TRUE(m.is_wall(MazeLayout::cell_of(w.center)));
    }
    for (int i = 0; i < m.rows(); ++i) {
      for (int j = 0; j < m.cols(); ++j) {
        const Vec2 c = MazeLayout::cell_center({i, j});
        // A wall cell's centre is inside a wall (distance 0); a free cell's centre is 2 m
        // from the nearest wall face at most and never inside one.
        if (m.is_wall({i, j})) {
          EXPECT_EQ(m.distance_to_walls_m(c), 0.0f);
        } else {
          EXPECT_GT(m.distance_to_walls_m(c), 1.99f);
        }
      }
    }
    // The border is all wall.
    for (int j = 0; j < m.cols(); ++j) {
      EXPECT_TRUE(m.is_wall({0, j}));
      EXPECT_TRUE(m.is_wall({m.rows() - 1, j}));
    }
  }
}

TEST(MazeLayout, BfsDistancesOfTheEvaluationTasks) {
  // facts.md A.3 [derived]: giant task 1 (1,1)->(10,14) is 30 cells, task 5 (5,9)->(3,8) 17.
  const MazeLayout& g = MazeLayout::get(MazeKind::kGiant);
  EXPECT_EQ(g.bfs_distance({1, 1}, {10, 14}), 30);
  EXPECT_EQ(g.bfs_distance({5, 9}, {3, 8}), 17);
  EXPECT_EQ(g.bfs_distance({1, 1}, {1, 1}), 0);
  EXPECT_EQ(g.bfs_distance({0, 0}, {1, 1}), -1);  // a wall
  // Symmetric and a metric on every pair.
  for (const Cell& a : g.free_cells()) {
    for (const Cell& b : g.free_cells()) {
      ASSERT_EQ(g.bfs_distance(a, b), g.bfs_distance(b, a));
      ASSERT_GE(g.bfs_distance(a, b), std::abs(a.i - b.i) + std::abs(a.j - b.j));
    }
  }
}

TEST(MazeLayout, VertexCellsExcludeStraightHallways) {
  for (MazeKind kind : kAllMazes) {
    const MazeLayout& m = MazeLayout::get(kind);
    EXPECT_LT(m.vertex_cells().size(), m.free_cells().size());
    for (const Cell& c : m.vertex_cells()) {
      const bool vertical = m.is_free({c.i - 1, c.j}) && m.is_free({c.i + 1, c.j}) && m.is_wall({c.i, c.j - 1}) &&
                            m.is_wall({c.i, c.j + 1});
      const bool horizontal = m.is_free({c.i, c.j - 1}) && m.is_free({c.i, c.j + 1}) && m.is_wall({c.i - 1, c.j}) &&
                              m.is_wall({c.i + 1, c.j});
      EXPECT_FALSE(vertical || horizontal);
    }
  }
}

TEST(MazeLayout, ParsesNames) {
  MazeKind k = MazeKind::kMedium;
  EXPECT_TRUE(parse_maze_kind("giant", &k));
  EXPECT_EQ(k, MazeKind::kGiant);
  EXPECT_FALSE(parse_maze_kind("Giant", &k));
  EXPECT_FALSE(parse_maze_kind(nullptr, &k));
  EXPECT_STREQ(maze_kind_name(MazeKind::kLarge), "large");
}

}  // namespace
}  // namespace xd::sim
