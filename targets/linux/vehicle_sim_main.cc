// xd_vehicle_sim: the vehicle-simulator node. The Box2D maze point (OGBench PointMaze
// dynamics) on a CAN interface: follows Setpoints, publishes VehicleState and a heartbeat,
// and stops by itself (zero action) when setpoints go stale. Logic: VehicleSimCore.
#include <stdio.h>
#include <string.h>

#include <string>
#include <vector>

#include "cli.h"
#include "xd_cli.h"
#include "log_line.h"
#include "vehicle_sim_core.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"
#include "xd/sim/maze_layout.h"

namespace {

using namespace xd;
using namespace xd::targets;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "The maze point robot on the far side of a CAN bus (protocol: docs/can-protocol.md). Logs one\n"
      "line per event on stdout: (monotonic sec.usec) xd_vehicle_sim <event> key=value... and a\n"
      "position line every second: pose x=.. y=.. following=0|1. --vehicles N simulates N vehicles in one\n"
      "world (vehicle v: id offset v, docs/can-protocol.md), agent-agent contacts counted.",
      "xd_vehicle_sim");
  std::string ifname_arg = "can0", maze_arg;
  std::vector<std::string> start_args;
  uint64_t step_ms = 100, state_ms = 20, timeout_ms = 250, run_for_s = 0, vehicles = 1;
  app.add_option("--can", ifname_arg, "CAN interface")->capture_default_str();
  app.add_option("--maze", maze_arg, "medium | large | giant (OGBench PointMaze layouts)")->required()
      ->check(CLI::IsMember({"medium", "large", "giant"}));
  app.add_option("--start", start_args, "X,Y start position in metres (free space); once per vehicle")
      ->required();
  app.add_option("--vehicles", vehicles, "vehicles in the one world, ids 0..N-1")
      ->check(CLI::Range(uint64_t{1}, uint64_t{hal::can::kMaxVehicles}))
      ->capture_default_str();
  app.add_option("--step-ms", step_ms, "wall ms per 0.1 s env step: 100 = real time, 20 = 5x faster")
      ->check(CLI::Range(uint64_t{1}, uint64_t{10000}))->capture_default_str();
  app.add_option("--state-period-ms", state_ms, "VehicleState at least this often")
      ->check(CLI::Range(uint64_t{1}, uint64_t{10000}))->capture_default_str();
  app.add_option("--setpoint-timeout-ms", timeout_ms, "stop (zero action) when the newest setpoint is older")
      ->check(CLI::Range(uint64_t{1}, uint64_t{60000}))->capture_default_str();
  app.add_option("--run-for-s", run_for_s, "exit after N seconds (0: until SIGINT/SIGTERM)")
      ->check(CLI::Range(uint64_t{0}, uint64_t{1000000}))->capture_default_str();
  int exit_code = 0;
  if (!xd::cli::parse(app, argc, argv, &exit_code)) return exit_code;
  const char* ifname = ifname_arg.c_str();
  sim::MazeKind kind;
  (void)sim::parse_maze_kind(maze_arg.c_str(), &kind);
  if (start_args.size() != vehicles) {
    fprintf(stderr, "xd_vehicle_sim: --start is needed once per vehicle (%zu for --vehicles %llu)\n",
            start_args.size(), static_cast<unsigned long long>(vehicles));
    return 2;
  }
  std::vector<sim::Vec2> starts(vehicles);
  for (size_t v = 0; v < starts.size(); ++v) {
    if (!parse_xy(start_args[v].c_str(), &starts[v].x, &starts[v].y)) {
      fprintf(stderr, "xd_vehicle_sim: --start must be X,Y in metres, both finite (got %s)\n",
              start_args[v].c_str());
      return 2;
    }
  }

  hal::PosixClock clock;
  StdoutLog log("xd_vehicle_sim");
  log.clocks(clock.now_us());
  const sim::MazeLayout& layout = sim::MazeLayout::get(kind);
  sim::MazeWorldDef def;
  def.agent_count = static_cast<int>(vehicles);
  def.agent_contacts = true;
  sim::MazeWorld world(layout, def);
  for (size_t v = 0; v < starts.size(); ++v) {
    if (world.set_position(static_cast<int>(v), starts[v]) != Status::kOk) {
      fprintf(stderr, "xd_vehicle_sim: start %.3f,%.3f is not free space in the %s maze\n",
              static_cast<double>(starts[v].x), static_cast<double>(starts[v].y), maze_arg.c_str());
      return 2;
    }
  }
  hal::SocketCanTransport can;
  Status s = can.open(ifname);
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: cannot open %s: %s (errno %d: %s)\n", ifname, status_name(s), can.last_errno(),
            strerror(can.last_errno()));
    return 3;
  }
  VehicleSimConfig config;
  config.env_step_us = step_ms * 1000;
  config.state_period_us = state_ms * 1000;
  config.setpoint_timeout_us = timeout_ms * 1000;
  config.vehicles = static_cast<uint32_t>(vehicles);
  VehicleSimCore core;
  s = core.configure(&can, &world, config, &log, clock.now_us());
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[192];
  char starts_text[160] = "";
  if (vehicles > 1)
    snprintf(starts_text, sizeof(starts_text), " vehicles=%llu", static_cast<unsigned long long>(vehicles));
  snprintf(detail, sizeof(detail), "can=%s maze=%s x=%.3f y=%.3f step_ms=%llu setpoint_timeout_ms=%llu%s",
           ifname, maze_arg.c_str(), static_cast<double>(starts[0].x), static_cast<double>(starts[0].y),
           static_cast<unsigned long long>(step_ms), static_cast<unsigned long long>(timeout_ms),
           starts_text);
  log.on_event(clock.now_us(), "ready", detail);

  install_stop_handlers();
  const uint64_t start_us = clock.now_us();
  uint64_t next_pose_us = start_us + 1000000;
  while (!stop_requested()) {
    const uint64_t now = clock.now_us();
    if (run_for_s > 0 && now - start_us >= run_for_s * 1000000u) break;
    (void)core.poll(now);
    if (now >= next_pose_us) {
      for (uint32_t v = 0; v < core.vehicle_count(); ++v) {
        const sim::Vec2 p = core.position(v);
        char tag[16] = "";
        if (vehicles > 1) snprintf(tag, sizeof(tag), " vehicle=%u", v);
        snprintf(detail, sizeof(detail), "x=%.3f y=%.3f following=%d steps=%u%s", static_cast<double>(p.x),
                 static_cast<double>(p.y), core.following(v) ? 1 : 0, core.stats().env_steps, tag);
        log.on_event(now, "pose", detail);
      }
      next_pose_us += 1000000;
    }
    const uint64_t due = core.next_due_us();
    const uint64_t after = clock.now_us();
    // Wake at least every ms to pick up setpoints promptly.
    sleep_us(due > after ? (due - after < 1000 ? due - after : 1000) : 0);
  }
  const VehicleSimStats& st = core.stats();
  const sim::Vec2 p = core.position();
  snprintf(detail, sizeof(detail),
           "x=%.3f y=%.3f env_steps=%u stopped_steps=%u setpoints=%u chunks=%u plans_seen=%u stops=%u resumes=%u "
           "planner_restarts=%u tx=%u tx_failures=%u",
           static_cast<double>(p.x), static_cast<double>(p.y), st.env_steps, st.stopped_steps, st.setpoints, st.chunks,
           st.plans_seen, st.stops, st.resumes, st.planner_restarts, st.tx_frames, st.tx_failures);
  log.on_event(clock.now_us(), "stats", detail);
  for (uint32_t v = 1; v < core.vehicle_count(); ++v) {
    const sim::Vec2 q = core.position(v);
    snprintf(detail, sizeof(detail), "vehicle=%u x=%.3f y=%.3f", v, static_cast<double>(q.x),
             static_cast<double>(q.y));
    log.on_event(clock.now_us(), "final_pose", detail);
  }
  if (vehicles > 1) {
    snprintf(detail, sizeof(detail), "vehicles=%llu contact_steps=%u min_separation_m=%.3f contact_m=%.3f",
             static_cast<unsigned long long>(vehicles), st.contact_steps,
             static_cast<double>(st.min_separation_m), static_cast<double>(config.contact_m));
    log.on_event(clock.now_us(), "contacts", detail);
  }
  snprintf(detail, sizeof(detail),
           "accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u resyncs=%u kernel_drops=%u",
           st.decode.accepted, st.decode.bad_crc, st.decode.lost, st.decode.repeated, st.decode.stale,
           st.decode.out_of_range, st.decode.bad_length, st.decode.resyncs, can.kernel_drops());
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}
