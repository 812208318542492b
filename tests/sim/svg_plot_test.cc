// The SVG picture: one rect per wall, one polyline per path, graph edges, markers.
#include <gtest/gtest.h>

#include "xd/sim/svg_plot.h"

#include <limits>

namespace xd::sim {
namespace {

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(SvgPlot, DrawsWallsPathsGraphAndMarkers) {
  const MazeLayout& g = MazeLayout::get(MazeKind::kGiant);
  PlotScene scene;
  scene.title = "a <test> & more";
  scene.paths.push_back({{{0, 0}, {1, 1}}, PathStyle::kPlanned, "planned"});
  scene.paths.push_back({{{0, 0}, {2, 0}}, PathStyle::kExecuted, "executed"});
  scene.graph.vertices = {{0, 0}, {4, 0}, {8, 0}};
  scene.graph.edges = {{0, 1}, {1, 2}, {2, 9}};  // the last one is invalid and skipped
  scene.start_goal.push_back({{0, 0}, {8, 0}});
  const std::string svg = render_svg(g, scene);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(count(svg, "<rect "), g.walls().size() + 1);  // + background
  EXPECT_EQ(count(svg, "<polyline"), 2u);
  EXPECT_EQ(count(svg, "stroke-dasharray"), 2u);  // the planned path and its legend entry
  EXPECT_EQ(count(svg, "<line x1"), 2u + 2u);      // 2 valid edges + 2 legend swatches
  EXPECT_NE(svg.find("a &lt;test&gt; &amp; more"), std::string::npos);
  EXPECT_EQ(svg.find("<test>"), std::string::npos);
}

// (Before the fix: `plot` wrote inf into SVG coordinates.) A non-finite point breaks its path and
// never reaches the picture; non-finite vertices, edges and markers are left out.
TEST(SvgPlot, NoNonFiniteCoordinateReachesTheSvg) {
  const MazeLayout& g = MazeLayout::get(MazeKind::kMedium);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  PlotScene scene;
  scene.paths.push_back({{{0, 0}, {1, 1}, {inf, 2}, {2, 2}, {3, nan}, {3, 3}}, PathStyle::kExecuted, ""});
  scene.graph.vertices = {{0, 0}, {inf, 0}};
  scene.graph.edges = {{0, 1}};
  scene.start_goal.push_back({{nan, 0}, {8, 0}});
  const std::string svg = render_svg(g, scene);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(count(svg, "<polyline"), 3u);  // [0,0 1,1] [2,2] [3,3]
  EXPECT_EQ(count(svg, "<line x1"), 0u);
}

}  // namespace
}  // namespace xd::sim
