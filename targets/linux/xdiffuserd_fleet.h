// xdiffuserd --vehicles N (N >= 2): the fleet run (FleetCore, fleet_core.h) after main() parsed
// the flags and read the pack. Configures everything (may allocate), then loops with no heap.
#pragma once
#include <stdint.h>

#include "xd/rtcore/span.h"

namespace xd::targets {

struct FleetRunSettings {
  const char* ifname = "can0";
  const char* pack_path = "";
  uint32_t vehicles = 2;
  uint64_t step_ms = 100, loop_ms = 5, deadline_ms = 200, state_ms = 100, vehicle_ms = 300, resume_ms = 200;
  uint64_t run_for_s = 0;
  float replan_m = 1.0f;
  uint32_t ddim_steps = 0, candidates = 1;
};

// pack: 4-byte aligned, outlives the call. Returns the process exit code (0, 2 refused
// settings or configuration, 3 the CAN interface).
int run_fleet(const FleetRunSettings& settings, ByteSpan pack);

}  // namespace xd::targets
