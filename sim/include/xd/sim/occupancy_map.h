// A user's map as an occupancy grid, and how it becomes the world the simulator, the evaluator
// and the pictures use (a WallMap: wall_map.h). The readers are ros_map.h (ROS map_server YAML
// with a PGM or PNG image) and movingai_map.h (MovingAI grid .map files).
//
// Frame: metres in the map frame. Cell (col, row) covers [origin + (col, row) * resolution,
// origin + (col + 1, row + 1) * resolution); row 0 is the BOTTOM row (the readers flip images,
// whose row 0 is the top), so origin is the map-frame position of the image's lower-left
// corner, as map_server defines it.
//
// Limits, checked by check_map before anything large is allocated:
//   - at most kMaxMapCells cells (2048 x 2048): the grid, the merge and the pictures stay small;
//   - at most kMaxMapLatticeNodes nodes of the evaluator's 0.2 m optimum lattice over the map's
//     extent (e.g. 400 m x 400 m): its breadth-first search needs ~13 bytes per node (~50 MB);
//   - the map must have a place where the point (clearance_m) fits, or there is nothing to do.
// The planner never reads the map: its arena is sized by the pack alone. A bigger map needs a
// pack whose graph covers it; a route longer than the planner's max_waypoints (512) or a plan
// longer than max_segments x the segment horizon is refused by the planner (kCapacityExceeded),
// and the evaluator's episodes stop after 1000 env steps (~200-280 m of travel).
// Host only (allocates). Never throws.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/rtcore/status.h"
#include "xd/sim/vec2.h"
#include "xd/sim/wall_map.h"

namespace xd::sim {

constexpr int64_t kMaxMapCells = int64_t{2048} * 2048;
constexpr int64_t kMaxMapLatticeNodes = int64_t{1} << 22;
constexpr double kMapLatticePitch_m = 0.2;  // the evaluator's optimum lattice (one env step per axis)

enum class MapCell : uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

struct OccupancyMap {
  int width = 0;               // cells along x
  int height = 0;              // cells along y
  double resolution_m = 0.0;   // cell edge
  Vec2 origin_m;               // lower-left corner of cell (0, 0)
  std::vector<MapCell> cells;  // width * height, row-major, row 0 at the bottom

  // Out of range counts as occupied. Unknown cells are blocked too: the vehicle does not drive
  // where the map does not know.
  MapCell at(int col, int row) const;
  bool blocked(int col, int row) const { return at(col, row) != MapCell::kFree; }
  Vec2 cell_center(int col, int row) const;
  Vec2 max_corner() const;
};

// An 8-bit grey image as the decoders give it: row 0 is the TOP row.
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // width * height
};

// map_server's rule: p = (255 - v) / 255 (p = v / 255 with negate); occupied if p >
// occupied_thresh, free if p < free_thresh, unknown otherwise. 0 <= free < occupied <= 1.
struct OccupancyThresholds {
  double occupied = 0.65;
  double free = 0.196;
  bool negate = false;
};

// "" when 0 <= free < occupied <= 1 (all finite), else why not.
std::string threshold_error(const OccupancyThresholds& t);

// Checks the size limits, the resolution (finite, > 0) and the origin (finite): "" or why not.
std::string map_geometry_error(int64_t width, int64_t height, double resolution_m, double origin_x_m,
                               double origin_y_m);

// Classifies every pixel into out->cells (flipping rows), sets width/height. kInvalidArgument
// for bad thresholds or an empty/oversized image (with *error).
Status classify_image(const GrayImage& image, const OccupancyThresholds& thresholds, OccupancyMap* out,
                      std::string* error);

// Greedy rectangle merging of the blocked cells: scanning rows bottom-up and columns left to
// right, each blocked cell not yet covered starts a box that grows right as far as the row
// stays blocked, then up while the whole span of the next row is blocked and uncovered. The
// boxes cover exactly the blocked cells, never overlap, and are the same for the same shapes at
// any resolution. Cost: O(cells x box width).
std::vector<WallRect> merge_blocked_cells(const OccupancyMap& map);

// The world of a map: the merged boxes, plus a 1 m frame just outside the map so that nothing
// leaves it; bounds = the map's extent; spawn = the centre of the first free cell (row-major)
// where a disk of clearance_m fits. Errors (kInvalidArgument, *error says which): the map
// breaks a limit above, or has no free cell where the disk fits ("no free space").
Status build_wall_map(const OccupancyMap& map, float clearance_m, WallMap* out, std::string* error);

}  // namespace xd::sim
