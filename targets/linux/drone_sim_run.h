// What xd_vehicle_sim's two drone links share (CAN: vehicle_sim_main.cc; MAVLink 2:
// vehicle_sim_mavlink.cc): the bridge world with the drone at its start, and the real-time loop
// that polls the link's simulator core. Host only (allocates the world).
#pragma once
#include <stdint.h>
#include <stdio.h>

#include <memory>

#include "cli.h"
#include "log_line.h"
#include "xd/hal/posix_clock.h"
#include "xd/sim/bridge.h"
#include "xd/sim/drone_world.h"

namespace xd::targets {

// Generates the bridge of bridge_seed into *bridge (which must outlive *world) and one drone
// (vehicle 0) at rest at start. Returns 0, or 2 after printing why: the bridge cannot be
// generated, or the start is outside the [0, size]^3 world or inside a part.
int make_drone_world(uint64_t bridge_seed, sim::Vec3 start, sim::Bridge* bridge,
                     std::unique_ptr<sim::DroneWorld>* world);

// Polls core in real time (waking at least every millisecond) until SIGINT/SIGTERM or run_for_s
// seconds (0: no limit), with a "pose" line every second. Core: DroneSimCore or
// MavlinkDroneSimCore (poll, next_due_us, drone, following, stats().steps).
template <typename Core>
void run_drone_sim(Core& core, const hal::PosixClock& clock, StdoutLog& log, uint64_t run_for_s) {
  install_stop_handlers();
  const uint64_t start_us = clock.now_us();
  uint64_t next_pose_us = start_us + 1000000;
  char detail[160];
  while (!stop_requested()) {
    const uint64_t now = clock.now_us();
    if (run_for_s > 0 && now - start_us >= run_for_s * 1000000u) break;
    (void)core.poll(now);
    if (now >= next_pose_us) {
      const sim::Vec3 q = core.drone().position_m();
      snprintf(detail, sizeof(detail), "x=%.3f y=%.3f z=%.3f following=%d steps=%u contact_steps=%u",
               static_cast<double>(q.x), static_cast<double>(q.y), static_cast<double>(q.z),
               core.following() ? 1 : 0, core.stats().steps, core.drone().contact_steps());
      log.on_event(now, "pose", detail);
      next_pose_us += 1000000;
    }
    const uint64_t due = core.next_due_us();
    const uint64_t after = clock.now_us();
    sleep_us(due > after ? (due - after < 1000 ? due - after : 1000) : 0);
  }
}

}  // namespace xd::targets
