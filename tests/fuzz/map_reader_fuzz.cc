// Fuzzes the map readers (sim/occupancy_map.h and friends). The first byte picks the reader:
//   0: map_server YAML;  1: PGM decoder;  2: MovingAI .map;  3: PNG decoder (libpng is linked
//   as Debian builds it, not instrumented: the fuzzer steers our wrapper, not libpng's insides);
//   4: YAML + image together: bytes 1-2 are the YAML's length (little endian), then the YAML,
//      then the image (PGM or PNG); the grid is classified and turned into a world.
// Whatever is accepted must hold the readers' promises: sizes within the limits, a world whose
// spawn has the clearance, boxes covering exactly the blocked cells' area.
#include <stddef.h>
#include <stdint.h>

#include <cmath>
#include <string>

#include "xd/sim/map_image.h"
#include "xd/sim/movingai_map.h"
#include "xd/sim/occupancy_map.h"
#include "xd/sim/ros_map.h"

namespace {

constexpr float kClearance_m = 0.7f;

void check_world(const xd::sim::OccupancyMap& map) {
  if (static_cast<int64_t>(map.width) * map.height > xd::sim::kMaxMapCells) __builtin_trap();
  xd::sim::WallMap walls;
  std::string error;
  if (xd::sim::build_wall_map(map, kClearance_m, &walls, &error) != xd::Status::kOk) {
    if (error.empty()) __builtin_trap();  // every refusal says why
    return;
  }
  if (!(walls.distance_to_walls_m(walls.spawn()) >= kClearance_m)) __builtin_trap();
  size_t blocked = 0;
  for (xd::sim::MapCell c : map.cells) blocked += c != xd::sim::MapCell::kFree ? 1 : 0;
  double cells_area = 0;
  const std::vector<xd::sim::WallRect> boxes = xd::sim::merge_blocked_cells(map);
  for (const xd::sim::WallRect& b : boxes)
    cells_area += 4.0 * b.half_x_m * b.half_y_m / (map.resolution_m * map.resolution_m);
  if (std::fabs(cells_area - static_cast<double>(blocked)) > 1e-3 * (1.0 + blocked)) __builtin_trap();
}

void yaml_and_image(const uint8_t* data, size_t size) {
  if (size < 2) return;
  const size_t yaml_size = data[0] | (static_cast<size_t>(data[1]) << 8);
  if (yaml_size > size - 2) return;
  xd::sim::RosMapYaml yaml;
  std::string error;
  if (xd::sim::parse_ros_map_yaml(reinterpret_cast<const char*>(data + 2), yaml_size, &yaml, &error) !=
      xd::Status::kOk) {
    return;
  }
  xd::sim::GrayImage image;
  const uint8_t* img = data + 2 + yaml_size;
  if (xd::sim::decode_map_image(img, size - 2 - yaml_size, &image, &error) != xd::Status::kOk) return;
  xd::sim::OccupancyMap map;
  if (xd::sim::ros_map_from_image(yaml, image, &map, &error) != xd::Status::kOk) return;
  check_world(map);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t* rest = data + 1;
  const size_t n = size - 1;
  std::string error;
  switch (data[0] % 5) {
    case 0: {
      xd::sim::RosMapYaml yaml;
      if (xd::sim::parse_ros_map_yaml(reinterpret_cast<const char*>(rest), n, &yaml, &error) ==
          xd::Status::kOk) {
        if (!(yaml.resolution_m > 0.0) || !(yaml.thresholds.free < yaml.thresholds.occupied))
          __builtin_trap();
      }
      break;
    }
    case 1: {
      xd::sim::GrayImage image;
      if (xd::sim::decode_pgm(rest, n, &image, &error) == xd::Status::kOk) {
        if (image.pixels.size() != static_cast<size_t>(image.width) * image.height) __builtin_trap();
        xd::sim::RosMapYaml yaml;
        yaml.resolution_m = 0.25;
        xd::sim::OccupancyMap map;
        if (xd::sim::ros_map_from_image(yaml, image, &map, &error) == xd::Status::kOk) check_world(map);
      }
      break;
    }
    case 2: {
      xd::sim::OccupancyMap map;
      if (xd::sim::parse_movingai_map(reinterpret_cast<const char*>(rest), n, 1.0, &map, &error) ==
          xd::Status::kOk) {
        check_world(map);
      }
      break;
    }
    case 3: {
      xd::sim::GrayImage image;
      if (xd::sim::decode_png(rest, n, &image, &error) == xd::Status::kOk &&
          image.pixels.size() != static_cast<size_t>(image.width) * image.height) {
        __builtin_trap();
      }
      break;
    }
    default: yaml_and_image(rest, n); break;
  }
  return 0;
}
