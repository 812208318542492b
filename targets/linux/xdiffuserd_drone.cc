#include "xdiffuserd_drone.h"

#include <stdio.h>
#include <string.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "cli.h"
#include "daemon_link.h"
#include "drone_core.h"
#include "drone_thread.h"
#include "log_line.h"
#include "xd/hal/arena_sizing.h"
#include "xd/hal/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"

namespace xd::targets {

int run_drone(const DroneRunSettings& st, ByteSpan pack) {
  hal::PosixClock clock;
  StdoutLog log("xdiffuserd");  // main() printed the clock line already

  // ---- configure (may allocate) ----
  planners::PlannerConfig planner_config;
  planner_config.max_candidates = 1;
  planner_config.max_segments = 8;
  // Arena sizes from a measuring dry run of configure (hal/arena_sizing.h), not the formula.
  size_t planner_bytes = 0;
  auto dry_run = std::make_unique<planners::Planner>();
  Status s = hal::dry_run_arena_bytes(
      [&](Arena& arena) { return dry_run->configure(pack, arena, planner_config, &clock); }, &planner_bytes);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: pack %s refused: %s\n", st.pack_path, status_name(s));
    return 2;
  }
  std::vector<std::max_align_t> planner_memory(planner_bytes / sizeof(std::max_align_t) + 1);
  Arena planner_arena(planner_memory.data(), planner_bytes);
  planners::Planner planner;
  s = planner.configure(pack, planner_arena, planner_config, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: planner configure failed: %s\n", status_name(s));
    return 2;
  }
  if (planner.pack().meta().state_dim != planners::kFlightStateDim) {
    fprintf(stderr,
            "xdiffuserd: %s has %u-D states; --mission needs a drone pack (6-D: position, velocity)\n",
            st.pack_path, planner.pack().meta().state_dim);
    return 2;
  }
  std::vector<uint8_t> mission_bytes;
  const std::string read_error = hal::read_whole_file(st.mission_path, 1u << 24, &mission_bytes);
  if (!read_error.empty()) {
    fprintf(stderr, "xdiffuserd: cannot read the mission: %s\n", read_error.c_str());
    return 2;
  }
  std::vector<uint32_t> mission_words((mission_bytes.size() + 3) / 4);
  memcpy(mission_words.data(), mission_bytes.data(), mission_bytes.size());
  planners::InspectionMission mission;
  const char* why = nullptr;
  s = planners::open_inspection_mission(
      ByteSpan(reinterpret_cast<const uint8_t*>(mission_words.data()), mission_bytes.size()), &mission, &why);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: mission %s refused: %s (%s)\n", st.mission_path, status_name(s), why);
    return 2;
  }
  const planners::TourLimits tour_limits = drone_tour_limits(planner.pack().graph(), mission);
  std::vector<uint64_t> solver_memory(planners::CoveringTourSolver::arena_bytes(tour_limits) / 8 + 1);
  Arena solver_arena(solver_memory.data(), solver_memory.size() * 8);
  planners::CoveringTourSolver solver;
  if (solver.configure(tour_limits, solver_arena) != Status::kOk) {
    fprintf(stderr, "xdiffuserd: tour solver configure failed\n");
    return 2;
  }
  DronePlanners planners{&planner, &solver, mission.groups, planners::TourOptions{}};
  planners.tour_options.perturbation_rounds = st.tour_rounds;

  hal::VehicleLinkConfig link_config;
  link_config.drone = true;
  link_config.state_timeout_us = st.state_ms * 1000;
  link_config.vehicle_timeout_us = st.vehicle_ms * 1000;
  const size_t link_bytes = hal::VehicleLink::arena_bytes(link_config);
  std::vector<uint64_t> link_memory(link_bytes / 8 + 1);
  Arena link_arena(link_memory.data(), link_memory.size() * 8);
  hal::SocketCanTransport can;
  hal::VehicleLink link;
  const int link_rc = open_daemon_link(st.ifname, link_config, &link_arena, &can, &link);
  if (link_rc != 0) return link_rc;

  DroneDaemonConfig config;
  config.mission_id = st.mission_id;
  config.follow_tour_only = st.tour_only;
  config.tour_budget_us = st.tour_budget_ms * 1000;
  config.plan_deadline_us = st.deadline_ms * 1000;
  config.resume_after_us = st.resume_ms * 1000;
  config.safe_stop_bound_us = (st.state_ms + st.loop_ms) * 1000 + 5000;  // + 5 ms of scheduling margin
  config.coverage_radius_m = st.coverage_radius_m;
  const planners::PackMeta& meta = planner.pack().meta();
  config.flight.pace_env_steps_per_tdr =
      meta.env_steps_per_tdr_unit > 0.0f ? meta.env_steps_per_tdr_unit : 1.0f;
  // The survey's settings (tools/inspect/survey.h): guidance 0.8, radius 16 env steps, int8.
  config.request.guidance_scale = 0.8f;
  config.request.guidance_radius_env_steps = 16.0f;
  config.request.ddim_steps = st.ddim_steps;
  config.request.seed = 1;
  std::vector<uint64_t> core_memory(DroneCore::arena_bytes(planner, mission, config) / 8 + 1);
  Arena core_arena(core_memory.data(), core_memory.size() * 8);
  ThreadDroneWorker worker;
  s = worker.start(&planners, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: cannot start the planner thread: %s\n", status_name(s));
    return 2;
  }
  DroneCore core;
  s = core.configure(&link, &link, &worker, &planner, &mission, &clock, config, &log, &core_arena);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: drone core configure failed: %s (a mission for another graph?)\n",
            status_name(s));
    return 2;
  }
  char detail[320];
  snprintf(detail, sizeof(detail),
           "can=%s pack=%s env=%s mission=%s mission_id=%u pois=%u method=%s tour_budget_ms=%llu "
           "plan_deadline_ms=%llu stop_bound_ms=%llu",
           st.ifname, st.pack_path, meta.env, st.mission_path, st.mission_id, mission.poi_count,
           st.tour_only ? "graph" : "xdiffuser", static_cast<unsigned long long>(st.tour_budget_ms),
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
      "tours=%u tour_cost=%.2f tour_ms=%.1f windows=%u windows_not_exact=%u plans_discarded=%u overruns=%u "
      "reference_waits=%u max_plan_ms=%.1f",
      ds.tours, static_cast<double>(ds.tour_cost), static_cast<double>(ds.tour_us) / 1000.0, ds.windows,
      ds.windows_not_exact, ds.plans_discarded, ds.overruns, ds.reference_waits,
      static_cast<double>(ds.max_plan_us) / 1000.0);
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
  const hal::LinkStats& ls = link.stats();
  snprintf(
      detail, sizeof(detail),
      "rx=%u accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u resyncs=%u "
      "commands_dropped=%u kernel_drops=%u",
      ls.rx_frames, ls.decode.accepted, ls.decode.bad_crc, ls.decode.lost, ls.decode.repeated,
      ls.decode.stale, ls.decode.out_of_range, ls.decode.bad_length, ls.decode.resyncs, ls.commands_dropped,
      can.kernel_drops());
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}

}  // namespace xd::targets
