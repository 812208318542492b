// xdiffuserd: the onboard planner process. Reads vehicle state and mission commands from a CAN
// interface, plans with a planner pack, streams setpoints and trajectory chunks, reports plan
// status, and commands a safe stop on link loss or stale state. The logic is DaemonCore
// (daemon_core.h); this file parses flags, loads the pack, opens the socket and loops.
// Memory: the pack and the planner arena are allocated once before the loop; nothing after.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "cli.h"
#include "xd_cli.h"
#include "daemon_core.h"
#include "daemon_link.h"
#include "plan_thread.h"
#include "fleet_worker.h"
#include "xdiffuserd_drone.h"
#include "xdiffuserd_fleet.h"
#include "log_line.h"
#include "xd/hal/arena_sizing.h"
#include "xd/hal/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"

namespace {

using namespace xd;
using namespace xd::targets;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "The onboard XDiffuser planner on a CAN bus (protocol: docs/can-protocol.md). Logs one line per\n"
      "event on stdout: (monotonic sec.usec) xdiffuserd <event> key=value... Plans run on a planner\n"
      "thread: the loop keeps its rates during a plan. Safe stop: at most state-timeout + one loop\n"
      "period after the last valid state. --vehicles N > 1 serves a fleet on one bus (vehicle v: id offset "
      "v,\n"
      "docs/can-protocol.md) with joint pp-xdiffuser plans (docs/multi-agent.md). --mission FILE flies a "
      "drone\n"
      "inspection mission (xdtool mission --pack) on a drone pack: the operator's start with --mission-id\n"
      "flies it from where the drone is (docs/inspection.md).",
      "xdiffuserd");
  std::string pack_arg, ifname_arg = "can0", method_arg = "xdiffuser", mission_arg;
  DroneRunSettings drone;
  unsigned mission_id = drone.mission_id;
  uint64_t step_ms = 100, loop_ms = 5, deadline_ms = 200, state_ms = 100, vehicle_ms = 300, resume_ms = 200;
  uint64_t ddim = 0, candidates = 1, run_for_s = 0, vehicles = 1;
  planners::FollowerParams follower_defaults;
  float replan_m = follower_defaults.replan_distance_m;
  const uint64_t max_candidates = planners::PlannerConfig().max_candidates;
  app.add_option("--pack", pack_arg, "planner pack (.xdp), e.g. packs/pointmaze-giant-stitch.xdp")->required();
  app.add_option("--can", ifname_arg, "CAN interface, CAN FD capable for trajectory chunks")->capture_default_str();
  app.add_option("--step-ms", step_ms, "wall ms per 0.1 s plan step; must match the vehicle")
      ->check(CLI::Range(uint64_t{1}, uint64_t{10000}))->capture_default_str();
  app.add_option("--loop-ms", loop_ms, "loop period")->check(CLI::Range(uint64_t{1}, uint64_t{1000}))
      ->capture_default_str();
  app.add_option("--plan-deadline-ms", deadline_ms, "hard deadline of each plan")
      ->check(CLI::Range(uint64_t{1}, uint64_t{60000}))->capture_default_str();
  app.add_option("--state-timeout-ms", state_ms, "state older than this -> safe stop")
      ->check(CLI::Range(uint64_t{1}, uint64_t{60000}))->capture_default_str();
  app.add_option("--vehicle-timeout-ms", vehicle_ms, "vehicle silent this long -> link lost")
      ->check(CLI::Range(uint64_t{1}, uint64_t{60000}))->capture_default_str();
  app.add_option("--resume-ms", resume_ms, "link ok this long after a safe stop -> replan and resume")
      ->check(CLI::Range(uint64_t{0}, uint64_t{60000}))->capture_default_str();
  app.add_option("--replan-distance-m", replan_m, "replan when this far off the plan (the follower's default)")
      ->check(xd::cli::finite())->check(CLI::Range(0.1f, 100.0f))->capture_default_str();
  app.add_option("--method", method_arg, "xdiffuser | cd | graph")->check(CLI::IsMember({"xdiffuser", "cd", "graph"}))
      ->capture_default_str();
  app.add_option("--ddim-steps", ddim, "DDIM steps, 0 = the pack's default")
      ->check(CLI::Range(uint64_t{0}, uint64_t{1000}))->capture_default_str();
  app.add_option("--candidates", candidates, "best-of-N samples (the planner's cap is 40)")
      ->check(CLI::Range(uint64_t{1}, max_candidates))->capture_default_str();
  app.add_option(
         "--vehicles", vehicles,
         "vehicles served (ids 0..N-1); N > 1 plans them jointly with pp-xdiffuser (--method xdiffuser)")
      ->check(CLI::Range(uint64_t{1}, uint64_t{kMaxFleet}))
      ->capture_default_str();
  app.add_option(
      "--mission", mission_arg,
      "drone mode: the inspection mission file (.xdim, xdtool mission --pack) on the pack's graph");
  app.add_option("--mission-id", mission_id,
                 "drone mode: the preloaded mission's id for MissionCommand start")
      ->check(CLI::Range(0u, 255u))
      ->capture_default_str();
  app.add_option("--tour-budget-ms", drone.tour_budget_ms, "drone mode: the onboard covering tour's budget")
      ->check(CLI::Range(uint64_t{1}, uint64_t{60000}))
      ->capture_default_str();
  app.add_option("--tour-rounds", drone.tour_rounds, "drone mode: the tour's ruin-and-recreate rounds cap")
      ->check(CLI::Range(0u, 10000000u))
      ->capture_default_str();
  app.add_option("--coverage-radius-m", drone.coverage_radius_m,
                 "drone mode: a POI counts as covered within this distance of one of its viewpoint vertices")
      ->check(xd::cli::finite())
      ->check(CLI::Range(0.01f, 10.0f))
      ->capture_default_str();
  app.add_option("--run-for-s", run_for_s, "exit after N seconds (0: until SIGINT/SIGTERM)")
      ->check(CLI::Range(uint64_t{0}, uint64_t{1000000}))->capture_default_str();
  int exit_code = 0;
  if (!xd::cli::parse(app, argc, argv, &exit_code)) return exit_code;
  const char* pack_path = pack_arg.c_str();
  const char* ifname = ifname_arg.c_str();
  planners::Method method = planners::Method::kXDiffuser;
  if (method_arg == "cd") method = planners::Method::kCompositionalDiffusion;
  if (method_arg == "graph") method = planners::Method::kGraphOnly;
  if (vehicles > 1 && method != planners::Method::kXDiffuser) {
    fprintf(stderr, "xdiffuserd: --vehicles %llu plans with pp-xdiffuser: --method must be xdiffuser\n",
            static_cast<unsigned long long>(vehicles));
    return 2;
  }

  hal::PosixClock clock;
  StdoutLog log("xdiffuserd");
  log.clocks(clock.now_us());

  // ---- configure (may allocate) ----
  std::vector<uint8_t> pack_bytes;
  const std::string read_error = hal::read_whole_file(pack_path, hal::kMaxPackFileBytes, &pack_bytes);
  if (!read_error.empty()) {
    fprintf(stderr, "xdiffuserd: cannot read the pack: %s\n", read_error.c_str());
    return 2;
  }
  // Planner::configure wants 4-byte alignment: copy into a word buffer.
  std::vector<uint32_t> pack_words((pack_bytes.size() + 3) / 4);
  memcpy(pack_words.data(), pack_bytes.data(), pack_bytes.size());
  const ByteSpan pack(reinterpret_cast<const uint8_t*>(pack_words.data()), pack_bytes.size());
  if (!mission_arg.empty()) {
    if (vehicles > 1 || method == planners::Method::kCompositionalDiffusion) {
      fprintf(stderr, "xdiffuserd: --mission flies one drone with --method xdiffuser or graph\n");
      return 2;
    }
    drone.mission_id = static_cast<uint8_t>(mission_id);
    drone.ifname = ifname;
    drone.pack_path = pack_path;
    drone.mission_path = mission_arg.c_str();
    drone.tour_only = method == planners::Method::kGraphOnly;
    drone.loop_ms = loop_ms;
    drone.deadline_ms = deadline_ms;
    drone.state_ms = state_ms;
    drone.vehicle_ms = vehicle_ms;
    drone.resume_ms = resume_ms;
    drone.run_for_s = run_for_s;
    drone.ddim_steps = static_cast<uint32_t>(ddim);
    return run_drone(drone, pack);
  }
  if (vehicles > 1) {
    FleetRunSettings fleet;
    fleet.ifname = ifname;
    fleet.pack_path = pack_path;
    fleet.vehicles = static_cast<uint32_t>(vehicles);
    fleet.step_ms = step_ms;
    fleet.loop_ms = loop_ms;
    fleet.deadline_ms = deadline_ms;
    fleet.state_ms = state_ms;
    fleet.vehicle_ms = vehicle_ms;
    fleet.resume_ms = resume_ms;
    fleet.run_for_s = run_for_s;
    fleet.replan_m = replan_m;
    fleet.ddim_steps = static_cast<uint32_t>(ddim);
    fleet.candidates = static_cast<uint32_t>(candidates);
    return run_fleet(fleet, pack);
  }
  planners::PlannerConfig planner_config;
  // The planner arena's size from a measuring dry run of configure (hal/arena_sizing.h), not
  // from Planner::arena_bytes' upper-bound formula (that one is for targets sizing a static buffer).
  size_t arena_bytes = 0;
  auto dry_run = std::make_unique<planners::Planner>();
  Status s = hal::dry_run_arena_bytes(
      [&](Arena& arena) { return dry_run->configure(pack, arena, planner_config, &clock); }, &arena_bytes);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: pack %s refused: %s\n", pack_path, status_name(s));
    return 2;
  }
  hal::VehicleLinkConfig link_config;
  link_config.state_timeout_us = state_ms * 1000;
  link_config.vehicle_timeout_us = vehicle_ms * 1000;
  const size_t link_bytes = hal::VehicleLink::arena_bytes(link_config);
  std::vector<uint64_t> link_memory(link_bytes / 8 + 1);
  Arena link_arena(link_memory.data(), link_memory.size() * 8);
  std::vector<std::max_align_t> planner_memory(arena_bytes / sizeof(std::max_align_t) + 1);
  Arena planner_arena(planner_memory.data(), arena_bytes);
  planners::Planner planner;
  s = planner.configure(pack, planner_arena, planner_config, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: planner configure failed: %s\n", status_name(s));
    return 2;
  }
  std::vector<uint64_t> core_memory(DaemonCore::arena_bytes(planner) / 8 + 1);
  Arena core_arena(core_memory.data(), core_memory.size() * 8);

  hal::SocketCanTransport can;
  hal::VehicleLink link;
  const int link_rc = open_daemon_link(ifname, link_config, &link_arena, &can, &link);
  if (link_rc != 0) return link_rc;

  DaemonConfig config;
  config.follower.env_step_us = step_ms * 1000;
  config.safe_stop_bound_us = (state_ms + loop_ms) * 1000 + 5000;  // + 5 ms of scheduling margin
  // A new target every env step at least (50 Hz by default): the vehicle moves one plan state
  // per step, so a slower setpoint stream would make it lag behind the plan.
  config.setpoint_period_us = step_ms * 1000 < 20000 ? step_ms * 1000 : 20000;
  config.plan_deadline_us = deadline_ms * 1000;
  config.resume_after_us = resume_ms * 1000;
  config.follower.replan_distance_m = replan_m;
  config.request.method = method;
  config.request.ddim_steps = static_cast<uint32_t>(ddim);
  config.request.candidates = static_cast<uint32_t>(candidates);
  config.request.link_k = planner.pack().meta().graph_k;
  if (planner.check_request(config.request) != Status::kOk) {
    fprintf(stderr, "xdiffuserd: the planner refuses these settings (--candidates 1..%u, --ddim-steps 0..%u)\n",
            planner.config().max_candidates, planner.pack().meta().diffusion_steps_t);
    return 2;
  }
  ThreadPlanWorker worker;
  s = worker.start(&planner, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: cannot start the planner thread: %s\n", status_name(s));
    return 2;
  }
  DaemonCore core;
  s = core.configure(&link, &link, &worker, &clock, config, &log, &core_arena);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: core configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[320];
  snprintf(detail, sizeof(detail),
           "can=%s pack=%s env=%s arena_kib=%zu step_ms=%llu state_timeout_ms=%llu plan_deadline_ms=%llu "
           "stop_bound_ms=%llu",
           ifname, pack_path, planner.pack().meta().env, (arena_bytes + link_bytes) / 1024,
           static_cast<unsigned long long>(step_ms), static_cast<unsigned long long>(state_ms),
           static_cast<unsigned long long>(deadline_ms),
           static_cast<unsigned long long>(state_ms + loop_ms));
  log.on_event(clock.now_us(), "ready", detail);

  // ---- real-time loop: no heap from here on ----
  const uint64_t max_loop_gap_us = run_loop(
      clock, loop_ms, run_for_s, [](void* c) { (void)static_cast<DaemonCore*>(c)->step(); }, &core);
  worker.stop();

  const DaemonStats& st = core.stats();
  const hal::LinkStats& ls = link.stats();
  snprintf(detail, sizeof(detail),
           "plans=%u replans=%u plan_failures=%u cut_short=%u overruns=%u max_plan_ms=%.1f safe_stops=%u resumes=%u "
           "max_stop_latency_ms=%.1f stop_bound_violations=%u reached=%u commands=%u duplicates=%u setpoints=%u "
           "chunks=%u tx_failures=%u max_loop_gap_ms=%.1f",
           st.plans, st.replans, st.plan_failures, st.plans_cut_short, st.plan_overruns,
           static_cast<double>(st.max_plan_us) / 1000.0, st.safe_stops, st.resumes,
           static_cast<double>(st.max_stop_latency_us) / 1000.0, st.stop_bound_violations, st.missions_reached,
           st.commands, st.duplicate_commands, st.setpoints_sent, st.chunks_sent, st.tx_failures,
           static_cast<double>(max_loop_gap_us) / 1000.0);
  log.on_event(clock.now_us(), "stats", detail);
  snprintf(detail, sizeof(detail),
           "rx=%u accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u resyncs=%u "
           "commands_dropped=%u kernel_drops=%u",
           ls.rx_frames, ls.decode.accepted, ls.decode.bad_crc, ls.decode.lost, ls.decode.repeated, ls.decode.stale,
           ls.decode.out_of_range, ls.decode.bad_length, ls.decode.resyncs, ls.commands_dropped, can.kernel_drops());
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}
