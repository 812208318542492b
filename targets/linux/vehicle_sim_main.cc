// xd_vehicle_sim: the vehicle-simulator node. The Box2D maze point (OGBench PointMaze
// dynamics) on a CAN interface: follows Setpoints, publishes VehicleState and a heartbeat,
// and stops by itself (zero action) when setpoints go stale. Logic: VehicleSimCore.
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "log_line.h"
#include "vehicle_sim_core.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"
#include "xd/sim/maze_layout.h"

namespace {

using namespace xd;
using namespace xd::targets;

const char kUsage[] =
    "usage: xd_vehicle_sim --maze giant --start X,Y [options]\n"
    "The maze point robot on the far side of a CAN bus (protocol: docs/can-protocol.md).\n"
    "  --can IF                 CAN interface (default can0)\n"
    "  --maze M                 medium | large | giant (OGBench PointMaze layouts)\n"
    "  --start X,Y              start position in metres (must be free space)\n"
    "  --step-ms N              wall ms per 0.1 s env step: 100 = real time, 20 = 5x faster (default 100)\n"
    "  --state-period-ms N      VehicleState at least this often (default 20)\n"
    "  --setpoint-timeout-ms N  stop (zero action) when the newest setpoint is older (default 250)\n"
    "  --run-for-s N            exit after N seconds (default: until SIGINT/SIGTERM)\n"
    "  --help                   this text\n"
    "Logs one line per event on stdout: (monotonic sec.usec) xd_vehicle_sim <event> key=value...\n"
    "and a position line every second: pose x=.. y=.. following=0|1\n";

const char* value_of(int argc, char** argv, const char* name) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (strcmp(argv[i], name) == 0) return argv[i + 1];
  }
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  static const char* const kFlags[] = {"--can", "--maze", "--start", "--step-ms", "--state-period-ms",
                                       "--setpoint-timeout-ms", "--run-for-s", nullptr};
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      fputs(kUsage, stdout);
      return 0;
    }
    bool known = false;
    for (const char* const* f = kFlags; *f != nullptr; ++f) known = known || strcmp(argv[i], *f) == 0;
    if (!known || i + 1 >= argc) {
      fprintf(stderr, "xd_vehicle_sim: unknown or incomplete option %s\n%s", argv[i], kUsage);
      return 2;
    }
    ++i;
  }
  const char* ifname = value_of(argc, argv, "--can");
  if (ifname == nullptr) ifname = "can0";
  sim::MazeKind kind;
  const char* maze = value_of(argc, argv, "--maze");
  if (maze == nullptr || !sim::parse_maze_kind(maze, &kind)) {
    fprintf(stderr, "xd_vehicle_sim: --maze must be medium, large or giant\n");
    return 2;
  }
  float x = 0.0f, y = 0.0f;
  if (!parse_xy(value_of(argc, argv, "--start"), &x, &y)) {
    fprintf(stderr, "xd_vehicle_sim: --start X,Y is required (metres)\n");
    return 2;
  }
  uint64_t step_ms = 100, state_ms = 20, timeout_ms = 250, run_for_s = 0;
  auto u64 = [&](const char* name, uint64_t lo, uint64_t hi, uint64_t* out) {
    const char* v = value_of(argc, argv, name);
    if (v == nullptr || parse_u64(v, lo, hi, out)) return true;
    fprintf(stderr, "xd_vehicle_sim: %s must be an integer in %llu..%llu\n", name,
            static_cast<unsigned long long>(lo), static_cast<unsigned long long>(hi));
    return false;
  };
  if (!u64("--step-ms", 1, 10000, &step_ms) || !u64("--state-period-ms", 1, 10000, &state_ms) ||
      !u64("--setpoint-timeout-ms", 1, 60000, &timeout_ms) || !u64("--run-for-s", 0, 1000000, &run_for_s)) {
    return 2;
  }

  hal::PosixClock clock;
  StdoutLog log("xd_vehicle_sim");
  log.clocks(clock.now_us());
  const sim::MazeLayout& layout = sim::MazeLayout::get(kind);
  sim::MazeWorld world(layout);
  if (world.set_position(0, sim::Vec2{x, y}) != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: start %.3f,%.3f is not free space in the %s maze\n", static_cast<double>(x),
            static_cast<double>(y), maze);
    return 2;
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
  VehicleSimCore core;
  s = core.configure(&can, &world, config, &log, clock.now_us());
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[192];
  snprintf(detail, sizeof(detail), "can=%s maze=%s x=%.3f y=%.3f step_ms=%llu setpoint_timeout_ms=%llu", ifname, maze,
           static_cast<double>(x), static_cast<double>(y), static_cast<unsigned long long>(step_ms),
           static_cast<unsigned long long>(timeout_ms));
  log.on_event(clock.now_us(), "ready", detail);

  install_stop_handlers();
  const uint64_t start_us = clock.now_us();
  uint64_t next_pose_us = start_us + 1000000;
  while (!stop_requested()) {
    const uint64_t now = clock.now_us();
    if (run_for_s > 0 && now - start_us >= run_for_s * 1000000u) break;
    (void)core.poll(now);
    if (now >= next_pose_us) {
      const sim::Vec2 p = core.position();
      snprintf(detail, sizeof(detail), "x=%.3f y=%.3f following=%d steps=%u", static_cast<double>(p.x),
               static_cast<double>(p.y), core.following() ? 1 : 0, core.stats().env_steps);
      log.on_event(now, "pose", detail);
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
  snprintf(detail, sizeof(detail),
           "accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u resyncs=%u kernel_drops=%u",
           st.decode.accepted, st.decode.bad_crc, st.decode.lost, st.decode.repeated, st.decode.stale,
           st.decode.out_of_range, st.decode.bad_length, st.decode.resyncs, can.kernel_drops());
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}
