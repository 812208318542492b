// xd_vehicle_sim: the vehicle-simulator node. The Box2D maze point (OGBench PointMaze
// dynamics) on a CAN interface: follows Setpoints, publishes VehicleState and a heartbeat,
// and stops by itself (zero action) when setpoints go stale. Logic: VehicleSimCore.
// --world drone: the 3-D drone among a generated bridge instead (DroneSetpoint in, DroneState
// out, holds its position when setpoints go stale). Logic: DroneSimCore.
// --world car: one car in a maze (CarSetpoint in: speed and steering; CarState out; brakes to
// rest with the steering held when setpoints go stale), wall contact counted. Logic: CarSimCore.
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <string>
#include <vector>

#include "car_sim_core.h"
#include "cli.h"
#include "mavlink_key.h"
#include "drone_sim_core.h"
#include "drone_sim_run.h"
#include "xd/host/cli.h"
#include "log_line.h"
#include "vehicle_sim_core.h"
#include "vehicle_sim_mavlink.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"
#include "xd/sim/bridge.h"
#include "xd/sim/maze_layout.h"

namespace {

using namespace xd;
using namespace xd::targets;

struct DroneArgs {
  const char* ifname;
  uint64_t bridge_seed;
  sim::Vec3 start;
  uint64_t state_ms, timeout_ms, run_for_s;
};

// --world drone: one drone (vehicle 0) among the bridge of --bridge-seed, in real time.
int run_drone(const DroneArgs& args) {
  sim::Bridge bridge;
  std::unique_ptr<sim::DroneWorld> drone_world;
  if (const int code = make_drone_world(args.bridge_seed, args.start, &bridge, &drone_world); code != 0)
    return code;
  sim::DroneWorld& world = *drone_world;
  const sim::Vec3 p = args.start;

  hal::PosixClock clock;
  StdoutLog log("xd_vehicle_sim");
  log.clocks(clock.now_us());
  hal::SocketCanTransport can;
  Status s = can.open(args.ifname);
  if (s != Status::kOk) {
    char why[128];
    can.describe_open_error(s, why, sizeof(why));
    fprintf(stderr, "xd_vehicle_sim: cannot open %s: %s\n", args.ifname, why);
    return 3;
  }
  DroneSimConfig config;
  config.state_period_us = args.state_ms * 1000;
  config.model.setpoint_timeout_us = args.timeout_ms * 1000;
  DroneSimCore core;
  s = core.configure(&can, &world, config, &log, clock.now_us());
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[192];
  snprintf(detail, sizeof(detail),
           "can=%s world=drone bridge_seed=%llu x=%.3f y=%.3f z=%.3f setpoint_timeout_ms=%llu", args.ifname,
           static_cast<unsigned long long>(args.bridge_seed), static_cast<double>(p.x),
           static_cast<double>(p.y), static_cast<double>(p.z),
           static_cast<unsigned long long>(args.timeout_ms));
  log.on_event(clock.now_us(), "ready", detail);

  run_drone_sim(core, clock, log, args.run_for_s);
  const DroneSimStats& st = core.stats();
  const sim::Vec3 q = core.drone().position_m();
  snprintf(detail, sizeof(detail),
           "x=%.3f y=%.3f z=%.3f steps=%u holding_steps=%u setpoints=%u holds=%u resumes=%u contact_steps=%u "
           "contact_s=%.2f planner_restarts=%u tx=%u tx_failures=%u",
           static_cast<double>(q.x), static_cast<double>(q.y), static_cast<double>(q.z), st.steps,
           st.holding_steps, st.setpoints, st.holds, st.resumes, world.contact_steps(0),
           static_cast<double>(world.contact_s(0)), st.planner_restarts, st.tx_frames, st.tx_failures);
  log.on_event(clock.now_us(), "stats", detail);
  snprintf(detail, sizeof(detail),
           "accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u resyncs=%u "
           "kernel_drops=%u",
           st.decode.accepted, st.decode.bad_crc, st.decode.lost, st.decode.repeated, st.decode.stale,
           st.decode.out_of_range, st.decode.bad_length, st.decode.resyncs, can.kernel_drops());
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}

struct CarArgs {
  const char* ifname;
  sim::MazeKind maze;
  const char* maze_name;
  sim::CarState start;
  uint64_t step_ms, state_ms, timeout_ms, run_for_s;
};

// --world car: one car (vehicle 0) in the maze, in real time (or --step-ms faster).
int run_car(const CarArgs& args) {
  const sim::MazeLayout& layout = sim::MazeLayout::get(args.maze);
  sim::CarWorld world(layout);
  if (world.set_state(0, args.start) != Status::kOk) {
    fprintf(stderr,
            "xd_vehicle_sim: start %.3f,%.3f heading %.4f rad: the car's body does not fit there in the %s "
            "maze\n",
            static_cast<double>(args.start.x_m), static_cast<double>(args.start.y_m),
            static_cast<double>(args.start.heading_rad), args.maze_name);
    return 2;
  }
  hal::PosixClock clock;
  StdoutLog log("xd_vehicle_sim");
  log.clocks(clock.now_us());
  hal::SocketCanTransport can;
  Status s = can.open(args.ifname);
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: cannot open %s: %s (errno %d: %s)\n", args.ifname, status_name(s),
            can.last_errno(), strerror(can.last_errno()));
    return 3;
  }
  CarSimConfig config;
  config.env_step_us = args.step_ms * 1000;
  config.state_period_us = args.state_ms * 1000;
  config.setpoint_timeout_us = args.timeout_ms * 1000;
  CarSimCore core;
  s = core.configure(&can, &world, config, &log, clock.now_us());
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[224];
  snprintf(detail, sizeof(detail),
           "can=%s world=car maze=%s x=%.3f y=%.3f heading_rad=%.4f step_ms=%llu setpoint_timeout_ms=%llu",
           args.ifname, args.maze_name, static_cast<double>(args.start.x_m),
           static_cast<double>(args.start.y_m), static_cast<double>(args.start.heading_rad),
           static_cast<unsigned long long>(args.step_ms), static_cast<unsigned long long>(args.timeout_ms));
  log.on_event(clock.now_us(), "ready", detail);

  install_stop_handlers();
  const uint64_t start_us = clock.now_us();
  uint64_t next_pose_us = start_us + 1000000;
  while (!stop_requested()) {
    const uint64_t now = clock.now_us();
    if (args.run_for_s > 0 && now - start_us >= args.run_for_s * 1000000u) break;
    (void)core.poll(now);
    if (now >= next_pose_us) {
      const sim::CarState q = core.state();
      snprintf(detail, sizeof(detail),
               "x=%.3f y=%.3f heading_rad=%.4f speed_mps=%.3f following=%d steps=%u contact_steps=%u",
               static_cast<double>(q.x_m), static_cast<double>(q.y_m), static_cast<double>(q.heading_rad),
               static_cast<double>(q.speed_mps), core.following() ? 1 : 0, core.stats().env_steps,
               world.contact_steps(0));
      log.on_event(now, "pose", detail);
      next_pose_us += 1000000;
    }
    const uint64_t due = core.next_due_us();
    const uint64_t after = clock.now_us();
    sleep_us(due > after ? (due - after < 1000 ? due - after : 1000) : 0);  // wake at least every ms
  }
  const CarSimStats& st = core.stats();
  const sim::CarState q = core.state();
  snprintf(detail, sizeof(detail),
           "x=%.3f y=%.3f heading_rad=%.4f env_steps=%u holding_steps=%u stop_steps=%u setpoints=%u holds=%u "
           "resumes=%u contact_steps=%u max_speed_mps=%.3f planner_restarts=%u tx=%u tx_failures=%u",
           static_cast<double>(q.x_m), static_cast<double>(q.y_m), static_cast<double>(q.heading_rad),
           st.env_steps, st.holding_steps, st.stop_steps, st.setpoints, st.holds, st.resumes,
           world.contact_steps(0), static_cast<double>(st.max_speed_mps), st.planner_restarts, st.tx_frames,
           st.tx_failures);
  log.on_event(clock.now_us(), "stats", detail);
  snprintf(detail, sizeof(detail),
           "accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u resyncs=%u "
           "kernel_drops=%u",
           st.decode.accepted, st.decode.bad_crc, st.decode.lost, st.decode.repeated, st.decode.stale,
           st.decode.out_of_range, st.decode.bad_length, st.decode.resyncs, can.kernel_drops());
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "The maze point robot on the far side of a CAN bus (protocol: docs/can-protocol.md). Logs one\n"
      "line per event on stdout: (monotonic sec.usec) xd_vehicle_sim <event> key=value... and a\n"
      "position line every second: pose x=.. y=.. following=0|1. --vehicles N simulates N vehicles in one\n"
      "world (vehicle v: id offset v, docs/can-protocol.md), agent-agent contacts counted.\n"
      "--world drone: the 3-D drone among the bridge of --bridge-seed (DroneSetpoint in, DroneState out,\n"
      "CAN FD), started at --start X,Y,Z; it holds its position when setpoints go stale. --world car: one\n"
      "car in --maze (CarSetpoint in: speed and steering; CarState out), started at --start X,Y,HEADING_RAD\n"
      "at rest; it brakes to rest with the steering held when setpoints go stale. --link mavlink:\n"
      "that drone as a MAVLink 2 autopilot over UDP, sending to the planner at --udp HOST:PORT "
      "(docs/mavlink.md).",
      "xd_vehicle_sim");
  std::string ifname_arg = "can0", maze_arg, world_arg = "maze", link_arg = "can",
              udp_arg = "127.0.0.1:14540";
  unsigned mavlink_sysid = 1;
  std::string key_file_arg;
  std::vector<std::string> start_args;
  uint64_t step_ms = 100, state_ms = 20, timeout_ms = 250, run_for_s = 0, vehicles = 1, bridge_seed = 1;
  app.add_option("--can", ifname_arg, "CAN interface")->capture_default_str();
  app.add_option("--world", world_arg,
                 "maze (the planar point robot) | drone (the 3-D drone) | car (a car in --maze)")
      ->check(CLI::IsMember({"maze", "drone", "car"}))
      ->capture_default_str();
  app.add_option("--maze", maze_arg,
                 "medium | large | giant (OGBench PointMaze layouts); --world maze and car need it")
      ->check(CLI::IsMember({"medium", "large", "giant"}));
  app.add_option("--bridge-seed", bridge_seed, "--world drone: the bridge's generator seed")
      ->transform(xd::cli::integer(0, UINT64_MAX))
      ->capture_default_str();
  app.add_option("--start", start_args,
                 "X,Y start position in metres (free space); once per vehicle. --world drone: X,Y,Z, once; "
                 "--world car: X,Y,HEADING_RAD, once")
      ->required();
  app.add_option("--vehicles", vehicles, "vehicles in the one world, ids 0..N-1")
      ->transform(xd::cli::integer(1, hal::can::kMaxVehicles))
      ->capture_default_str();
  app.add_option("--step-ms", step_ms, "wall ms per 0.1 s env step: 100 = real time, 20 = 5x faster")
      ->transform(xd::cli::integer(1, 10000))->capture_default_str();
  app.add_option("--state-period-ms", state_ms, "VehicleState at least this often")
      ->transform(xd::cli::integer(1, 10000))->capture_default_str();
  app.add_option("--setpoint-timeout-ms", timeout_ms, "stop (zero action) when the newest setpoint is older")
      ->transform(xd::cli::integer(1, 60000))->capture_default_str();
  app.add_option("--link", link_arg, "can | mavlink (--world drone only: MAVLink 2 over UDP)")
      ->check(CLI::IsMember({"can", "mavlink"}))
      ->capture_default_str();
  app.add_option("--udp", udp_arg, "--link mavlink: the planner's IPv4 HOST:PORT")->capture_default_str();
  app.add_option("--mavlink-sysid", mavlink_sysid, "--link mavlink: this vehicle's MAVLink system id")
      ->transform(xd::cli::integer(1, 255))
      ->capture_default_str();
  app.add_option(
      "--mavlink-key-file", key_file_arg,
      "--link mavlink: sign every frame with this secret (64 hex digits) and accept only signed ones");
  app.add_option("--run-for-s", run_for_s, "exit after N seconds (0: until SIGINT/SIGTERM)")
      ->transform(xd::cli::integer(0, 1000000))->capture_default_str();
  int exit_code = 0;
  if (!xd::cli::parse(app, argc, argv, &exit_code)) return exit_code;
  const char* ifname = ifname_arg.c_str();
  if (world_arg == "drone") {
    DroneArgs drone{ifname, bridge_seed, sim::Vec3{}, state_ms, timeout_ms, run_for_s};
    if (vehicles != 1 || start_args.size() != 1 ||
        !parse_xyz(start_args[0].c_str(), &drone.start.x, &drone.start.y, &drone.start.z)) {
      fprintf(stderr,
              "xd_vehicle_sim: --world drone needs one --start X,Y,Z in metres, all finite (one drone)\n");
      return 2;
    }
    if (link_arg == "mavlink") {
      static uint8_t secret[32];
      std::string why;
      if (!key_file_arg.empty() && !read_mavlink_key_file(key_file_arg.c_str(), secret, &why)) {
        fprintf(stderr, "xd_vehicle_sim: --mavlink-key-file: %s\n", why.c_str());
        return 2;
      }
      const MavlinkDroneArgs mavlink{udp_arg.c_str(),
                                     bridge_seed,
                                     drone.start,
                                     state_ms,
                                     timeout_ms,
                                     run_for_s,
                                     static_cast<uint8_t>(mavlink_sysid),
                                     key_file_arg.empty() ? nullptr : secret};
      return run_mavlink_drone(mavlink);
    }
    return run_drone(drone);
  }
  if (link_arg == "mavlink") {
    fprintf(stderr, "xd_vehicle_sim: --link mavlink simulates the drone: it needs --world drone\n");
    return 2;
  }
  if (maze_arg.empty()) {
    fprintf(stderr, "xd_vehicle_sim: --world %s needs --maze medium|large|giant\n", world_arg.c_str());
    return 2;
  }
  sim::MazeKind kind;
  (void)sim::parse_maze_kind(maze_arg.c_str(), &kind);
  if (world_arg == "car") {
    CarArgs car{ifname, kind, maze_arg.c_str(), sim::CarState{}, step_ms, state_ms, timeout_ms, run_for_s};
    float heading = 0.0f;
    if (vehicles != 1 || start_args.size() != 1 ||
        !parse_xyz(start_args[0].c_str(), &car.start.x_m, &car.start.y_m, &heading) ||
        !(fabsf(heading) <= 3.1416f)) {
      fprintf(stderr,
              "xd_vehicle_sim: --world car needs one --start X,Y,HEADING_RAD (metres, heading in -pi..pi; "
              "one car)\n");
      return 2;
    }
    car.start.heading_rad = heading;
    return run_car(car);
  }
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
    char why[128];
    can.describe_open_error(s, why, sizeof(why));
    fprintf(stderr, "xd_vehicle_sim: cannot open %s: %s\n", ifname, why);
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
