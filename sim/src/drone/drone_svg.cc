// Orthographic pictures of the bridge world.
#include "xd/sim/drone_svg.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <utility>

namespace xd::sim {
namespace {

struct P2 {
  float u, v;
};

// Picture coordinates (u right, v up) and depth (larger is nearer the viewer).
P2 project(Vec3 p, OrthoView view, float* depth) {
  switch (view) {
    case OrthoView::kTop:
      if (depth != nullptr) *depth = p.z;
      return {p.x, p.y};
    case OrthoView::kSide:
      if (depth != nullptr) *depth = -p.y;
      return {p.x, p.z};
    case OrthoView::kFront:
      break;
  }
  if (depth != nullptr) *depth = p.x;
  return {p.y, p.z};
}

float cross2(P2 o, P2 a, P2 b) { return (a.u - o.u) * (b.v - o.v) - (a.v - o.v) * (b.u - o.u); }

// Andrew's monotone chain on at most 8 points.
std::vector<P2> convex_hull(std::vector<P2> pts) {
  std::sort(pts.begin(), pts.end(), [](P2 a, P2 b) { return a.u < b.u || (a.u == b.u && a.v < b.v); });
  std::vector<P2> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

class Canvas {
 public:
  Canvas(float size_m, float ppm) : size_m_(size_m), ppm_(ppm) {}
  float x(P2 p) const { return kMargin + p.u * ppm_; }
  float y(P2 p) const { return kMargin + (size_m_ - p.v) * ppm_; }
  int width() const { return static_cast<int>(2 * kMargin + size_m_ * ppm_); }
  std::string points(const std::vector<P2>& pts) const {
    std::string s;
    char buf[48];
    for (const P2& p : pts) {
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", x(p), y(p));
      s += buf;
    }
    return s;
  }
  static constexpr float kMargin = 30.0f;

 private:
  float size_m_, ppm_;
};

void polyline(std::string* svg, const Canvas& c, const std::vector<Vec3>& path, OrthoView view, const char* style) {
  if (path.size() < 2) return;
  std::vector<P2> pts;
  for (const Vec3& p : path) pts.push_back(project(p, view, nullptr));
  *svg += "<polyline fill=\"none\" " + std::string(style) + " points=\"" + c.points(pts) + "\"/>\n";
}

}  // namespace

bool parse_ortho_view(const char* name, OrthoView* out) {
  if (name == nullptr) return false;
  for (OrthoView v : {OrthoView::kTop, OrthoView::kSide, OrthoView::kFront}) {
    if (std::strcmp(name, ortho_view_name(v)) == 0) {
      *out = v;
      return true;
    }
  }
  return false;
}

const char* ortho_view_name(OrthoView view) {
  switch (view) {
    case OrthoView::kTop: return "top";
    case OrthoView::kSide: return "side";
    case OrthoView::kFront: return "front";
  }
  return "?";
}

std::string render_drone_svg(const Bridge& bridge, const DroneScene& scene, OrthoView view) {
  const float size = bridge.params.world_size_m;
  const Canvas c(size, scene.pixels_per_m);
  const int w = c.width(), h = c.width() + 24;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\">\n"
                "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                w, h, w, h);
  std::string svg = buf;
  std::snprintf(buf, sizeof buf, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"#999\"/>\n",
                Canvas::kMargin, Canvas::kMargin, size * scene.pixels_per_m, size * scene.pixels_per_m);
  svg += buf;
  // Parts far to near, so that nearer parts cover farther ones.
  std::vector<std::pair<float, size_t>> order;
  for (size_t k = 0; k < bridge.parts.size(); ++k) {
    float depth = 0.0f;
    project(bridge.parts[k].center, view, &depth);
    order.push_back({depth, k});
  }
  std::sort(order.begin(), order.end());
  for (const auto& [depth, k] : order) {
    std::vector<P2> pts;
    for (const Vec3& corner : bridge.parts[k].corners()) pts.push_back(project(corner, view, nullptr));
    svg += "<polygon fill=\"#c8c8c8\" fill-opacity=\"0.85\" stroke=\"#555\" stroke-width=\"0.8\" points=\"" +
           c.points(convex_hull(pts)) + "\"/>\n";
  }
  for (const auto& t : scene.trajectories) polyline(&svg, c, t, view, "stroke=\"#6a8fb5\" stroke-width=\"0.6\" stroke-opacity=\"0.5\"");
  polyline(&svg, c, scene.tour, view, "stroke=\"#1f4fd1\" stroke-width=\"1.6\" stroke-dasharray=\"6,3\"");
  polyline(&svg, c, scene.flown, view, "stroke=\"#e07000\" stroke-width=\"1.6\"");
  for (const Vec3& p : scene.viewpoints) {
    const P2 q = project(p, view, nullptr);
    std::snprintf(buf, sizeof buf, "<rect x=\"%.1f\" y=\"%.1f\" width=\"5\" height=\"5\" fill=\"black\"/>\n", c.x(q) - 2.5f,
                  c.y(q) - 2.5f);
    svg += buf;
  }
  for (size_t i = 0; i < scene.pois.size(); ++i) {
    const bool seen = i < scene.poi_seen.size() && scene.poi_seen[i] != 0;
    const P2 q = project(scene.pois[i], view, nullptr);
    std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"%s\" stroke=\"black\" stroke-width=\"0.5\"/>\n",
                  c.x(q), c.y(q), seen ? "#2ca02c" : "#d62728");
    svg += buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%.1f\" y=\"%d\" font-family=\"sans-serif\" font-size=\"14\">%s (%s view, %.0f m box)</text>\n",
                Canvas::kMargin, h - 8, scene.title.c_str(), ortho_view_name(view), size);
  svg += buf;
  svg += "</svg>\n";
  return svg;
}

}  // namespace xd::sim
