#include <string.h>

#include "cli.h"
#include "fleet_core.h"
#include "fleet_thread.h"
#include "xd/hal/posix_clock.h"
#include "xdiffuserd_run.h"

namespace xd::targets {

int run_fleet(const DaemonSettings& st, ByteSpan pack) {
  hal::PosixClock clock;
  StdoutLog log("xdiffuserd");
  planners::MultiAgentConfig planner_config;
  planner_config.prioritized.max_agents = st.vehicles;
  SizedPlanner<planners::MultiAgentPlanner> sized;
  if (!sized.configure(pack, planner_config, &clock, st.pack_path.c_str())) return 2;
  planners::MultiAgentPlanner& planner = sized.planner;
  const planners::PackMeta& meta = planner.pack().meta();
  if (strncmp(meta.env, "carmaze-", 8) == 0) {
    fprintf(stderr, "xdiffuserd: %s drives a car: a fleet of cars is not supported (one car: --vehicles 1)\n",
            st.pack_path.c_str());
    return 2;
  }

  FleetConfig config;
  config.vehicles = st.vehicles;
  config.follower.env_step_us = st.step_ms * 1000;
  config.follower.replan_distance_m = st.replan_m;
  config.safe_stop_bound_us = st.safe_stop_bound_us();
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
  DaemonLinks links;
  const int link_rc = links.open(st, st.vehicles, false);
  if (link_rc != 0) return link_rc;
  ThreadFleetWorker worker;
  if (!start_step_ok(worker.start(&planner, &clock), "cannot start the planner thread")) return 2;
  HeapArena core_memory(FleetCore::arena_bytes(planner, st.vehicles));
  FleetCore core;
  if (!start_step_ok(
          core.configure(links.all(), st.vehicles, &worker, &clock, config, &log, core_memory.get()),
          "fleet core configure failed")) {
    return 2;
  }
  char detail[320];
  snprintf(detail, sizeof(detail),
           "can=%s pack=%s env=%s vehicles=%u method=pp-xdiffuser arena_kib=%zu step_ms=%llu "
           "state_timeout_ms=%llu plan_deadline_ms=%llu stop_bound_ms=%llu",
           st.ifname.c_str(), st.pack_path.c_str(), meta.env, st.vehicles,
           (sized.arena_bytes + links.bytes_per_link() * st.vehicles) / 1024,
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
           "reached=%u commands=%u duplicates=%u setpoints=%u chunks=%u tx_failures=%u max_loop_gap_ms=%.1f",
           st.vehicles, fs.plans, fs.replans, fs.plan_failures, fs.plan_overruns, fs.plans_discarded,
           fs.parked_agents, static_cast<double>(fs.max_plan_us) / 1000.0, fs.safe_stops, fs.resumes,
           static_cast<double>(fs.max_stop_latency_us) / 1000.0, fs.stop_bound_violations,
           fs.missions_reached, fs.commands, fs.duplicate_commands, fs.setpoints_sent, fs.chunks_sent,
           fs.tx_failures, static_cast<double>(max_loop_gap_us) / 1000.0);
  log.on_event(clock.now_us(), "stats", detail);
  links.log_stats(&log, clock);
  return 0;
}

}  // namespace xd::targets
