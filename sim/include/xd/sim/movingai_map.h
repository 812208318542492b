// MovingAI grid maps (the .map files of movingai.com's benchmarks):
//
//   type octile
//   height 9
//   width 12
//   map
//   @@@@@@@@@@@@        <- height rows of exactly width characters; the first row is the top
//   @..........@
//
// '.', 'G' and 'S' are passable; '@', 'O', 'T' and 'W' are not (trees and water block the
// point). Any other character, a row of another length, fewer or more rows than height, or a
// header out of order is kCorrupt with *error naming the line. The format has no scale: the
// caller gives the cell size; the origin (lower-left corner) is (0, 0). Line ends \n or \r\n.
// Host only (allocates). Never throws.
#pragma once
#include <stddef.h>

#include <string>

#include "xd/rtcore/status.h"
#include "xd/sim/occupancy_map.h"

namespace xd::sim {

constexpr size_t kMaxMovingAiFileBytes = size_t{16} << 20;  // 2048 x 2048 characters and line ends

// cell_m: metres per character, finite and > 0 (kInvalidArgument otherwise).
Status parse_movingai_map(const char* text, size_t size, double cell_m, OccupancyMap* out,
                          std::string* error);

// Reads a file through the bounded host reader; *error = "<file>: <why>".
Status read_movingai_map(const std::string& path, double cell_m, OccupancyMap* out, std::string* error);

}  // namespace xd::sim
