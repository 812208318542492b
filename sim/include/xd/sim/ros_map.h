// ROS map_server occupancy grids: a YAML file beside a PGM or PNG image.
//
//   image: site.pgm           # required; relative paths are relative to the YAML file
//   resolution: 0.05          # required; metres per cell, finite and > 0
//   origin: [-10.0, -5.0, 0.0]  # required; map-frame pose of the image's lower-left pixel
//   negate: 0                 # optional (0); 0/1 or false/true
//   occupied_thresh: 0.65     # optional (0.65); 0 <= free_thresh < occupied_thresh <= 1
//   free_thresh: 0.196        # optional (0.196)
//   mode: trinary             # optional (trinary); trinary or scale classify alike here
//
// Semantics are map_server's (occupancy_map.h: OccupancyThresholds); unknown cells, and in
// scale mode the cells between the thresholds, are blocked. Refused with a clear message: an
// origin yaw other than 0 (rotated maps: rotate the image instead), mode raw (its pixels are
// occupancy values, not greys), unknown keys (a typo must not pass silently), duplicate keys.
// YAML goes through libyaml (the document API: aliases are references, not copies).
// Files are read through the bounded host reader (hal/file_reader.h). Host only. Never throws.
#pragma once
#include <stddef.h>

#include <string>

#include "xd/rtcore/status.h"
#include "xd/sim/occupancy_map.h"

namespace xd::sim {

constexpr size_t kMaxMapYamlBytes = size_t{1} << 20;
constexpr size_t kMaxMapImageBytes = size_t{64} << 20;  // a 2048 x 2048 P2 PGM fits

struct RosMapYaml {
  std::string image;
  double resolution_m = 0.0;
  double origin[3] = {0.0, 0.0, 0.0};  // x_m, y_m, yaw_rad
  OccupancyThresholds thresholds;
  std::string mode = "trinary";
};

// Parses and checks the YAML text. kCorrupt (not YAML, a missing or malformed key) or
// kUnsupported (yaw, raw mode) with *error = "<key>: <why>".
Status parse_ros_map_yaml(const char* text, size_t size, RosMapYaml* out, std::string* error);

// The grid from parsed YAML and a decoded image: classification, resolution and origin, and
// the geometry limits (map_geometry_error). kInvalidArgument with *error.
Status ros_map_from_image(const RosMapYaml& yaml, const GrayImage& image, OccupancyMap* out,
                          std::string* error);

// Reads yaml_path and its image. Any failure: its Status, *error = "<file>: <why>".
Status read_ros_map(const std::string& yaml_path, OccupancyMap* out, std::string* error);

}  // namespace xd::sim
