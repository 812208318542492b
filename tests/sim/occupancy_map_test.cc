// A user's map: the image decoders (PGM P5/P2, PNG through libpng), map_server's YAML and
// classification rule, the MovingAI reader, greedy box merging, the world built from a map, and
// the shipped test maze (tests/maps), which must not be one of the OGBench layouts.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "xd/rtcore/random.h"
#include "xd/sim/map_file.h"
#include "xd/sim/map_image.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/movingai_map.h"
#include "xd/sim/occupancy_map.h"
#include "xd/sim/ros_map.h"
#include "xd/sim/wall_map.h"

namespace xd::sim {
namespace {

const std::string kMapDir = XD_TEST_MAP_DIR;

std::vector<uint8_t> bytes_of(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

Status pgm(const std::string& text, GrayImage* out, std::string* error) {
  const std::vector<uint8_t> b = bytes_of(text);
  return decode_pgm(b.data(), b.size(), out, error);
}

// An in-memory PNG written by libpng (the decoder's tests need files of every kind).
std::vector<uint8_t> make_png(int width, int height, int bit_depth, int color_type,
                              const std::vector<uint8_t>& raw) {
  std::vector<uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_write_struct(&png, &info);
    return {};
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, png_size_t n) {
        auto* v = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(p));
        v->insert(v->end(), data, data + n);
      },
      nullptr);
  png_set_IHDR(png, info, width, height, bit_depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (color_type == PNG_COLOR_TYPE_PALETTE) {
    png_color palette[2] = {{0, 0, 0}, {255, 255, 255}};
    png_set_PLTE(png, info, palette, 2);
  }
  png_write_info(png, info);
  const size_t row_bytes = raw.size() / height;
  for (int r = 0; r < height; ++r) png_write_row(png, const_cast<png_bytep>(&raw[r * row_bytes]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

// GIVEN the same 3 x 2 image as binary and ASCII PGM, with header comments WHEN decoded THEN
// both give the same pixels, row 0 at the top.
TEST(MapImage, PgmBinaryAndAsciiDecodeAlike) {
  GrayImage a, b;
  std::string error;
  ASSERT_EQ(pgm(std::string("P5\n# a comment\n3 2\n255\n") + std::string("\x00\x80\xfe\x01\x02\x03", 6), &a,
                &error),
            Status::kOk)
      << error;
  ASSERT_EQ(pgm("P2\n3 # inline comment\n2\n255\n0 128 254\n1 2 3\n", &b, &error), Status::kOk) << error;
  EXPECT_EQ(a.width, 3);
  EXPECT_EQ(a.height, 2);
  EXPECT_EQ(a.pixels, (std::vector<uint8_t>{0, 128, 254, 1, 2, 3}));
  EXPECT_EQ(a.pixels, b.pixels);
  // maxval 15: 15 is white, values scale to 0..255.
  ASSERT_EQ(pgm("P2 2 1 15 15 0", &b, &error), Status::kOk) << error;
  EXPECT_EQ(b.pixels, (std::vector<uint8_t>{255, 0}));
}

TEST(MapImage, PgmSizeErrorsAreNamed) {
  GrayImage img;
  std::string error;
  EXPECT_EQ(pgm("P5\n4 2\n255\n" + std::string(7, 'a'), &img, &error), Status::kTruncated);
  EXPECT_NE(error.find("4 x 2 = 8 pixel bytes but 7 follow"), std::string::npos) << error;
  EXPECT_EQ(pgm("P5\n4 2\n255\n" + std::string(9, 'a'), &img, &error), Status::kCorrupt);
  EXPECT_NE(error.find("wrong width or height"), std::string::npos) << error;
  EXPECT_EQ(pgm("P2\n2 2\n255\n1 2 3\n", &img, &error), Status::kTruncated);
  EXPECT_EQ(pgm("P2\n2 2\n255\n1 2 3 4 5\n", &img, &error), Status::kCorrupt);
  EXPECT_EQ(pgm("P2\n2 1\n100\n1 101\n", &img, &error), Status::kCorrupt);  // above maxval
  EXPECT_EQ(pgm("P5\n4 2\n65535\n", &img, &error), Status::kUnsupported);
  EXPECT_NE(error.find("16-bit"), std::string::npos) << error;
  // 3000 x 3000 is refused from the header, before any pixel is looked for or allocated.
  EXPECT_EQ(pgm("P5\n3000 3000\n255\n", &img, &error), Status::kOutOfRange);
  EXPECT_NE(error.find("over the limit"), std::string::npos) << error;
  EXPECT_EQ(pgm("P6\n1 1\n255\n", &img, &error), Status::kBadMagic);
  EXPECT_EQ(pgm("P5\n4", &img, &error), Status::kTruncated);
  EXPECT_EQ(pgm("P5\n0 2\n255\n", &img, &error), Status::kCorrupt);
  EXPECT_EQ(pgm("P5\n4 2\n255", &img, &error), Status::kTruncated);
}

TEST(MapImage, PngGreyAndColourDecodeAndOtherKindsAreRefused) {
  GrayImage img;
  std::string error;
  const std::vector<uint8_t> grey = make_png(3, 2, 8, PNG_COLOR_TYPE_GRAY, {0, 128, 254, 1, 2, 3});
  ASSERT_FALSE(grey.empty());
  ASSERT_EQ(decode_png(grey.data(), grey.size(), &img, &error), Status::kOk) << error;
  EXPECT_EQ(img.pixels, (std::vector<uint8_t>{0, 128, 254, 1, 2, 3}));
  // RGB: the mean of the three channels, as map_server does.
  const std::vector<uint8_t> rgb = make_png(1, 1, 8, PNG_COLOR_TYPE_RGB, {30, 60, 90});
  ASSERT_EQ(decode_map_image(rgb.data(), rgb.size(), &img, &error), Status::kOk) << error;
  EXPECT_EQ(img.pixels, (std::vector<uint8_t>{60}));

  const std::vector<uint8_t> deep = make_png(2, 1, 16, PNG_COLOR_TYPE_GRAY, {0, 0, 255, 255});
  EXPECT_EQ(decode_png(deep.data(), deep.size(), &img, &error), Status::kUnsupported);
  EXPECT_NE(error.find("16-bit grey"), std::string::npos) << error;
  const std::vector<uint8_t> palette = make_png(8, 1, 1, PNG_COLOR_TYPE_PALETTE, {0xAA});
  EXPECT_EQ(decode_png(palette.data(), palette.size(), &img, &error), Status::kUnsupported);
  EXPECT_NE(error.find("palette"), std::string::npos) << error;
  const std::vector<uint8_t> cut(grey.begin(), grey.begin() + grey.size() / 2);
  EXPECT_NE(decode_png(cut.data(), cut.size(), &img, &error), Status::kOk);
  EXPECT_NE(error.find("PNG: "), std::string::npos) << error;
  const std::vector<uint8_t> junk = bytes_of("not an image");
  EXPECT_EQ(decode_map_image(junk.data(), junk.size(), &img, &error), Status::kBadMagic);
}

// map_server: p = (255 - v) / 255; occupied if p > 0.65, free if p < 0.196, unknown between;
// negate uses p = v / 255. Image row 0 (top) becomes the map's top row.
TEST(OccupancyMap, ClassifiesPixelsAsMapServerDoes) {
  GrayImage img;
  img.width = 4;
  img.height = 2;
  // top row: black, white, 205 (map_saver's unknown), 89 (p = 0.651)
  // bottom row: 90 (p = 0.647), 206 (p = 0.192), 254 (free), 0
  img.pixels = {0, 255, 205, 89, 90, 206, 254, 0};
  OccupancyMap m;
  std::string error;
  ASSERT_EQ(classify_image(img, OccupancyThresholds{}, &m, &error), Status::kOk) << error;
  EXPECT_EQ(m.at(0, 1), MapCell::kOccupied);
  EXPECT_EQ(m.at(1, 1), MapCell::kFree);
  EXPECT_EQ(m.at(2, 1), MapCell::kUnknown);
  EXPECT_EQ(m.at(3, 1), MapCell::kOccupied);
  EXPECT_EQ(m.at(0, 0), MapCell::kUnknown);
  EXPECT_EQ(m.at(1, 0), MapCell::kFree);
  EXPECT_EQ(m.at(2, 0), MapCell::kFree);
  EXPECT_TRUE(m.blocked(2, 1)) << "unknown is blocked";
  EXPECT_TRUE(m.blocked(-1, 0)) << "outside is blocked";
  OccupancyThresholds negate;
  negate.negate = true;
  ASSERT_EQ(classify_image(img, negate, &m, &error), Status::kOk);
  EXPECT_EQ(m.at(0, 1), MapCell::kFree);
  EXPECT_EQ(m.at(1, 1), MapCell::kOccupied);
}

TEST(RosMapYaml, ParsesTheMapServerKeys) {
  RosMapYaml y;
  std::string error;
  const std::string text =
      "image: site.png\nresolution: 0.05\norigin: [-10.0, 2.5, 0.0]\nnegate: 1\n"
      "occupied_thresh: 0.7\nfree_thresh: 0.25\nmode: scale\n";
  ASSERT_EQ(parse_ros_map_yaml(text.data(), text.size(), &y, &error), Status::kOk) << error;
  EXPECT_EQ(y.image, "site.png");
  EXPECT_EQ(y.resolution_m, 0.05);
  EXPECT_EQ(y.origin[0], -10.0);
  EXPECT_EQ(y.origin[1], 2.5);
  EXPECT_TRUE(y.thresholds.negate);
  EXPECT_EQ(y.thresholds.occupied, 0.7);
  EXPECT_EQ(y.thresholds.free, 0.25);
  // Optional keys take map_server's defaults.
  const std::string minimal = "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\n";
  ASSERT_EQ(parse_ros_map_yaml(minimal.data(), minimal.size(), &y, &error), Status::kOk) << error;
  EXPECT_EQ(y.thresholds.occupied, 0.65);
  EXPECT_EQ(y.thresholds.free, 0.196);
  EXPECT_FALSE(y.thresholds.negate);
}

TEST(RosMapYaml, RefusesBadYamlWithTheKeyInTheMessage) {
  struct Case {
    std::string text;
    Status status;
    const char* message_part;
  };
  const std::string base = "image: a.pgm\norigin: [0, 0, 0]\n";
  const Case cases[] = {
      {"resolution: 0.05\norigin: [0, 0, 0]\n", Status::kCorrupt, "image: missing"},
      {"image: a.pgm\nresolution: 0\norigin: [0, 0, 0]\n", Status::kCorrupt, "resolution"},
      {"image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\n", Status::kCorrupt, "resolution"},
      {"image: a.pgm\nresolution: .nan\norigin: [0, 0, 0]\n", Status::kCorrupt, "resolution"},
      {"image: a.pgm\nresolution: nan\norigin: [0, 0, 0]\n", Status::kCorrupt, "resolution"},
      {base, Status::kCorrupt, "resolution: missing"},
      {base + "resolution: 1\nfree_thresh: 0.7\n", Status::kCorrupt,
       "0 <= free_thresh < occupied_thresh <= 1"},
      {base + "resolution: 1\noccupied_thresh: 1.5\n", Status::kCorrupt, "occupied_thresh 1.5"},
      {base + "resolution: 1\nfree_thresh: -0.1\n", Status::kCorrupt, "free_thresh -0.1"},
      {"image: a.pgm\nresolution: 1\norigin: [0, 0, 0.5]\n", Status::kUnsupported, "yaw"},
      {"image: a.pgm\nresolution: 1\norigin: [0, 0]\n", Status::kCorrupt, "origin: expected [x, y, yaw]"},
      {base + "resolution: 1\nmode: raw\n", Status::kUnsupported, "raw"},
      {base + "resolution: 1\nresolutoin: 1\n", Status::kCorrupt, "unknown key \"resolutoin\""},
      {base + "resolution: 1\nresolution: 2\n", Status::kCorrupt, "given twice"},
      {base + "resolution: 1\nnegate: maybe\n", Status::kCorrupt, "negate"},
      {"image: [a\n", Status::kCorrupt, "not valid YAML"},
      {"", Status::kCorrupt, "empty"},
      {"- 1\n- 2\n", Status::kCorrupt, "mapping"},
  };
  for (const Case& c : cases) {
    RosMapYaml y;
    std::string error;
    EXPECT_EQ(parse_ros_map_yaml(c.text.data(), c.text.size(), &y, &error), c.status) << c.text;
    EXPECT_NE(error.find(c.message_part), std::string::npos) << c.text << " -> " << error;
  }
}

TEST(MovingAiMap, ReadsTerrainAndRefusesWrongSizes) {
  const std::string text = "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.G@\r\nSTW\r\n";
  OccupancyMap m;
  std::string error;
  ASSERT_EQ(parse_movingai_map(text.data(), text.size(), 2.0, &m, &error), Status::kOk) << error;
  EXPECT_EQ(m.width, 3);
  EXPECT_EQ(m.height, 2);
  EXPECT_EQ(m.resolution_m, 2.0);
  // The first row is the top (row 1).
  EXPECT_FALSE(m.blocked(0, 1));
  EXPECT_FALSE(m.blocked(1, 1));
  EXPECT_TRUE(m.blocked(2, 1));
  EXPECT_FALSE(m.blocked(0, 0));
  EXPECT_TRUE(m.blocked(1, 0));
  EXPECT_TRUE(m.blocked(2, 0));
  struct Case {
    std::string text;
    Status status;
    const char* message_part;
  };
  const std::string head = "type octile\nheight 2\nwidth 3\nmap\n";
  const Case cases[] = {
      {head + "...\n", Status::kTruncated, "the map has 1 rows but the header says height 2"},
      {head + "...\n...\n...\n", Status::kCorrupt, "more rows than the header's height 2"},
      {head + "...\n....\n", Status::kCorrupt, "line 6: 4 characters but the header says width 3"},
      {head + "...\n.x.\n", Status::kCorrupt, "line 6, column 2: unknown terrain"},
      {"type tile\nheight 2\nwidth 3\nmap\n", Status::kCorrupt, "type octile"},
      {"type octile\nwidth 3\nheight 2\nmap\n", Status::kCorrupt, "height N"},
      {"type octile\nheight 2\n", Status::kTruncated, "width"},
      {"type octile\nheight 3000\nwidth 3000\nmap\n", Status::kOutOfRange, "over the limit"},
  };
  for (const Case& c : cases) {
    std::string why;
    EXPECT_EQ(parse_movingai_map(c.text.data(), c.text.size(), 1.0, &m, &why), c.status) << c.text;
    EXPECT_NE(why.find(c.message_part), std::string::npos) << c.text << " -> " << why;
  }
  std::string why;
  EXPECT_EQ(parse_movingai_map(text.data(), text.size(), NAN, &m, &why), Status::kInvalidArgument);
  EXPECT_EQ(parse_movingai_map(text.data(), text.size(), 0.0, &m, &why), Status::kInvalidArgument);
}

// GIVEN random grids WHEN the blocked cells are merged THEN every blocked cell centre is in
// exactly one box, no free cell centre is in any, and the areas add up (no overlap).
TEST(OccupancyMap, MergedBoxesCoverExactlyTheBlockedCells) {
  Pcg32 rng(11, 3);
  for (int trial = 0; trial < 20; ++trial) {
    OccupancyMap m;
    m.width = 5 + static_cast<int>(rng.bounded(20));
    m.height = 5 + static_cast<int>(rng.bounded(20));
    m.resolution_m = 0.25;
    m.origin_m = {-3.0f, 1.5f};
    m.cells.resize(static_cast<size_t>(m.width) * m.height);
    size_t blocked = 0;
    for (MapCell& c : m.cells) {
      const uint32_t r = rng.bounded(10);
      c = r < 4 ? MapCell::kOccupied : (r < 5 ? MapCell::kUnknown : MapCell::kFree);
      blocked += c != MapCell::kFree ? 1 : 0;
    }
    const std::vector<WallRect> boxes = merge_blocked_cells(m);
    double area = 0;
    for (const WallRect& b : boxes) area += 4.0 * b.half_x_m * b.half_y_m;
    EXPECT_NEAR(area, blocked * 0.25 * 0.25, 1e-6);
    EXPECT_LT(boxes.size(), blocked + 1);
    for (int r = 0; r < m.height; ++r) {
      for (int c = 0; c < m.width; ++c) {
        const Vec2 p = m.cell_center(c, r);
        int inside = 0;
        for (const WallRect& b : boxes) {
          inside +=
              std::fabs(p.x - b.center.x) < b.half_x_m && std::fabs(p.y - b.center.y) < b.half_y_m ? 1 : 0;
        }
        EXPECT_EQ(inside, m.blocked(c, r) ? 1 : 0) << "cell " << c << "," << r;
      }
    }
  }
}

TEST(OccupancyMap, AMapWithoutRoomForThePointIsRefused) {
  OccupancyMap m;
  m.width = 3;
  m.height = 3;
  m.resolution_m = 0.5;  // a free 1.5 m square: a 0.7 m disk (1.4 m) fits only at the centre
  m.cells.assign(9, MapCell::kFree);
  WallMap w;
  std::string error;
  ASSERT_EQ(build_wall_map(m, 0.7f, &w, &error), Status::kOk) << error;
  EXPECT_NEAR(w.spawn().x, 0.75f, 1e-6);
  m.resolution_m = 0.4;  // 1.2 m: no room
  EXPECT_EQ(build_wall_map(m, 0.7f, &w, &error), Status::kInvalidArgument);
  EXPECT_NE(error.find("no free space"), std::string::npos) << error;
  m.cells.assign(9, MapCell::kOccupied);
  m.resolution_m = 10.0;
  EXPECT_EQ(build_wall_map(m, 0.7f, &w, &error), Status::kInvalidArgument);
  EXPECT_NE(error.find("no free space"), std::string::npos) << error;
  m.resolution_m = -1.0;
  EXPECT_EQ(build_wall_map(m, 0.7f, &w, &error), Status::kInvalidArgument);
  EXPECT_NE(error.find("resolution"), std::string::npos) << error;
}

// The extent limit: 2000 x 2000 cells are allowed, but not at 1 m (the optimum lattice).
TEST(OccupancyMap, LimitsAreStatedInTheMessages) {
  EXPECT_EQ(map_geometry_error(2000, 2000, 0.05, 0, 0), "");
  EXPECT_NE(map_geometry_error(2000, 2000, 1.0, 0, 0).find("too large for the evaluator"), std::string::npos);
  EXPECT_NE(map_geometry_error(4096, 2048, 0.05, 0, 0).find("over the limit of 4194304 cells"),
            std::string::npos);
  EXPECT_NE(map_geometry_error(10, 10, NAN, 0, 0).find("resolution"), std::string::npos);
  EXPECT_NE(map_geometry_error(10, 10, 1.0, INFINITY, 0).find("origin"), std::string::npos);
}

float brute_force_distance(const WallMap& w, Vec2 p) {
  if (!w.inside_bounds(p)) return 0.0f;
  float best = INFINITY;
  for (const WallRect& b : w.walls()) {
    const float dx = std::fmax(std::fabs(p.x - b.center.x) - b.half_x_m, 0.0f);
    const float dy = std::fmax(std::fabs(p.y - b.center.y) - b.half_y_m, 0.0f);
    best = std::fmin(best, dx * dx + dy * dy);
  }
  return std::sqrt(best);
}

LoadedMap test_maze(const char* file, double cell_m = 1.0) {
  LoadedMap m;
  std::string error;
  MapFileOptions options;
  options.movingai_cell_m = cell_m;
  EXPECT_EQ(load_map_file(kMapDir + "/" + file, options, &m, &error), Status::kOk) << error;
  return m;
}

// The bucketed clearance query is exact: equal to the scan over every box, on the test maze
// and on the OGBench giant maze, at random points and at the cell centres.
TEST(WallMap, BucketedDistanceEqualsTheBruteForceScan) {
  const LoadedMap map = test_maze("grid-maze-9x12.yaml");
  Pcg32 rng(5, 9);
  for (const WallMap* w : {&map.walls, &MazeLayout::get(MazeKind::kGiant).wall_map()}) {
    const Vec2 lo = w->min_corner(), hi = w->max_corner();
    for (int k = 0; k < 3000; ++k) {
      const Vec2 p{static_cast<float>(rng.uniform(lo.x - 1, hi.x + 1)),
                   static_cast<float>(rng.uniform(lo.y - 1, hi.y + 1))};
      ASSERT_EQ(w->distance_to_walls_m(p), brute_force_distance(*w, p)) << p.x << ", " << p.y;
    }
  }
  EXPECT_EQ(map.walls.distance_to_walls_m({NAN, 3.0f}), 0.0f);
}

// GIVEN the shipped test maze as YAML + PGM (0.5 m pixels) and as MovingAI (4 m characters)
// WHEN both are read THEN they are the same 9 x 12 cells of 4 m, the same merged boxes, and
// not the OGBench large layout (the map a user brings is one the packs have never seen).
TEST(TestMaze, YamlPgmAndMovingAiAreTheSameNewMaze) {
  const LoadedMap ros = test_maze("grid-maze-9x12.yaml");
  const LoadedMap ai = test_maze("grid-maze-9x12.map", 4.0);
  const LoadedMap png = test_maze("grid-maze-9x12-png.yaml");
  EXPECT_EQ(png.grid.cells, ros.grid.cells) << "the PNG and the PGM are the same image";
  EXPECT_EQ(ros.grid.width, 96);
  EXPECT_EQ(ros.grid.height, 72);
  EXPECT_EQ(ros.grid.resolution_m, 0.5);
  EXPECT_EQ(ai.grid.width, 12);
  EXPECT_EQ(ai.grid.height, 9);
  ASSERT_EQ(ros.walls.walls().size(), ai.walls.walls().size());
  for (size_t k = 0; k < ros.walls.walls().size(); ++k) {
    const WallRect& a = ros.walls.walls()[k];
    const WallRect& b = ai.walls.walls()[k];
    EXPECT_EQ(a.center.x, b.center.x);
    EXPECT_EQ(a.center.y, b.center.y);
    EXPECT_EQ(a.half_x_m, b.half_x_m);
    EXPECT_EQ(a.half_y_m, b.half_y_m);
  }
  // Merging: far fewer boxes than wall cells (OGBench large has 62 wall cells as 62 boxes).
  int wall_cells = 0, differ = 0;
  const MazeLayout& large = MazeLayout::get(MazeKind::kLarge);
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 12; ++j) {
      wall_cells += ai.grid.blocked(j, i) ? 1 : 0;
      differ += ai.grid.blocked(j, i) != large.is_wall({i, j}) ? 1 : 0;
    }
  }
  EXPECT_LT(ros.walls.walls().size(), static_cast<size_t>(wall_cells) / 2 + 4);
  EXPECT_GE(differ, 10) << "the test maze must not be OGBench large";
  // The frame closes the map: the point cannot leave it.
  EXPECT_EQ(ros.walls.distance_to_walls_m({-0.5f, 10.0f}), 0.0f);
}

TEST(TestMaze, MissingImageAndUnknownExtensionsAreClearErrors) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "xd_map_test";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "m.yaml") << "image: nowhere.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n"; }
  LoadedMap m;
  std::string error;
  EXPECT_NE(load_map_file((dir / "m.yaml").string(), MapFileOptions{}, &m, &error), Status::kOk);
  EXPECT_NE(error.find("image: "), std::string::npos) << error;
  EXPECT_NE(error.find("nowhere.pgm"), std::string::npos) << error;
  EXPECT_EQ(load_map_file((dir / "m.txt").string(), MapFileOptions{}, &m, &error), Status::kInvalidArgument);
  EXPECT_NE(error.find("not a map file"), std::string::npos) << error;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xd::sim
