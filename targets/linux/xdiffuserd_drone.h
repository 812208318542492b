// xdiffuserd --mission FILE: the drone run (DroneCore, drone_core.h) after main() parsed the flags
// and read the pack. Loads the mission, configures everything (may allocate), then loops with no
// heap; the tour and every window's plan run on the planner thread (drone_thread.h).
#pragma once
#include <stdint.h>

#include "drone_link_backend.h"
#include "xd/rtcore/span.h"

namespace xd::targets {

struct DroneRunSettings {
  const char* ifname = "can0";
  LinkKind link = LinkKind::kCan;              // --link can | mavlink
  const char* udp_endpoint = "0.0.0.0:14540";  // --link mavlink: --udp HOST:PORT to listen on
  uint8_t mavlink_system_id = 1;
  const uint8_t* mavlink_secret = nullptr;  // --mavlink-key-file: sign and require signatures
  const char* pack_path = "";
  const char* mission_path = "";
  uint8_t mission_id = 1;
  bool tour_only = false;  // --method graph
  uint64_t loop_ms = 5, deadline_ms = 1000, state_ms = 100, vehicle_ms = 300, resume_ms = 200;
  uint64_t tour_budget_ms = 1000, run_for_s = 0;
  uint32_t tour_rounds = 2000, ddim_steps = 0;
  float coverage_radius_m = 0.5f;
};

// pack: 4-byte aligned, outlives the call. Returns the process exit code (0, 2 refused settings,
// pack or mission, 3 the CAN interface or the UDP socket).
int run_drone(const DroneRunSettings& settings, ByteSpan pack);

}  // namespace xd::targets
