#include "xdiffuserd_run.h"

#include <string.h>

#include "cli.h"
#include "daemon_core.h"
#include "plan_thread.h"
#include "xd/host/file_reader.h"
#include "xd/hal/posix_clock.h"

namespace xd::targets {

bool start_step_ok(Status status, const char* what) {
  if (status == Status::kOk) return true;
  fprintf(stderr, "xdiffuserd: %s: %s\n", what, status_name(status));
  return false;
}

int DaemonLinks::open(const DaemonSettings& st, uint32_t vehicles, bool drone, bool car) {
  hal::VehicleLinkConfig config;
  config.drone = drone;
  config.car = car;
  config.state_timeout_us = st.state_ms * 1000;
  config.vehicle_timeout_us = st.vehicle_ms * 1000;
  link_bytes_ = hal::VehicleLink::arena_bytes(config);
  memory_ = std::make_unique<HeapArena>(link_bytes_ * vehicles + 8 * vehicles);
  hal::SocketCanConfig can_config;
  can_config.rx_buffer_bytes = 1u << 20;  // seconds of traffic, should the loop ever stall (a whole-VM stall)
  for (uint32_t v = 0; v < vehicles; ++v) {
    config.vehicle = static_cast<uint8_t>(v);
    config.vehicle_node_id = hal::can::vehicle_node_id(static_cast<uint8_t>(v));
    Status s = cans_[v].open(st.ifname.c_str(), can_config);
    if (s != Status::kOk) {
      char why[128];
      cans_[v].describe_open_error(s, why, sizeof(why));
      fprintf(stderr, "xdiffuserd: cannot open %s: %s\n", st.ifname.c_str(), why);
      return 3;
    }
    s = links_[v].configure(&cans_[v], config, memory_->get());
    if (s != Status::kOk) {
      fprintf(stderr, "xdiffuserd: link %u configure failed: %s\n", v, status_name(s));
      return 2;
    }
    pointers_[v] = &links_[v];
    count_ = v + 1;
  }
  return 0;
}

void DaemonLinks::log_stats(StdoutLog* log, const Clock& clock) const {
  for (uint32_t v = 0; v < count_; ++v) {
    const hal::LinkStats& ls = links_[v].stats();
    char vehicle[16] = "";
    if (count_ > 1) snprintf(vehicle, sizeof(vehicle), "vehicle=%u ", v);
    char detail[320];
    snprintf(detail, sizeof(detail),
             "%srx=%u accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u "
             "resyncs=%u commands_dropped=%u kernel_drops=%u",
             vehicle, ls.rx_frames, ls.decode.accepted, ls.decode.bad_crc, ls.decode.lost, ls.decode.repeated,
             ls.decode.stale, ls.decode.out_of_range, ls.decode.bad_length, ls.decode.resyncs,
             ls.commands_dropped, cans_[v].kernel_drops());
    log->on_event(clock.now_us(), "link_stats", detail);
  }
}

int run_daemon(const DaemonSettings& st) {
  if (st.vehicles > 1 && st.method != planners::Method::kXDiffuser) {
    fprintf(stderr, "xdiffuserd: --vehicles %u plans with pp-xdiffuser: --method must be xdiffuser\n",
            st.vehicles);
    return 2;
  }
  if (!st.mission_path.empty() &&
      (st.vehicles > 1 || st.method == planners::Method::kCompositionalDiffusion)) {
    fprintf(stderr, "xdiffuserd: --mission flies one drone with --method xdiffuser or graph\n");
    return 2;
  }
  hal::PosixClock clock;
  StdoutLog("xdiffuserd").clocks(clock.now_us());
  std::vector<uint8_t> pack_bytes;
  const std::string read_error =
      host::read_whole_file(st.pack_path.c_str(), host::kMaxPackFileBytes, &pack_bytes);
  if (!read_error.empty()) {
    fprintf(stderr, "xdiffuserd: cannot read the pack: %s\n", read_error.c_str());
    return 2;
  }
  // The planners want 4-byte alignment: copy into a word buffer.
  std::vector<uint32_t> pack_words((pack_bytes.size() + 3) / 4);
  memcpy(pack_words.data(), pack_bytes.data(), pack_bytes.size());
  const ByteSpan pack(reinterpret_cast<const uint8_t*>(pack_words.data()), pack_bytes.size());
  if (!st.mission_path.empty()) return run_drone(st, pack);
  return st.vehicles > 1 ? run_fleet(st, pack) : run_single(st, pack);
}

int run_single(const DaemonSettings& st, ByteSpan pack) {
  hal::PosixClock clock;
  StdoutLog log("xdiffuserd");
  SizedPlanner<planners::Planner> sized;
  if (!sized.configure(pack, planners::PlannerConfig(), &clock, st.pack_path.c_str())) return 2;
  planners::Planner& planner = sized.planner;

  DaemonConfig config;
  config.follower.env_step_us = st.step_ms * 1000;
  config.safe_stop_bound_us = st.safe_stop_bound_us();
  // A new target every env step at least (50 Hz by default): the vehicle moves one plan state
  // per step, so a slower setpoint stream would make it lag behind the plan.
  config.setpoint_period_us = st.step_ms * 1000 < 20000 ? st.step_ms * 1000 : 20000;
  config.plan_deadline_us = st.deadline_ms * 1000;
  config.resume_after_us = st.resume_ms * 1000;
  config.follower.replan_distance_m = st.replan_m;
  config.request.method = st.method;
  config.request.ddim_steps = st.ddim_steps;
  config.request.candidates = st.candidates;
  config.request.link_k = planner.pack().meta().graph_k;
  if (planner.check_request(config.request) != Status::kOk) {
    fprintf(stderr,
            "xdiffuserd: the planner refuses these settings (--candidates 1..%u, --ddim-steps 0..%u)\n",
            planner.config().max_candidates, planner.pack().meta().diffusion_steps_t);
    return 2;
  }
  const bool car = is_car_pack(planner);  // CarState in, CarSetpoint out
  DaemonLinks links;
  const int link_rc = links.open(st, 1, false, car);
  if (link_rc != 0) return link_rc;
  ThreadPlanWorker worker;
  if (!start_step_ok(worker.start(&planner, &clock), "cannot start the planner thread")) return 2;
  HeapArena core_memory(DaemonCore::arena_bytes(planner));
  DaemonCore core;
  if (!start_step_ok(
          core.configure(links.link(0), links.link(0), &worker, &clock, config, &log, core_memory.get()),
          "core configure failed")) {
    return 2;
  }
  char detail[320];
  snprintf(detail, sizeof(detail),
           "can=%s pack=%s env=%s vehicle=%s arena_kib=%zu step_ms=%llu state_timeout_ms=%llu "
           "plan_deadline_ms=%llu stop_bound_ms=%llu",
           st.ifname.c_str(), st.pack_path.c_str(), planner.pack().meta().env, car ? "car" : "point",
           (sized.arena_bytes + links.bytes_per_link()) / 1024, static_cast<unsigned long long>(st.step_ms),
           static_cast<unsigned long long>(st.state_ms), static_cast<unsigned long long>(st.deadline_ms),
           static_cast<unsigned long long>(st.state_ms + st.loop_ms));
  log.on_event(clock.now_us(), "ready", detail);

  // ---- real-time loop: no heap from here on ----
  const uint64_t max_loop_gap_us = run_loop(
      clock, st.loop_ms, st.run_for_s, [](void* c) { (void)static_cast<DaemonCore*>(c)->step(); }, &core);
  worker.stop();

  const DaemonStats& s = core.stats();
  snprintf(
      detail, sizeof(detail),
      "plans=%u replans=%u plan_failures=%u cut_short=%u overruns=%u max_plan_ms=%.1f safe_stops=%u "
      "resumes=%u "
      "max_stop_latency_ms=%.1f stop_bound_violations=%u reached=%u commands=%u duplicates=%u setpoints=%u "
      "chunks=%u tx_failures=%u max_loop_gap_ms=%.1f",
      s.plans, s.replans, s.plan_failures, s.plans_cut_short, s.plan_overruns,
      static_cast<double>(s.max_plan_us) / 1000.0, s.safe_stops, s.resumes,
      static_cast<double>(s.max_stop_latency_us) / 1000.0, s.stop_bound_violations, s.missions_reached,
      s.commands, s.duplicate_commands, s.setpoints_sent, s.chunks_sent, s.tx_failures,
      static_cast<double>(max_loop_gap_us) / 1000.0);
  log.on_event(clock.now_us(), "stats", detail);
  links.log_stats(&log, clock);
  return 0;
}

}  // namespace xd::targets
