#include "xd/sim/map_file.h"

#include <cstdio>

#include "xd/sim/movingai_map.h"
#include "xd/sim/ros_map.h"

namespace xd::sim {
namespace {

bool ends_with(const std::string& s, const char* suffix) {
  const std::string t(suffix);
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

}  // namespace

Status load_map_file(const std::string& path, const MapFileOptions& options, LoadedMap* out,
                     std::string* error) {
  if (out == nullptr) return Status::kInvalidArgument;
  LoadedMap map;
  map.path = path;
  Status s;
  if (ends_with(path, ".yaml") || ends_with(path, ".yml")) {
    s = read_ros_map(path, &map.grid, error);
  } else if (ends_with(path, ".map")) {
    s = read_movingai_map(path, options.movingai_cell_m, &map.grid, error);
  } else {
    if (error != nullptr)
      *error = path + ": not a map file (expected FILE.yaml for ROS map_server or FILE.map for MovingAI)";
    return Status::kInvalidArgument;
  }
  if (s != Status::kOk) return s;
  std::string why;
  s = build_wall_map(map.grid, options.clearance_m, &map.walls, &why);
  if (s != Status::kOk) {
    if (error != nullptr) *error = path + ": " + why;
    return s;
  }
  *out = std::move(map);
  return Status::kOk;
}

std::string describe_map(const LoadedMap& map) {
  size_t free_cells = 0;
  for (MapCell c : map.grid.cells) free_cells += c == MapCell::kFree ? 1 : 0;
  const Vec2 lo = map.walls.min_corner(), hi = map.walls.max_corner();
  char buf[320];
  std::snprintf(
      buf, sizeof(buf),
      "%d x %d cells of %.3g m, x %.2f .. %.2f m, y %.2f .. %.2f m, %.1f%% free, %zu wall boxes (+ 4 frame)",
      map.grid.width, map.grid.height, map.grid.resolution_m, static_cast<double>(lo.x),
      static_cast<double>(hi.x), static_cast<double>(lo.y), static_cast<double>(hi.y),
      map.grid.cells.empty() ? 0.0 : 100.0 * free_cells / map.grid.cells.size(),
      map.walls.walls().size() - 4);
  return buf;
}

}  // namespace xd::sim
