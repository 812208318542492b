// xdiffuserd: the onboard planner process. Reads vehicle state and mission commands from a CAN
// interface, plans with a planner pack, streams setpoints and trajectory chunks, reports plan
// status, and commands a safe stop on link loss or stale state. This file parses the flags;
// xdiffuserd_run.h starts the run they ask for (single vehicle, fleet or drone) and loops.
#include <stdint.h>
#include <stdio.h>

#include <string>

#include "fleet_worker.h"
#include "mavlink_key.h"
#include "xd/planners/plan_follower.h"
#include "xd/host/cli.h"
#include "xdiffuserd_run.h"

using namespace xd;
using namespace xd::targets;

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
      "flies it from where the drone is (docs/inspection.md). --link mavlink --udp HOST:PORT: the drone on\n"
      "MAVLink 2 over UDP instead of CAN, as its offboard companion (docs/mavlink.md).",
      "xdiffuserd");
  std::string pack_arg, ifname_arg = "can0", method_arg = "xdiffuser", mission_arg, link_arg = "can";
  std::string udp_arg = "0.0.0.0:14540", key_file_arg;
  unsigned mavlink_sysid = 1;
  DaemonSettings settings;
  unsigned mission_id = settings.mission_id;
  uint64_t step_ms = 100, loop_ms = 5, deadline_ms = 200, state_ms = 100, vehicle_ms = 300, resume_ms = 200;
  uint64_t ddim = 0, candidates = 1, run_for_s = 0, vehicles = 1;
  planners::FollowerParams follower_defaults;
  float replan_m = follower_defaults.replan_distance_m;
  const uint64_t max_candidates = planners::PlannerConfig().max_candidates;
  app.add_option("--pack", pack_arg, "planner pack (.xdp), e.g. packs/pointmaze-giant-stitch.xdp")->required();
  app.add_option("--can", ifname_arg, "CAN interface, CAN FD capable for trajectory chunks")->capture_default_str();
  app.add_option("--step-ms", step_ms, "wall ms per 0.1 s plan step; must match the vehicle")
      ->transform(xd::cli::integer(1, 10000))->capture_default_str();
  app.add_option("--loop-ms", loop_ms, "loop period")->transform(xd::cli::integer(1, 1000))
      ->capture_default_str();
  app.add_option("--plan-deadline-ms", deadline_ms, "hard deadline of each plan")
      ->transform(xd::cli::integer(1, 60000))->capture_default_str();
  app.add_option("--state-timeout-ms", state_ms, "state older than this -> safe stop")
      ->transform(xd::cli::integer(1, 60000))->capture_default_str();
  app.add_option("--vehicle-timeout-ms", vehicle_ms, "vehicle silent this long -> link lost")
      ->transform(xd::cli::integer(1, 60000))->capture_default_str();
  app.add_option("--resume-ms", resume_ms, "link ok this long after a safe stop -> replan and resume")
      ->transform(xd::cli::integer(0, 60000))->capture_default_str();
  app.add_option("--replan-distance-m", replan_m, "replan when this far off the plan (the follower's default)")
      ->check(xd::cli::finite())->check(CLI::Range(0.1f, 100.0f))->capture_default_str();
  app.add_option("--method", method_arg, "xdiffuser | cd | graph")->check(CLI::IsMember({"xdiffuser", "cd", "graph"}))
      ->capture_default_str();
  app.add_option("--ddim-steps", ddim, "DDIM steps, 0 = the pack's default")
      ->transform(xd::cli::integer(0, 1000))->capture_default_str();
  app.add_option("--candidates", candidates, "best-of-N samples (the planner's cap is 40)")
      ->transform(xd::cli::integer(1, max_candidates))->capture_default_str();
  app.add_option(
         "--vehicles", vehicles,
         "vehicles served (ids 0..N-1); N > 1 plans them jointly with pp-xdiffuser (--method xdiffuser)")
      ->transform(xd::cli::integer(1, kMaxFleet))
      ->capture_default_str();
  app.add_option(
      "--mission", mission_arg,
      "drone mode: the inspection mission file (.xdim, xdtool mission --pack) on the pack's graph");
  app.add_option("--mission-id", mission_id,
                 "drone mode: the preloaded mission's id for MissionCommand start")
      ->transform(xd::cli::integer(0, 255))
      ->capture_default_str();
  app.add_option("--tour-budget-ms", settings.tour_budget_ms,
                 "drone mode: the onboard covering tour's budget")
      ->transform(xd::cli::integer(1, 60000))
      ->capture_default_str();
  app.add_option("--tour-rounds", settings.tour_rounds, "drone mode: the tour's ruin-and-recreate rounds cap")
      ->transform(xd::cli::integer(0, 10000000))
      ->capture_default_str();
  app.add_option("--coverage-radius-m", settings.coverage_radius_m,
                 "drone mode: a POI counts as covered within this distance of one of its viewpoint vertices")
      ->check(xd::cli::finite())
      ->check(CLI::Range(0.01f, 10.0f))
      ->capture_default_str();
  app.add_option("--velocity-window-steps", settings.velocity_window_env_steps,
                 "drone mode: the setpoint's velocity is the reference's step velocities averaged over this "
                 "many env steps (0: the next step's), as `xdtool survey --velocity-window-steps`")
      ->transform(xd::cli::integer(0, 64))
      ->capture_default_str();
  app.add_option("--dwell-reach-m", settings.dwell_reach_m,
                 "drone mode: a window is flown only if it passes this close to every viewpoint the tour "
                 "dwells at in it, else the tour's waypoints are (0: no check), as `xdtool survey`")
      ->transform(xd::cli::real(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--link", link_arg, "the vehicle link: can | mavlink (drone mode: MAVLink 2 over UDP)")
      ->check(CLI::IsMember({"can", "mavlink"}))
      ->capture_default_str();
  app.add_option("--udp", udp_arg,
                 "--link mavlink: IPv4 HOST:PORT to listen on; the drone and a ground station send there")
      ->capture_default_str();
  app.add_option("--mavlink-sysid", mavlink_sysid,
                 "--link mavlink: the vehicle's MAVLink system id (also ours)")
      ->transform(xd::cli::integer(1, 255))
      ->capture_default_str();
  app.add_option(
      "--mavlink-key-file", key_file_arg,
      "--link mavlink: sign every frame with this secret (64 hex digits) and accept only signed ones");
  app.add_option("--run-for-s", run_for_s, "exit after N seconds (0: until SIGINT/SIGTERM)")
      ->transform(xd::cli::integer(0, 1000000))->capture_default_str();
  int exit_code = 0;
  if (!xd::cli::parse(app, argc, argv, &exit_code)) return exit_code;
  settings.pack_path = pack_arg;
  settings.ifname = ifname_arg;
  settings.mission_path = mission_arg;
  if (method_arg == "cd") settings.method = planners::Method::kCompositionalDiffusion;
  if (method_arg == "graph") settings.method = planners::Method::kGraphOnly;
  settings.vehicles = static_cast<uint32_t>(vehicles);
  settings.step_ms = step_ms;
  settings.loop_ms = loop_ms;
  settings.deadline_ms = deadline_ms;
  settings.state_ms = state_ms;
  settings.vehicle_ms = vehicle_ms;
  settings.resume_ms = resume_ms;
  settings.run_for_s = run_for_s;
  settings.replan_m = replan_m;
  settings.ddim_steps = static_cast<uint32_t>(ddim);
  settings.candidates = static_cast<uint32_t>(candidates);
  settings.mission_id = static_cast<uint8_t>(mission_id);
  settings.link = link_arg;
  settings.udp_endpoint = udp_arg;
  settings.mavlink_system_id = static_cast<uint8_t>(mavlink_sysid);
  static uint8_t mavlink_secret[32];
  if (!key_file_arg.empty()) {
    std::string why;
    if (link_arg != "mavlink" || !read_mavlink_key_file(key_file_arg.c_str(), mavlink_secret, &why)) {
      fprintf(stderr, "xdiffuserd: --mavlink-key-file: %s\n",
              link_arg != "mavlink" ? "needs --link mavlink" : why.c_str());
      return 2;
    }
    settings.mavlink_secret = mavlink_secret;
  }
  if (link_arg == "mavlink" && mission_arg.empty()) {
    fprintf(stderr, "xdiffuserd: --link mavlink flies a drone: it needs --mission\n");
    return 2;
  }
  return run_daemon(settings);
}
