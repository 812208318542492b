#include "xdiffuserd_fleet.h"

#include <stdio.h>
#include <string.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "cli.h"
#include "daemon_link.h"
#include "fleet_core.h"
#include "fleet_thread.h"
#include "log_line.h"
#include "xd/hal/arena_sizing.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"

namespace xd::targets {

int run_fleet(const FleetRunSettings& st, ByteSpan pack) {
  hal::PosixClock clock;
  StdoutLog log("xdiffuserd");  // main() printed the clock line already

  // ---- configure (may allocate) ----
  planners::MultiAgentConfig planner_config;
  planner_config.prioritized.max_agents = st.vehicles;
  // Arena sizes from a measuring dry run of configure (hal/arena_sizing.h), not the formula.
  size_t planner_bytes = 0;
  auto dry_run = std::make_unique<planners::MultiAgentPlanner>();
  Status s = hal::dry_run_arena_bytes(
      [&](Arena& arena) { return dry_run->configure(pack, arena, planner_config, &clock); }, &planner_bytes);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: pack %s refused: %s\n", st.pack_path, status_name(s));
    return 2;
  }
  std::vector<std::max_align_t> planner_memory(planner_bytes / sizeof(std::max_align_t) + 1);
  Arena planner_arena(planner_memory.data(), planner_bytes);
  planners::MultiAgentPlanner planner;
  s = planner.configure(pack, planner_arena, planner_config, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: multi-agent planner configure failed: %s\n", status_name(s));
    return 2;
  }
  const planners::PackMeta& meta = planner.pack().meta();

  // One socket per vehicle on the same interface: each link's kernel filters pass only its own
  // vehicle's ids, so no link ever reads another's frames.
  hal::VehicleLinkConfig link_config;
  link_config.state_timeout_us = st.state_ms * 1000;
  link_config.vehicle_timeout_us = st.vehicle_ms * 1000;
  const size_t link_bytes = hal::VehicleLink::arena_bytes(link_config);
  std::vector<uint64_t> link_memory((link_bytes * st.vehicles) / 8 + st.vehicles + 1);
  Arena link_arena(link_memory.data(), link_memory.size() * 8);
  hal::SocketCanTransport cans[kMaxFleet];
  hal::VehicleLink links[kMaxFleet];
  hal::VehicleLink* link_ptrs[kMaxFleet] = {};
  for (uint32_t v = 0; v < st.vehicles; ++v) {
    hal::VehicleLinkConfig c = link_config;
    c.vehicle = static_cast<uint8_t>(v);
    c.vehicle_node_id = hal::can::vehicle_node_id(static_cast<uint8_t>(v));
    const int link_rc = open_daemon_link(st.ifname, c, &link_arena, &cans[v], &links[v], static_cast<int>(v));
    if (link_rc != 0) return link_rc;
    link_ptrs[v] = &links[v];
  }

  FleetConfig config;
  config.vehicles = st.vehicles;
  config.follower.env_step_us = st.step_ms * 1000;
  config.follower.replan_distance_m = st.replan_m;
  config.safe_stop_bound_us = (st.state_ms + st.loop_ms) * 1000 + 5000;
  config.setpoint_period_us = st.step_ms * 1000 < 20000 ? st.step_ms * 1000 : 20000;
  config.plan_deadline_us = st.deadline_ms * 1000;
  config.resume_after_us = st.resume_ms * 1000;
  config.request.method = planners::MultiAgentMethod::kPrioritized;
  config.request.single.ddim_steps = st.ddim_steps;
  config.request.single.candidates = st.candidates;
  config.request.single.link_k = meta.graph_k;
  config.request.search.link_k = meta.graph_k;
  config.request.search.link_max_cost = meta.graph_alpha;
  config.request.search.delta_m = 2.0f;  // delta 1.4 m + a margin for tracking lag (docs/multi-agent.md)
  if (planner.single().check_request(config.request.single) != Status::kOk) {
    fprintf(stderr,
            "xdiffuserd: the planner refuses these settings (--candidates 1..%u, --ddim-steps 0..%u)\n",
            planner.single().config().max_candidates, meta.diffusion_steps_t);
    return 2;
  }
  std::vector<uint64_t> core_memory(FleetCore::arena_bytes(planner, st.vehicles) / 8 + 1);
  Arena core_arena(core_memory.data(), core_memory.size() * 8);
  ThreadFleetWorker worker;
  s = worker.start(&planner, &clock);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: cannot start the planner thread: %s\n", status_name(s));
    return 2;
  }
  FleetCore core;
  s = core.configure(link_ptrs, st.vehicles, &worker, &clock, config, &log, &core_arena);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: fleet core configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[320];
  snprintf(detail, sizeof(detail),
           "can=%s pack=%s env=%s vehicles=%u method=pp-xdiffuser arena_kib=%zu step_ms=%llu "
           "state_timeout_ms=%llu "
           "plan_deadline_ms=%llu stop_bound_ms=%llu",
           st.ifname, st.pack_path, meta.env, st.vehicles, (planner_bytes + link_bytes * st.vehicles) / 1024,
           static_cast<unsigned long long>(st.step_ms), static_cast<unsigned long long>(st.state_ms),
           static_cast<unsigned long long>(st.deadline_ms),
           static_cast<unsigned long long>(st.state_ms + st.loop_ms));
  log.on_event(clock.now_us(), "ready", detail);

  // ---- real-time loop: no heap from here on ----
  const uint64_t max_loop_gap_us = run_loop(
      clock, st.loop_ms, st.run_for_s, [](void* c) { (void)static_cast<FleetCore*>(c)->step(); }, &core);
  worker.stop();

  const FleetStats& fs = core.stats();
  snprintf(detail, sizeof(detail),
           "vehicles=%u plans=%u replans=%u plan_failures=%u overruns=%u discarded=%u parked_agents=%u "
           "max_plan_ms=%.1f safe_stops=%u resumes=%u max_stop_latency_ms=%.1f stop_bound_violations=%u "
           "reached=%u "
           "commands=%u duplicates=%u setpoints=%u chunks=%u tx_failures=%u max_loop_gap_ms=%.1f",
           st.vehicles, fs.plans, fs.replans, fs.plan_failures, fs.plan_overruns, fs.plans_discarded,
           fs.parked_agents, static_cast<double>(fs.max_plan_us) / 1000.0, fs.safe_stops, fs.resumes,
           static_cast<double>(fs.max_stop_latency_us) / 1000.0, fs.stop_bound_violations,
           fs.missions_reached, fs.commands, fs.duplicate_commands, fs.setpoints_sent, fs.chunks_sent,
           fs.tx_failures, static_cast<double>(max_loop_gap_us) / 1000.0);
  log.on_event(clock.now_us(), "stats", detail);
  for (uint32_t v = 0; v < st.vehicles; ++v) {
    const hal::LinkStats& ls = links[v].stats();
    snprintf(
        detail, sizeof(detail),
        "vehicle=%u rx=%u accepted=%u bad_crc=%u lost=%u repeated=%u stale=%u out_of_range=%u bad_length=%u "
        "resyncs=%u commands_dropped=%u kernel_drops=%u",
        v, ls.rx_frames, ls.decode.accepted, ls.decode.bad_crc, ls.decode.lost, ls.decode.repeated,
        ls.decode.stale, ls.decode.out_of_range, ls.decode.bad_length, ls.decode.resyncs, ls.commands_dropped,
        cans[v].kernel_drops());
    log.on_event(clock.now_us(), "link_stats", detail);
  }
  return 0;
}

}  // namespace xd::targets
