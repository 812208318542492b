#include "xd/sim/svg_plot.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace xd::sim {
namespace {

std::string f1(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", v);
  return buf;
}

bool finite(Vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out.push_back(c);
  }
  return out;
}

// A colour per executed path so several agents or tasks stay apart; planned paths dashed.
const char* path_colour(size_t k) {
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#e377c2", "#8c564b"};
  return kColours[k % 8];
}

}  // namespace

std::string render_svg(const WallMap& layout, const PlotScene& scene) {
  const Vec2 lo = layout.min_corner(), hi = layout.max_corner();
  const float s = scene.pixels_per_m > 0 ? scene.pixels_per_m : 12.0f;
  const float margin = 10.0f, title_h = scene.title.empty() ? 0.0f : 22.0f;
  const float width = (hi.x - lo.x) * s + 2 * margin;
  const float height = (hi.y - lo.y) * s + 2 * margin + title_h;
  auto px = [&](float x) { return f1(margin + (x - lo.x) * s); };
  auto py = [&](float y) { return f1(title_h + margin + (hi.y - y) * s); };

  std::string o;
  o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + f1(width) + "\" height=\"" + f1(height) +
       "\" viewBox=\"0 0 " + f1(width) + " " + f1(height) + "\">\n";
  o += "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  if (!scene.title.empty()) {
    o += "<text x=\"" + f1(margin) + "\" y=\"16\" font-family=\"sans-serif\" font-size=\"14\">" +
         escape(scene.title) + "</text>\n";
  }
  o += "<g fill=\"#4a4a4a\">\n";
  for (const WallRect& w : layout.walls()) {
    // Boxes wholly outside the bounds (a map's closing frame) are not part of the picture.
    if (w.center.x + w.half_x_m <= lo.x || w.center.x - w.half_x_m >= hi.x ||
        w.center.y + w.half_y_m <= lo.y || w.center.y - w.half_y_m >= hi.y) {
      continue;
    }
    o += "<rect x=\"" + px(w.center.x - w.half_x_m) + "\" y=\"" + py(w.center.y + w.half_y_m) +
         "\" width=\"" + f1(2 * w.half_x_m * s) + "\" height=\"" + f1(2 * w.half_y_m * s) + "\"/>\n";
  }
  o += "</g>\n";

  if (!scene.graph.edges.empty() || !scene.graph.vertices.empty()) {
    o += "<g stroke=\"#f0a030\" stroke-width=\"0.6\" stroke-opacity=\"0.6\">\n";
    const size_t nv = scene.graph.vertices.size();
    for (const auto& e : scene.graph.edges) {
      if (e.first >= nv || e.second >= nv) continue;
      const Vec2 a = scene.graph.vertices[e.first], b = scene.graph.vertices[e.second];
      if (!finite(a) || !finite(b)) continue;
      o += "<line x1=\"" + px(a.x) + "\" y1=\"" + py(a.y) + "\" x2=\"" + px(b.x) + "\" y2=\"" + py(b.y) + "\"/>\n";
    }
    o += "</g>\n<g fill=\"#c06000\">\n";
    for (const Vec2& v : scene.graph.vertices) {
      if (finite(v)) o += "<circle cx=\"" + px(v.x) + "\" cy=\"" + py(v.y) + "\" r=\"1.5\"/>\n";
    }
    o += "</g>\n";
  }

  size_t coloured = 0;
  std::string legend;
  float legend_y = title_h + margin + 14;
  for (const PlotPath& p : scene.paths) {
    if (p.points.empty()) continue;
    std::string colour, extra;
    float stroke = 1.6f;
    switch (p.style) {
      case PathStyle::kDataset:
        colour = "#3070c0";
        stroke = 0.7f;
        extra = " stroke-opacity=\"0.35\"";
        break;
      case PathStyle::kPlanned:
        colour = path_colour(coloured);
        extra = " stroke-dasharray=\"5,3\"";
        break;
      case PathStyle::kExecuted:
        colour = path_colour(coloured++);
        break;
      case PathStyle::kFootprintForward:
        colour = "#2060a0";
        stroke = 0.9f;
        break;
      case PathStyle::kFootprintReverse:
        colour = "#e07000";
        stroke = 0.9f;
        break;
    }
    // One polyline per run of finite points: a NaN or inf breaks the line, never reaches the SVG.
    const std::string head = "<polyline fill=\"none\" stroke=\"" + colour + "\" stroke-width=\"" + f1(stroke) +
                             "\"" + extra + " stroke-linejoin=\"round\" points=\"";
    bool open = false;
    for (const Vec2& q : p.points) {
      if (!finite(q)) {
        if (open) o += "\"/>\n";
        open = false;
        continue;
      }
      if (!open) o += head;
      open = true;
      o += px(q.x) + "," + py(q.y) + " ";
    }
    if (open) o += "\"/>\n";
    if (!p.label.empty()) {
      legend += "<line x1=\"" + f1(width - 190) + "\" y1=\"" + f1(legend_y - 4) + "\" x2=\"" + f1(width - 170) +
                "\" y2=\"" + f1(legend_y - 4) + "\" stroke=\"" + colour + "\" stroke-width=\"2\"" + extra + "/>\n";
      legend += "<text x=\"" + f1(width - 165) + "\" y=\"" + f1(legend_y) +
                "\" font-family=\"sans-serif\" font-size=\"11\" fill=\"#202020\">" + escape(p.label) + "</text>\n";
      legend_y += 14;
    }
  }
  for (const auto& sg : scene.start_goal) {
    if (!finite(sg.first) || !finite(sg.second)) continue;
    o += "<circle cx=\"" + px(sg.first.x) + "\" cy=\"" + py(sg.first.y) + "\" r=\"" + f1(0.7 * s) +
         "\" fill=\"#2ca02c\" fill-opacity=\"0.8\"/>\n";
    o += "<circle cx=\"" + px(sg.second.x) + "\" cy=\"" + py(sg.second.y) + "\" r=\"" + f1(1.0 * s) +
         "\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\"/>\n";
  }
  o += legend;
  o += "</svg>\n";
  return o;
}

bool svg_to_png(const std::string& svg_path, const std::string& png_path, std::string* why) {
  if (std::system("command -v rsvg-convert >/dev/null 2>&1") != 0) {
    if (why != nullptr) *why = "rsvg-convert is not on PATH (Debian: librsvg2-bin); only the SVG was written";
    return false;
  }
  // Paths are quoted for the shell; a path containing a single quote is refused.
  if (svg_path.find('\'') != std::string::npos || png_path.find('\'') != std::string::npos) {
    if (why != nullptr) *why = "path contains a single quote";
    return false;
  }
  const std::string cmd = "rsvg-convert -o '" + png_path + "' '" + svg_path + "'";
  if (std::system(cmd.c_str()) != 0) {
    if (why != nullptr) *why = "rsvg-convert failed";
    return false;
  }
  return true;
}

}  // namespace xd::sim
