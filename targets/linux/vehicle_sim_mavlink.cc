#include "vehicle_sim_mavlink.h"

#include <stdio.h>
#include <string.h>

#include "drone_sim_run.h"
#include "mavlink_key.h"
#include "mavlink_drone_sim_core.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/udp_transport.h"

namespace xd::targets {

int run_mavlink_drone(const MavlinkDroneArgs& args) {
  sim::Bridge bridge;
  std::unique_ptr<sim::DroneWorld> drone_world;
  if (const int code = make_drone_world(args.bridge_seed, args.start, &bridge, &drone_world); code != 0)
    return code;
  sim::DroneWorld& world = *drone_world;
  const sim::Vec3 p = args.start;

  hal::PosixClock clock;
  StdoutLog log("xd_vehicle_sim");
  log.clocks(clock.now_us());
  hal::UdpTransport udp;
  Status s = udp.open_client(args.udp_endpoint, 1u << 20);
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: cannot open udp toward %s: %s (errno %d: %s)\n", args.udp_endpoint,
            status_name(s), udp.last_errno(), strerror(udp.last_errno()));
    return s == Status::kInvalidArgument ? 2 : 3;
  }
  MavlinkDroneSimConfig config;
  config.state_period_us = args.state_ms * 1000;
  config.model.setpoint_timeout_us = args.timeout_ms * 1000;
  config.system_id = args.system_id;
  config.signing_secret = args.secret;
  config.signing_time_offset_10us = mavlink_signing_offset_10us(clock.now_us());
  MavlinkDroneSimCore core;
  s = core.configure(&udp, &world, config, &log, clock.now_us());
  if (s != Status::kOk) {
    fprintf(stderr, "xd_vehicle_sim: configure failed: %s\n", status_name(s));
    return 2;
  }
  char detail[320];
  snprintf(detail, sizeof(detail),
           "link=mavlink udp=%s local_port=%u sysid=%u signed=%d world=drone bridge_seed=%llu x=%.3f y=%.3f "
           "z=%.3f "
           "setpoint_timeout_ms=%llu",
           args.udp_endpoint, udp.local_port(), args.system_id, args.secret != nullptr ? 1 : 0,
           static_cast<unsigned long long>(args.bridge_seed), static_cast<double>(p.x),
           static_cast<double>(p.y), static_cast<double>(p.z),
           static_cast<unsigned long long>(args.timeout_ms));
  log.on_event(clock.now_us(), "ready", detail);

  run_drone_sim(core, clock, log, args.run_for_s);
  const MavlinkDroneSimStats& st = core.stats();
  const sim::Vec3 q = core.drone().position_m();
  snprintf(
      detail, sizeof(detail),
      "x=%.3f y=%.3f z=%.3f steps=%u holding_steps=%u setpoints=%u setpoints_refused=%u holds=%u resumes=%u "
      "contact_steps=%u contact_s=%.2f tx=%u tx_failures=%u",
      static_cast<double>(q.x), static_cast<double>(q.y), static_cast<double>(q.z), st.steps,
      st.holding_steps, st.setpoints, st.setpoints_refused, st.holds, st.resumes, world.contact_steps(0),
      static_cast<double>(world.contact_s(0)), st.tx_frames, st.tx_failures);
  log.on_event(clock.now_us(), "stats", detail);
  snprintf(detail, sizeof(detail),
           "accepted=%u skipped_bytes=%u bad_crc=%u bad_length=%u unknown_id=%u lost=%u foreign=%u "
           "unsigned=%u bad_signature=%u replayed=%u planner_heartbeats=%u rx_errors=%u",
           st.parser.frames, st.parser.skipped_bytes, st.parser.bad_crc, st.parser.bad_length,
           st.parser.unknown_id, st.lost, st.foreign, st.parser.unsigned_frames, st.parser.bad_signature,
           st.parser.replayed, st.planner_heartbeats, st.rx_errors);
  log.on_event(clock.now_us(), "link_stats", detail);
  return 0;
}

}  // namespace xd::targets
