// xdtool survey: drone inspection missions flown end to end on a drone pack, over POI counts,
// start positions and seeds (tools/inspect/include/xd/inspect/survey.h says what one run does).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "xd/host/cli.h"
#include "xd/inspect/inputs.h"
#include "xd/inspect/output_file.h"
#include "xd/inspect/survey.h"
#include "xd/sim/drone_world.h"

namespace xd::tool {
namespace {

// Start positions: free of the bridge of every seed (the piers and deck stay in the middle
// band of the box; these are near its corners, 1 m above the ground or below the top).
const sim::Vec3 kStarts[] = {{1.0f, 1.0f, 1.0f}, {9.0f, 9.0f, 1.0f}, {1.0f, 9.0f, 8.0f},
                             {9.0f, 1.0f, 8.0f}, {5.0f, 1.0f, 1.0f}, {5.0f, 9.0f, 8.0f}};
constexpr uint32_t kMaxStarts = sizeof kStarts / sizeof kStarts[0];

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())) - 1)];
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }
// No plan calls (--method graph): null, not a 0 ms percentile.
nlohmann::json p99_or_null(const std::vector<double>& v) {
  return v.empty() ? nlohmann::json() : nlohmann::json(percentile(v, 0.99));
}

}  // namespace

int run_survey(int argc, char** argv) {
  CLI::App app(
      "Flies drone inspection missions on a drone pack: POIs on the bridge, CGAL viewpoints over the pack's\n"
      "graph, the onboard covering tour, timed waypoints, receding-horizon guided diffusion (or the\n"
      "interpolated waypoints), PID tracking in the drone world, coverage by line of sight.",
      "survey");
  std::string pack, json_path, svg_prefix, method_name = "xdiffuser", pois_list = "4,8,16,32,64,128",
                                           precision = "int8";
  uint32_t starts = 3, seeds = 3, bridge_seed = 1, budget_ms = 1000, rounds = 2000, segments = 3,
           execute_steps = 104, hover_steps = 40, dwell_steps = 20;
  double milp_timeout_s = 0.0;
  float guidance = 0.8f, clearance_m = 0.35f, plan_radius_m = 1.0f, feed_forward = 1.0f,
        guidance_radius = 16.0f;
  uint32_t waypoint_interval = 8;
  app.add_option("--pack", pack, "drone planner pack (e.g. packs/drone-bridge.xdp)")->required();
  app.add_option("--pois", pois_list, "POI counts n, comma-separated, each 1..128 and each once")
      ->capture_default_str();
  app.add_option("--starts", starts, "start positions per n")
      ->transform(cli::integer(1, kMaxStarts))
      ->capture_default_str();
  app.add_option("--seeds", seeds, "POI / noise seeds per start")
      ->transform(cli::integer(1, 100))
      ->capture_default_str();
  app.add_option("--method", method_name, "xdiffuser | graph")
      ->check(CLI::IsMember({"xdiffuser", "graph"}))
      ->capture_default_str();
  app.add_option("--precision", precision,
                 "int8 | float (float needs a pack exported with --float-weights; refused otherwise)")
      ->check(CLI::IsMember({"int8", "float"}))
      ->capture_default_str();
  app.add_option("--milp-timeout-s", milp_timeout_s, "CBC flow MILP per run, 0 = off")
      ->transform(cli::real(0.0, 3600.0))
      ->capture_default_str();
  CLI::Option* bridge_seed_option =
      app.add_option("--bridge-seed", bridge_seed, "the bridge (default: the pack's; another one is refused)")
          ->transform(cli::integer(1, 1000000));
  app.add_option("--budget-ms", budget_ms, "onboard tour job budget: viewpoint insertion and tour")
      ->transform(cli::integer(1, 600000))
      ->capture_default_str();
  app.add_option("--rounds", rounds, "tour ruin-and-recreate rounds cap")
      ->transform(cli::integer(0, 10000000))
      ->capture_default_str();
  app.add_option("--segments", segments, "K per receding-horizon window")
      ->transform(cli::integer(1, 8))
      ->capture_default_str();
  app.add_option("--execute-steps", execute_steps, "env steps flown of each window's plan")
      ->transform(cli::integer(1, 1000))
      ->capture_default_str();
  app.add_option("--hover-steps", hover_steps, "env steps flown after the tour's end")
      ->transform(cli::integer(0, 10000))
      ->capture_default_str();
  app.add_option("--dwell-steps", dwell_steps, "env steps held at every tour stop")
      ->transform(cli::integer(0, 1000))
      ->capture_default_str();
  app.add_option("--clearance-m", clearance_m,
                 "free space a viewpoint vertex needs around it (host mesh check)")
      ->transform(cli::real(0.0, 2.0))
      ->capture_default_str();
  app.add_option("--plan-radius-m", plan_radius_m, "viewpoint radius the tour plans with (coverage: 1 m)")
      ->transform(cli::real(0.1, 1.0))
      ->capture_default_str();
  app.add_option("--feed-forward", feed_forward, "weight of the reference acceleration in the tracker")
      ->transform(cli::real(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--waypoint-interval", waypoint_interval,
                 "env steps between guidance waypoints along the tour")
      ->transform(cli::integer(1, 104))
      ->capture_default_str();
  app.add_option("--guidance-radius", guidance_radius,
                 "half-width of each waypoint's guidance window (env steps)")
      ->transform(cli::real(1.0, 1024.0))
      ->capture_default_str();
  app.add_option("--guidance", guidance, "waypoint guidance eta")
      ->transform(cli::real(0.0, 1.0))
      ->capture_default_str();
  float route_clearance_m = inspect::SurveyParams{}.route_clearance_m;
  app.add_option("--route-clearance-m", route_clearance_m,
                 "route blocks for graph edges and the plans' check against the parts at this centre "
                 "clearance (0: neither)")
      ->transform(cli::real(0.0, 1.0))
      ->capture_default_str();
  uint32_t viewpoints_per_poi = inspect::SurveyParams{}.viewpoints_per_poi;
  app.add_option(
         "--viewpoints-per-poi", viewpoints_per_poi,
         "viewpoints sampled around each POI and inserted into the graph onboard (0: graph vertices only)")
      ->transform(cli::integer(0, 16))
      ->capture_default_str();
  float viewpoint_robust_m = inspect::SurveyParams{}.viewpoint_robust_offset_m;
  app.add_option("--viewpoint-robust-m", viewpoint_robust_m,
                 "a viewpoint must see its POI from this far around it along the axes too (0: itself only)")
      ->transform(cli::real(0.0, 0.99))
      ->capture_default_str();
  float dwell_reach_m = inspect::SurveyParams{}.dwell_reach_m;
  app.add_option("--dwell-reach-m", dwell_reach_m,
                 "a denoised window must pass this close to each viewpoint it dwells at, or the tour's "
                 "interpolation is flown (0: no check)")
      ->transform(cli::real(0.0, 10.0))
      ->capture_default_str();
  float reference_accel = inspect::SurveyParams{}.reference_accel_mps2;
  app.add_option("--reference-accel-mps2", reference_accel,
                 "the tour's speed profile: acceleration along the path (0: the nominal times, linear)")
      ->transform(cli::real(0.0, 3.0))
      ->capture_default_str();
  float corner_speed_change = inspect::SurveyParams{}.corner_speed_change_mps;
  app.add_option("--corner-speed-change-mps", corner_speed_change,
                 "the tour's speed profile: velocity change allowed at a corner")
      ->transform(cli::real(0.01, 8.0))
      ->capture_default_str();
  float max_speed = inspect::SurveyParams{}.max_speed_mps;
  app.add_option("--max-speed-mps", max_speed, "the tour's speed profile: cruise cap")
      ->transform(cli::real(0.1, 8.0))
      ->capture_default_str();
  uint32_t velocity_window = inspect::SurveyParams{}.velocity_window_env_steps;
  app.add_option("--velocity-window-steps", velocity_window,
                 "the velocity setpoint: the reference's step velocities averaged over this many env steps "
                 "(0: the next step's)")
      ->transform(cli::integer(0, 64))
      ->capture_default_str();
  app.add_option("--json", json_path, "write the results here (created first, written atomically at the end)")
      ->required();
  app.add_option("--svg", svg_prefix,
                 "pictures of the first run of each n: PREFIX_n<N>_top/_side, PREFIX_coverage");
  int exit_code = 0;
  if (!cli::parse(app, argc, argv, &exit_code)) return exit_code;
  std::vector<uint32_t> ns;
  std::string error;
  if (!inspect::parse_count_list(pois_list, 1, 128, &ns, &error)) {
    std::fprintf(stderr, "survey: --pois: %s\n", error.c_str());
    return 2;
  }
  // The output first: a bad path fails now, not after every mission has been flown.
  inspect::AtomicOutputFile json_file;
  if (!json_file.open(json_path, &error)) {
    std::fprintf(stderr, "survey: --json %s\n", error.c_str());
    return 1;
  }
  if (!svg_prefix.empty()) {  // the pictures' directory too (a writability check only)
    inspect::AtomicOutputFile probe;
    if (!probe.open(svg_prefix + "_coverage.svg", &error)) {
      std::fprintf(stderr, "survey: --svg %s\n", error.c_str());
      return 1;
    }
  }
  std::unique_ptr<inspect::SurveyContext> context = inspect::SurveyContext::open(
      pack, bridge_seed_option->count() > 0 ? std::optional<uint64_t>(bridge_seed) : std::nullopt, &error);
  if (!context) {
    std::fprintf(stderr, "survey: %s\n", error.c_str());
    return 1;
  }
  if (precision == "float" && !context->has_float_networks()) {
    std::fprintf(
        stderr,
        "survey: --precision float: %s has int8 weights only (export the pack with --float-weights)\n",
        pack.c_str());
    return 1;
  }
  std::printf("survey: pack %s (%u graph vertices, pace %.3f env steps per TDR unit), method %s\n",
              context->env(), context->graph_vertices(), context->pace_env_steps_per_tdr(),
              method_name.c_str());
  const inspect::SurveyMethod method =
      method_name == "graph" ? inspect::SurveyMethod::kGraph : inspect::SurveyMethod::kXDiffuser;
  nlohmann::json per_n = nlohmann::json::object(), runs_json = nlohmann::json::array();
  std::vector<double> all_coverage, all_contact;
  uint64_t heap_total = 0;
  std::vector<inspect::SurveyResult> first_runs;
  for (uint32_t n : ns) {
    std::vector<double> coverage, contact, longest, tour_ms, plan_ms, tour_cost, milp_cost, milp_gap, hk_gap,
        mission_s;
    for (uint32_t s = 0; s < starts; ++s) {
      for (uint32_t k = 1; k <= seeds; ++k) {
        inspect::SurveyParams p;
        p.method = method;
        p.pois = n;
        p.poi_seed = k;
        p.plan_seed = k;
        p.start_m = kStarts[s];
        p.tour_budget_ms = budget_ms;
        p.tour_rounds = rounds;
        p.window_segments = segments;
        p.execute_env_steps = execute_steps;
        p.hover_env_steps = hover_steps;
        p.dwell_env_steps = dwell_steps;
        p.plan_observe_radius_m = plan_radius_m;
        p.viewpoint_clearance_m = clearance_m;
        p.route_clearance_m = route_clearance_m;
        p.viewpoints_per_poi = viewpoints_per_poi;
        p.viewpoint_robust_offset_m = viewpoint_robust_m;
        p.dwell_reach_m = dwell_reach_m;
        p.feed_forward = feed_forward;
        p.reference_accel_mps2 = reference_accel;
        p.corner_speed_change_mps = corner_speed_change;
        p.max_speed_mps = max_speed;
        p.velocity_window_env_steps = velocity_window;
        p.waypoint_interval_env_steps = waypoint_interval;
        p.guidance_radius_env_steps = guidance_radius;
        p.guidance = guidance;
        p.float_networks = precision == "float";
        p.milp_timeout_s = milp_timeout_s;
        inspect::SurveyResult r;
        if (!context->run(p, &r, &error)) {
          std::fprintf(stderr, "survey: n %u start %u seed %u: %s\n", n, s, k, error.c_str());
          return 1;
        }
        coverage.push_back(r.coverage);
        contact.push_back(r.contact_s);
        longest.push_back(r.longest_contact_s);
        tour_ms.push_back(r.tour_ms);
        plan_ms.insert(plan_ms.end(), r.plan_ms.begin(), r.plan_ms.end());
        tour_cost.push_back(r.tour_cost);
        mission_s.push_back(r.mission_s);
        if (std::isfinite(r.milp_cost)) milp_cost.push_back(r.milp_cost);
        if (std::isfinite(r.milp_gap)) milp_gap.push_back(r.milp_gap);
        if (std::isfinite(r.held_karp_cost) && r.held_karp_cost > 0) {
          hk_gap.push_back((r.tour_cost - r.held_karp_cost) / r.held_karp_cost);
        }
        heap_total += r.heap_allocations;
        std::printf(
            "  n %3u start %u seed %u: coverage %5.1f %% (tour sees %.1f %%, %u POIs without a viewpoint), "
            "contact %.2f s (longest %.2f s, "
            "%u entries, %u steps with the reference in contact), tracking %.2f m, mission %.1f s, tour %.2f "
            "(HK %s) in %.1f ms, %u windows (%u not "
            "exact, %u too close), effort %.1f, %u blocked edges, %u viewpoints inserted in %.1f ms, plan "
            "p99 %.2f ms\n",
            n, s, k, 100.0 * r.coverage, 100.0 * r.tour_covered_fraction, r.pois_without_viewpoint,
            r.contact_s, r.longest_contact_s, r.collisions, r.contact_steps_reference_in_contact,
            r.tracking_error_mean_m, r.mission_s, r.tour_cost,
            std::isfinite(r.held_karp_cost) ? std::to_string(r.held_karp_cost).c_str() : "-", r.tour_ms,
            r.windows, r.windows_not_exact, r.windows_too_close, r.control_effort, r.blocked_edges,
            r.viewpoints, r.insert_ms, percentile(r.plan_ms, 0.99));
        runs_json.push_back({{"n", n},
                             {"start", {kStarts[s].x, kStarts[s].y, kStarts[s].z}},
                             {"seed", k},
                             {"coverage", r.coverage},
                             {"pois_without_viewpoint", r.pois_without_viewpoint},
                             {"tour_covered_fraction", r.tour_covered_fraction},
                             {"contact_s", r.contact_s},
                             {"longest_contact_s", r.longest_contact_s},
                             {"collisions", r.collisions},
                             {"contact_steps_reference_in_contact", r.contact_steps_reference_in_contact},
                             {"max_penetration_m", r.max_penetration_m},
                             {"mission_s", r.mission_s},
                             {"full_coverage_s", number_or_null(r.full_coverage_s)},
                             {"tracking_error_mean_m", r.tracking_error_mean_m},
                             {"control_effort", r.control_effort},
                             {"blocked_edges", r.blocked_edges},
                             {"viewpoints", r.viewpoints},
                             {"viewpoint_links", r.viewpoint_links},
                             {"viewpoint_links_too_close", r.viewpoint_links_too_close},
                             {"insert_ms", r.insert_ms},
                             {"windows_too_close", r.windows_too_close},
                             {"windows_missing_dwell", r.windows_missing_dwell},
                             {"tour_cost", r.tour_cost},
                             {"tour_ms", r.tour_ms},
                             {"held_karp_cost", number_or_null(r.held_karp_cost)},
                             {"milp_cost", number_or_null(r.milp_cost)},
                             {"milp_bound", number_or_null(r.milp_bound)},
                             {"milp_gap", number_or_null(r.milp_gap)},
                             {"milp_optimal", r.milp_optimal},
                             {"root_vertex", r.root_vertex},
                             {"windows", r.windows},
                             {"windows_not_exact", r.windows_not_exact},
                             {"plan_ms_p99", p99_or_null(r.plan_ms)},
                             {"heap_allocations", r.heap_allocations}});
        if (s == 0 && k == 1) first_runs.push_back(std::move(r));
      }
    }
    all_coverage.insert(all_coverage.end(), coverage.begin(), coverage.end());
    all_contact.insert(all_contact.end(), contact.begin(), contact.end());
    per_n[std::to_string(n)] = {
        {"runs", coverage.size()},
        {"coverage_mean", mean(coverage)},
        {"coverage_min", *std::min_element(coverage.begin(), coverage.end())},
        {"contact_s_max", *std::max_element(contact.begin(), contact.end())},
        {"longest_contact_s_max", *std::max_element(longest.begin(), longest.end())},
        {"mission_s_mean", mean(mission_s)},
        {"tour_ms_p99", percentile(tour_ms, 0.99)},
        {"plan_ms_p99", p99_or_null(plan_ms)},
        {"tour_cost", mean(tour_cost)},
        {"milp_cost", milp_cost.empty() ? nlohmann::json() : nlohmann::json(mean(milp_cost))},
        {"milp_gap", milp_gap.empty() ? nlohmann::json() : nlohmann::json(mean(milp_gap))},
        {"held_karp_gap_mean", hk_gap.empty() ? nlohmann::json() : nlohmann::json(mean(hk_gap))}};
    std::printf(
        "n %3u: coverage %.1f %% mean over %zu runs, contact max %.2f s, tour p99 %.1f ms, plan p99 %.2f "
        "ms\n",
        n, 100.0 * mean(coverage), coverage.size(), *std::max_element(contact.begin(), contact.end()),
        percentile(tour_ms, 0.99), percentile(plan_ms, 0.99));
  }
  nlohmann::json out = {{"command", "survey"},
                        {"pack", context->env()},
                        {"method", method_name},
                        {"precision", precision},
                        {"pois", ns},
                        {"starts", starts},
                        {"seeds", seeds},
                        {"segments", segments},
                        {"execute_steps", execute_steps},
                        {"dwell_steps", dwell_steps},
                        {"guidance", guidance},
                        {"route_clearance_m", route_clearance_m},
                        {"viewpoints_per_poi", viewpoints_per_poi},
                        {"viewpoint_robust_m", viewpoint_robust_m},
                        {"dwell_reach_m", dwell_reach_m},
                        {"coverage_mean", mean(all_coverage)},
                        {"contact_s_max", *std::max_element(all_contact.begin(), all_contact.end())},
                        {"heap_allocations_after_configure", heap_total},
                        {"per_n", per_n},
                        {"runs", runs_json}};
  if (!json_file.commit(out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n", &error)) {
    std::fprintf(stderr, "survey: --json %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "survey: coverage %.2f %% mean over %zu runs, contact max %.2f s, heap after configure %llu; wrote "
      "%s\n",
      100.0 * mean(all_coverage), all_coverage.size(),
      *std::max_element(all_contact.begin(), all_contact.end()), static_cast<unsigned long long>(heap_total),
      json_path.c_str());
  if (!svg_prefix.empty()) {
    std::vector<const inspect::SurveyResult*> plotted;
    std::vector<std::string> labels;
    for (size_t i = 0; i < first_runs.size(); ++i) {
      const inspect::SurveyResult& r = first_runs[i];
      char title[200];
      std::snprintf(title, sizeof title, "%s, %u POIs: coverage %.1f %%, tour %.1f, contact %.2f s",
                    method_name.c_str(), r.pois, 100.0 * r.coverage, r.tour_cost, r.contact_s);
      const std::string base = svg_prefix + "_n" + std::to_string(r.pois);
      if (!inspect::write_survey_pictures(*context, r, title, base, &error)) {
        std::fprintf(stderr, "survey: %s\n", error.c_str());
        return 1;
      }
      plotted.push_back(&r);
      labels.push_back(std::to_string(r.pois) + " POIs (" +
                       std::to_string(static_cast<int>(100.0 * r.coverage + 0.5)) + " %)");
      std::printf("wrote %s_top.svg, %s_side.svg\n", base.c_str(), base.c_str());
    }
    if (!inspect::write_coverage_plot(plotted, labels, sim::DroneParams{}.dt_s,
                                      "POI coverage over time (" + method_name + ", start 0, seed 1)",
                                      svg_prefix, &error)) {
      std::fprintf(stderr, "survey: %s\n", error.c_str());
      return 1;
    }
    std::printf("wrote %s_coverage.svg\n", svg_prefix.c_str());
  }
  return 0;
}

}  // namespace xd::tool
