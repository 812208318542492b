#include <string.h>

#include <memory>

#include "cli.h"
#include "drone_core.h"
#include "drone_link_backend.h"
#include "drone_thread.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xdiffuserd_run.h"

namespace xd::targets {

int run_drone(const DaemonSettings& st, ByteSpan pack) {
  hal::PosixClock clock;
  StdoutLog log("xdiffuserd");
  planners::PlannerConfig planner_config;
  planner_config.max_candidates = 1;
  planner_config.max_segments = 8;
  SizedPlanner<planners::Planner> sized;
  if (!sized.configure(pack, planner_config, &clock, st.pack_path.c_str())) return 2;
  planners::Planner& planner = sized.planner;
  const planners::PackMeta& meta = planner.pack().meta();
  if (meta.state_dim != planners::kFlightStateDim) {
    fprintf(stderr,
            "xdiffuserd: %s has %u-D states; --mission needs a drone pack (6-D: position, velocity)\n",
            st.pack_path.c_str(), meta.state_dim);
    return 2;
  }
  std::vector<uint8_t> mission_bytes;
  const std::string read_error = host::read_whole_file(st.mission_path.c_str(), 1u << 24, &mission_bytes);
  if (!read_error.empty()) {
    fprintf(stderr, "xdiffuserd: cannot read the mission: %s\n", read_error.c_str());
    return 2;
  }
  std::vector<uint32_t> mission_words((mission_bytes.size() + 3) / 4);
  memcpy(mission_words.data(), mission_bytes.data(), mission_bytes.size());
  planners::InspectionMission mission;
  const char* why = nullptr;
  const Status s = planners::open_inspection_mission(
      ByteSpan(reinterpret_cast<const uint8_t*>(mission_words.data()), mission_bytes.size()), &mission, &why);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: mission %s refused: %s (%s)\n", st.mission_path.c_str(), status_name(s),
            why);
    return 2;
  }
  // Before the CAN link opens: a mission for another graph is the operator's error to see first.
  const planners::GraphView& graph = planner.pack().graph();
  if (mission.vertex_count != graph.vertex_count ||
      mission.graph_fingerprint != planners::graph_fingerprint(planners::CostGraph::of(graph))) {
    fprintf(stderr,
            "xdiffuserd: mission %s is for another graph than %s's (build it with xdtool mission --pack)\n",
            st.mission_path.c_str(), st.pack_path.c_str());
    return 2;
  }
  const planners::TourLimits tour_limits = drone_tour_limits(graph, mission);
  HeapArena solver_memory(planners::CoveringTourSolver::arena_bytes(tour_limits));
  planners::CoveringTourSolver solver;
  if (!start_step_ok(solver.configure(tour_limits, *solver_memory.get()), "tour solver configure failed"))
    return 2;
  DronePlanners planners{&planner, &solver, mission.groups, planners::TourOptions{}, Span<const uint8_t>()};
  planners.tour_options.perturbation_rounds = st.tour_rounds;
  if (mission.blocked_edge_count != 0) {
    if (mission.blocked_edge_count != planner.pack().graph().neighbors.size()) {
      fprintf(stderr, "xdiffuserd: mission %s: its route blocks are not for this pack's graph\n",
              st.mission_path.c_str());
      return 2;
    }
    planners.blocked_edges = mission.blocked_edges;
  }
  // The mission's viewpoints join the pack graph in every tour job (drone_worker.h), in an arena
  // sized here by a dry run of the insertion's configure for this mission's count and link k.
  planners::ViewpointGraph mission_graph;
  std::unique_ptr<HeapArena> mission_graph_memory;
  if (mission.viewpoint_count > 0) {
    const planners::ViewpointGraphLimits vg_limits = drone_viewpoint_limits(mission);
    size_t vg_bytes = 0;
    Status vs = host::dry_run_arena_bytes(
        [&](Arena& a) {
          planners::ViewpointGraph dry_run;
          return dry_run.configure(graph, vg_limits, a);
        },
        &vg_bytes);
    if (vs == Status::kOk) {
      mission_graph_memory = std::make_unique<HeapArena>(vg_bytes);
      vs = mission_graph.configure(graph, vg_limits, *mission_graph_memory->get());
    }
    if (vs != Status::kOk) {
      fprintf(stderr,
              "xdiffuserd: mission %s: its %u viewpoints (%u links each) do not fit the graph's insertion "
              "arena (%zu bytes): %s\n",
              st.mission_path.c_str(), mission.viewpoint_count, mission.viewpoint_link_k, vg_bytes,
              status_name(vs));
      return 2;
    }
    planners.mission = &mission;
    planners.mission_graph = &mission_graph;
  }

  const bool tour_only = st.method == planners::Method::kGraphOnly;
  DroneDaemonConfig config;
  config.mission_id = st.mission_id;
  config.follow_tour_only = tour_only;
  config.tour_budget_us = st.tour_budget_ms * 1000;
  config.plan_deadline_us = st.deadline_ms * 1000;
  config.resume_after_us = st.resume_ms * 1000;
  config.safe_stop_bound_us = st.safe_stop_bound_us();
  config.coverage_radius_m = st.coverage_radius_m;
  config.velocity_window_env_steps = st.velocity_window_env_steps;
  config.dwell_reach_m = st.dwell_reach_m;
  config.flight.pace_env_steps_per_tdr =
      meta.env_steps_per_tdr_unit > 0.0f ? meta.env_steps_per_tdr_unit : 1.0f;
  // The survey's settings (tools/inspect/survey.h): guidance 0.8, radius 16 env steps, int8.
  config.request.guidance_scale = 0.8f;
  config.request.guidance_radius_env_steps = 16.0f;
  config.request.ddim_steps = st.ddim_steps;
  config.request.seed = 1;
  DroneLinkBackend links;
  const int link_rc = links.open(st);
  if (link_rc != 0) return link_rc;
  ThreadDroneWorker worker;
  if (!start_step_ok(worker.start(&planners, &clock), "cannot start the planner thread")) return 2;
  HeapArena core_memory(DroneCore::arena_bytes(planner, mission, config));
  DroneCore core;
  if (!start_step_ok(core.configure(links.mission(), links.vehicle(), &worker, &planner, &mission, &clock,
                                    config, &log, core_memory.get()),
                     "drone core configure failed")) {
    return 2;
  }
  char detail[400];
  char link_text[160];
  links.describe(link_text, sizeof(link_text));
  snprintf(detail, sizeof(detail),
           "%s pack=%s env=%s mission=%s mission_id=%u pois=%u viewpoints=%u method=%s tour_budget_ms=%llu "
           "plan_deadline_ms=%llu stop_bound_ms=%llu",
           link_text, st.pack_path.c_str(), meta.env, st.mission_path.c_str(), st.mission_id,
           mission.poi_count, mission.viewpoint_count, tour_only ? "graph" : "xdiffuser",
           static_cast<unsigned long long>(st.tour_budget_ms),
           static_cast<unsigned long long>(st.deadline_ms),
           static_cast<unsigned long long>(st.state_ms + st.loop_ms));
  log.on_event(clock.now_us(), "ready", detail);

  // ---- real-time loop: no heap from here on ----
  const uint64_t max_loop_gap_us = run_loop(
      clock, st.loop_ms, st.run_for_s, [](void* c) { (void)static_cast<DroneCore*>(c)->step(); }, &core);
  worker.stop();

  const DroneDaemonStats& ds = core.stats();
  snprintf(
      detail, sizeof(detail),
      "tours=%u tour_cost=%.2f tour_ms=%.1f insert_ms=%.1f viewpoints=%u windows=%u windows_not_exact=%u "
      "plans_discarded=%u overruns=%u reference_waits=%u max_plan_ms=%.1f",
      ds.tours, static_cast<double>(ds.tour_cost), static_cast<double>(ds.tour_us) / 1000.0,
      static_cast<double>(ds.insert_us) / 1000.0, ds.viewpoints, ds.windows, ds.windows_not_exact,
      ds.plans_discarded, ds.overruns, ds.reference_waits, static_cast<double>(ds.max_plan_us) / 1000.0);
  log.on_event(clock.now_us(), "plan_stats", detail);
  snprintf(detail, sizeof(detail),
           "reached=%u covered=%u pois=%u mission_s=%.2f safe_stops=%u resumes=%u max_stop_latency_ms=%.1f "
           "stop_bound_violations=%u commands=%u rejected=%u max_loop_gap_ms=%.1f",
           ds.missions_reached, ds.pois_covered, ds.pois_total, static_cast<double>(ds.mission_s),
           ds.safe_stops, ds.resumes, static_cast<double>(ds.max_stop_latency_us) / 1000.0,
           ds.stop_bound_violations, ds.commands, ds.rejected_commands,
           static_cast<double>(max_loop_gap_us) / 1000.0);
  log.on_event(clock.now_us(), "stats", detail);
  snprintf(detail, sizeof(detail), "setpoints=%u status=%u tx_failures=%u", ds.setpoints_sent, ds.status_sent,
           ds.tx_failures);
  log.on_event(clock.now_us(), "tx_stats", detail);
  links.log_stats(&log, clock);
  return 0;
}

}  // namespace xd::targets
