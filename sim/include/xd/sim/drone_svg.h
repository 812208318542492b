// Orthographic SVG views of the drone world: the bridge parts (each the convex outline of its
// projected corners, drawn far to near), POIs (green seen, red unseen), a tour (dashed), a
// flown path (solid) and optional dataset trajectories (thin). Host-only; PNG through
// svg_to_png (svg_plot.h), as the maze pictures.
#pragma once
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/sim/bridge.h"
#include "xd/sim/vec3.h"

namespace xd::sim {

enum class OrthoView : uint8_t {
  kTop = 0,    // looking down -z: x right, y up
  kSide = 1,   // looking along +y: x right, z up
  kFront = 2,  // looking along -x: y right, z up
};
bool parse_ortho_view(const char* name, OrthoView* out);
const char* ortho_view_name(OrthoView view);

struct DroneScene {
  std::string title;
  std::vector<Vec3> pois;
  std::vector<uint8_t> poi_seen;  // per POI; missing entries count as unseen
  std::vector<Vec3> tour;         // the planned closed walk (dashed)
  std::vector<Vec3> flown;        // an executed path (solid)
  std::vector<std::vector<Vec3>> trajectories;  // dataset paths (thin, grey-blue)
  std::vector<Vec3> viewpoints;   // tour stops (small black squares)
  float pixels_per_m = 48.0f;
};

std::string render_drone_svg(const Bridge& bridge, const DroneScene& scene, OrthoView view);

}  // namespace xd::sim
