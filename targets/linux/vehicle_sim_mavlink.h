// xd_vehicle_sim --world drone --link mavlink: the drone among the bridge as a MAVLink 2
// autopilot over UDP (MavlinkDroneSimCore), sending to the planner at --udp HOST:PORT.
#pragma once
#include <stdint.h>

#include "xd/sim/drone_world.h"

namespace xd::targets {

struct MavlinkDroneArgs {
  const char* udp_endpoint;  // the planner's HOST:PORT
  uint64_t bridge_seed;
  sim::Vec3 start;
  uint64_t state_ms, timeout_ms, run_for_s;
  uint8_t system_id;
  const uint8_t* secret;  // 32 bytes, or null: unsigned
};

// Returns the exit code: 0, 2 a bad start or setting, 3 the socket would not open.
int run_mavlink_drone(const MavlinkDroneArgs& args);

}  // namespace xd::targets
