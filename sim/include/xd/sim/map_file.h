// One entry point for a user's map file: FILE.yaml / FILE.yml (ROS map_server, ros_map.h) or
// FILE.map (MovingAI, movingai_map.h), read, checked and turned into the world (a WallMap with
// merged wall boxes: occupancy_map.h). Used by `xdtool map` and `xdtool eval --map`.
// Host only (allocates). Never throws.
#pragma once
#include <string>

#include "xd/rtcore/status.h"
#include "xd/sim/occupancy_map.h"
#include "xd/sim/wall_map.h"

namespace xd::sim {

struct MapFileOptions {
  double movingai_cell_m = 1.0;  // metres per character of a .map file (the format has no scale)
  float clearance_m = 0.7f;      // the point's radius: the map needs a free place this wide
};

struct LoadedMap {
  std::string path;
  OccupancyMap grid;
  WallMap walls;
};

// Any failure: its Status with *error = "<file>: <why>" (an unknown extension is
// kInvalidArgument).
Status load_map_file(const std::string& path, const MapFileOptions& options, LoadedMap* out,
                     std::string* error);

// A one-line summary: cells, resolution, extent, free share, wall boxes.
std::string describe_map(const LoadedMap& map);

}  // namespace xd::sim
