// SVG pictures of a maze or a map: walls, dataset trajectories, a graph (vertices and edges), and
// planned versus executed paths with start and goal markers. y points up in the picture as
// in the maze. Host-only: builds the document as a string. PNG goes through rsvg-convert.
#pragma once
#include <stdint.h>

#include <string>
#include <utility>
#include <vector>

#include "xd/sim/maze_layout.h"
#include "xd/sim/vec2.h"

namespace xd::sim {

// kFootprint*: a vehicle's outline (pass the corners closed, first corner repeated), thin,
// blue driving forward and orange in reverse.
enum class PathStyle { kDataset, kPlanned, kExecuted, kFootprintForward, kFootprintReverse };

struct PlotPath {
  std::vector<Vec2> points;
  PathStyle style = PathStyle::kExecuted;
  std::string label;  // shown in the legend when not empty
};

struct PlotGraph {
  std::vector<Vec2> vertices;
  std::vector<std::pair<uint32_t, uint32_t>> edges;  // indices into vertices; bad ones are skipped
};

struct PlotScene {
  std::string title;
  std::vector<PlotPath> paths;
  PlotGraph graph;
  std::vector<std::pair<Vec2, Vec2>> start_goal;  // markers: green start, red goal
  float pixels_per_m = 12.0f;
};

// Draws the walls within the bounds of `walls` (a maze or an occupancy map) and the scene.
std::string render_svg(const WallMap& walls, const PlotScene& scene);
inline std::string render_svg(const MazeLayout& layout, const PlotScene& scene) {
  return render_svg(layout.wall_map(), scene);
}

// Runs `rsvg-convert` when it is on PATH. Returns false (and says why) when it is missing
// or fails; the SVG stays usable either way.
bool svg_to_png(const std::string& svg_path, const std::string& png_path, std::string* why);

}  // namespace xd::sim
