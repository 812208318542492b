// Pictures of a survey: the drone views (sim/drone_svg.h) and a coverage-over-time plot.
#include <math.h>

#include <algorithm>
#include <cstdio>

#include "xd/host/atomic_file.h"
#include "xd/inspect/survey.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/drone_svg.h"
#include "xd/sim/svg_plot.h"

namespace xd::inspect {

// Defined in survey.cc; the pictures only need the bridge.
const sim::Bridge& survey_bridge(const SurveyContext& context);

namespace {

bool write_svg_and_png(const std::string& svg, const std::string& base, std::string* error) {
  const std::string why_not = host::write_file_atomically(base + ".svg", svg);
  if (!why_not.empty()) {
    *error = why_not;
    return false;
  }
  std::string why;
  if (!sim::svg_to_png(base + ".svg", base + ".png", &why)) std::fprintf(stderr, "survey: %s\n", why.c_str());
  return true;
}

}  // namespace

bool write_survey_pictures(const SurveyContext& context, const SurveyResult& run, const std::string& title,
                           const std::string& base, std::string* error) {
  sim::DroneScene scene;
  scene.title = title;
  scene.pois = run.poi_positions;
  scene.poi_seen = run.poi_seen;
  scene.tour = run.tour_positions;
  scene.viewpoints = run.stop_positions;
  scene.flown = run.flown;
  const sim::Bridge& bridge = survey_bridge(context);
  return write_svg_and_png(sim::render_drone_svg(bridge, scene, sim::OrthoView::kTop), base + "_top",
                           error) &&
         write_svg_and_png(sim::render_drone_svg(bridge, scene, sim::OrthoView::kSide), base + "_side",
                           error);
}

bool write_coverage_plot(const std::vector<const SurveyResult*>& runs, const std::vector<std::string>& labels,
                         float dt_s, const std::string& title, const std::string& base, std::string* error) {
  static const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  constexpr double kW = 640, kH = 360, kLeft = 56, kRight = 16, kTop = 36, kBottom = 44;
  size_t longest = 1;
  for (const SurveyResult* r : runs) longest = std::max(longest, r->coverage_over_time.size());
  const double t_max = std::max(1.0, static_cast<double>(longest) * dt_s);
  auto x_of = [&](double t) { return kLeft + (kW - kLeft - kRight) * t / t_max; };
  auto y_of = [&](double c) { return kH - kBottom - (kH - kTop - kBottom) * c; };
  std::string svg;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" "
                "fill=\"white\"/>\n",
                kW, kH);
  svg += buf;
  std::snprintf(buf, sizeof buf, "<text x=\"%.0f\" y=\"22\" font-size=\"14\">", kLeft);
  svg += buf + title + "</text>\n";
  for (int k = 0; k <= 4; ++k) {  // y grid: 0, 25, ..., 100 %
    const double y = y_of(k / 4.0);
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%d %%</text>\n",
                  kLeft, y, kW - kRight, y, kLeft - 6, y + 4, 25 * k);
    svg += buf;
  }
  const double tick = t_max > 100 ? 20.0 : (t_max > 40 ? 10.0 : 5.0);
  for (double t = 0; t <= t_max + 1e-9; t += tick) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%.0f</text>\n",
                  x_of(t), kTop, x_of(t), kH - kBottom, x_of(t), kH - kBottom + 16, t);
    svg += buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">mission time (s)</text>\n",
                (kLeft + kW - kRight) / 2, kH - 8);
  svg += buf;
  for (size_t r = 0; r < runs.size(); ++r) {
    const std::vector<float>& c = runs[r]->coverage_over_time;
    const char* colour = kColours[r % (sizeof kColours / sizeof kColours[0])];
    svg += "<polyline fill=\"none\" stroke-width=\"1.6\" stroke=\"";
    svg += colour;
    svg += "\" points=\"";
    // One point per 0.25 s is plenty for the eye, and keeps the file small.
    const size_t stride = std::max<size_t>(1, static_cast<size_t>(0.25f / dt_s));
    for (size_t k = 0; k < c.size(); k += stride) {
      if (!isfinite(c[k])) continue;
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", x_of((k + 1) * dt_s), y_of(c[k]));
      svg += buf;
    }
    if (!c.empty()) {
      std::snprintf(buf, sizeof buf, "%.1f,%.1f", x_of(c.size() * dt_s), y_of(c.back()));
      svg += buf;
    }
    svg += "\"/>\n";
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" fill=\"%s\">", kW - kRight - 220,
                  y_of(0.0) - 10 - 16.0 * (runs.size() - 1 - r), colour);
    svg += buf + (r < labels.size() ? labels[r] : std::string()) + "</text>\n";
  }
  svg += "</svg>\n";
  return write_svg_and_png(svg, base + "_coverage", error);
}

}  // namespace xd::inspect
