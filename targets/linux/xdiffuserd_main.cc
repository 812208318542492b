// xdiffuserd: the onboard planner process. Reads vehicle state and mission commands from a CAN
// interface, plans with a planner pack, streams setpoints and trajectory chunks, reports plan
// status, and commands a safe stop on link loss or stale state. The logic is DaemonCore
// (daemon_core.h); this file parses flags, loads the pack, opens the socket and loops.
// Memory: the pack and the planner arena are allocated once before the loop; nothing after.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <string>
#include <vector>

#include "cli.h"
#include "daemon_core.h"
#include "plan_thread.h"
#include "log_line.h"
#include "xd/hal/file_reader.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"

namespace {

using namespace xd;
using namespace xd::targets;

const char kUsage[] =
    "usage: xdiffuserd --pack FILE [options]\n"
    "The onboard XDiffuser planner on a CAN bus (protocol: docs/can-protocol.md).\n"
    "  --pack FILE            planner pack (.xdp), e.g. packs/pointmaze-giant-stitch.xdp\n"
    "  --can IF               CAN interface (default can0), CAN FD capable for trajectory chunks\n"
    "  --step-ms N            wall ms per 0.1 s plan step; must match the vehicle (default 100)\n"
    "  --loop-ms N            loop period (default 5)\n"
    "  --plan-deadline-ms N   Budget deadline of each plan call (default 200)\n"
    "  --state-timeout-ms N   state older than this -> safe stop (default 100)\n"
    "  --vehicle-timeout-ms N vehicle silent this long -> link lost (default 300)\n"
    "  --resume-ms N          link ok this long after a safe stop -> replan and resume (default 200)\n"
    "  --replan-distance-m D  replan when this far off the plan (default 1.5)\n"
    "  --method M             xdiffuser | cd | graph (default xdiffuser)\n"
    "  --ddim-steps N         0 = the pack's default\n"
    "  --candidates N         best-of-N samples, 1..40 (the planner's cap; default 1)\n"
    "  --run-for-s N          exit after N seconds (default: until SIGINT/SIGTERM)\n"
    "  --help                 this text\n"
    "Logs one line per event on stdout: (monotonic sec.usec) xdiffuserd <event> key=value...\n"
    "Plans run on a planner thread: the loop keeps its rates during a plan.\n"
    "Safe stop: at most state-timeout + one loop period after the last valid state.\n";

const char* value_of(int argc, char** argv, const char* name) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (strcmp(argv[i], name) == 0) return argv[i + 1];
  }
  return nullptr;
}

int fail(const char* what) {
  fprintf(stderr, "xdiffuserd: %s\n", what);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  static const char* const kFlags[] = {"--pack", "--can", "--step-ms", "--loop-ms", "--plan-deadline-ms",
                                       "--state-timeout-ms", "--vehicle-timeout-ms", "--resume-ms",
                                       "--replan-distance-m", "--method", "--ddim-steps", "--candidates",
                                       "--run-for-s", nullptr};
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      fputs(kUsage, stdout);
      return 0;
    }
    bool known = false;
    for (const char* const* f = kFlags; *f != nullptr; ++f) known = known || strcmp(argv[i], *f) == 0;
    if (!known || i + 1 >= argc) {
      fprintf(stderr, "xdiffuserd: unknown or incomplete option %s\n%s", argv[i], kUsage);
      return 2;
    }
    ++i;
  }
  const char* pack_path = value_of(argc, argv, "--pack");
  const char* ifname = value_of(argc, argv, "--can");
  if (ifname == nullptr) ifname = "can0";
  if (pack_path == nullptr) return fail("--pack is required (see --help)");

  auto u64 = [&](const char* name, uint64_t def, uint64_t lo, uint64_t hi, uint64_t* out) {
    const char* v = value_of(argc, argv, name);
    if (v == nullptr) {
      *out = def;
      return true;
    }
    if (parse_u64(v, lo, hi, out)) return true;
    fprintf(stderr, "xdiffuserd: %s must be an integer in %llu..%llu\n", name, static_cast<unsigned long long>(lo),
            static_cast<unsigned long long>(hi));
    return false;
  };
  uint64_t step_ms, loop_ms, deadline_ms, state_ms, vehicle_ms, resume_ms, ddim, candidates, run_for_s;
  if (!u64("--step-ms", 100, 1, 10000, &step_ms) || !u64("--loop-ms", 5, 1, 1000, &loop_ms) ||
      !u64("--plan-deadline-ms", 200, 1, 60000, &deadline_ms) ||
      !u64("--state-timeout-ms", 100, 1, 60000, &state_ms) ||
      !u64("--vehicle-timeout-ms", 300, 1, 60000, &vehicle_ms) || !u64("--resume-ms", 200, 0, 60000, &resume_ms) ||
      !u64("--ddim-steps", 0, 0, 1000, &ddim) ||
      !u64("--candidates", 1, 1, planners::PlannerConfig().max_candidates, &candidates) ||
      !u64("--run-for-s", 0, 0, 1000000, &run_for_s)) {
    return 2;
  }
  float replan_m = 1.5f;
  if (const char* v = value_of(argc, argv, "--replan-distance-m"); v != nullptr && !parse_float(v, 0.1f, 100.0f, &replan_m)) {
    return fail("--replan-distance-m must be in 0.1..100");
  }
  planners::Method method = planners::Method::kXDiffuser;
  if (const char* m = value_of(argc, argv, "--method"); m != nullptr) {
    if (strcmp(m, "xdiffuser") == 0) method = planners::Method::kXDiffuser;
    else if (strcmp(m, "cd") == 0) method = planners::Method::kCompositionalDiffusion;
    else if (strcmp(m, "graph") == 0) method = planners::Method::kGraphOnly;
    else return fail("--method must be xdiffuser, cd or graph");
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
  planners::PlannerConfig planner_config;
  size_t arena_bytes = 0;
  Status s = planners::Planner::arena_bytes(pack, planner_config, &arena_bytes);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: pack %s refused: %s\n", pack_path, status_name(s));
    return 2;
  }
  hal::VehicleLinkConfig link_config;
  link_config.state_timeout_us = state_ms * 1000;
  link_config.vehicle_timeout_us = vehicle_ms * 1000;
  const size_t link_bytes = hal::VehicleLink::arena_bytes(link_config);
  std::vector<uint64_t> link_memory(link_bytes / 8 + 1), planner_memory(arena_bytes / 8 + 1);
  Arena link_arena(link_memory.data(), link_memory.size() * 8);
  Arena planner_arena(planner_memory.data(), planner_memory.size() * 8);
  planners::Planner planner;
  s = planner.configure(pack, planner_arena, planner_config, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: planner configure failed: %s\n", status_name(s));
    return 2;
  }
  std::vector<uint64_t> core_memory(DaemonCore::arena_bytes(planner) / 8 + 1);
  Arena core_arena(core_memory.data(), core_memory.size() * 8);

  hal::SocketCanTransport can;
  hal::SocketCanConfig can_config;
  // Room for seconds of traffic should the loop ever stall (e.g. a whole-VM stall under
  // emulation): the backlog must not overflow the kernel's buffer.
  can_config.rx_buffer_bytes = 1u << 20;
  s = can.open(ifname, can_config);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: cannot open %s: %s (errno %d: %s)\n", ifname, status_name(s), can.last_errno(),
            strerror(can.last_errno()));
    return 3;
  }
  hal::VehicleLink link;
  s = link.configure(&can, link_config, &link_arena);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: link configure failed: %s\n", status_name(s));
    return 2;
  }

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
  install_stop_handlers();
  const uint64_t start_us = clock.now_us();
  uint64_t last_step_us = start_us, max_loop_gap_us = 0;
  while (!stop_requested()) {
    const uint64_t now = clock.now_us();
    if (run_for_s > 0 && now - start_us >= run_for_s * 1000000u) break;
    if (now - last_step_us > max_loop_gap_us) max_loop_gap_us = now - last_step_us;
    last_step_us = now;
    (void)core.step();
    sleep_us(loop_ms * 1000);
  }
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
