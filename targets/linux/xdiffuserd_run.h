// xdiffuserd's three runs after main() parsed the flags, and the start-up path they share.
//   run_single  one vehicle: DaemonCore (daemon_core.h); a car with a car pack (env carmaze-...)
//   run_fleet   --vehicles N > 1: FleetCore (fleet_core.h), joint pp-xdiffuser plans
//   run_drone   --mission FILE: DroneCore (drone_core.h), an inspection mission
// Start-up (may allocate): the pack is read once; each planner's arena is sized by a measuring
// dry run of its own configure (host/arena_sizing.h), not by an upper-bound formula; the links
// open one socket per vehicle; every refusal is one "xdiffuserd: ..." line on stderr and exit
// code 2 (3: the CAN interface would not open). Then the run loops with no heap (run_loop,
// cli.h) until SIGINT/SIGTERM or --run-for-s, and logs its stats.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "log_line.h"
#include "xd/host/arena_sizing.h"
#include "xd/hal/socketcan.h"
#include "xd/hal/vehicle_link.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

// Every flag of xdiffuserd (`xdiffuserd --help` says what each means); the drone's only in
// drone mode.
struct DaemonSettings {
  std::string pack_path, ifname = "can0", mission_path;
  planners::Method method = planners::Method::kXDiffuser;
  uint32_t vehicles = 1;
  uint64_t step_ms = 100, loop_ms = 5, deadline_ms = 200, state_ms = 100, vehicle_ms = 300, resume_ms = 200;
  uint64_t run_for_s = 0;
  float replan_m = 1.0f;
  uint32_t ddim_steps = 0, candidates = 1;
  uint8_t mission_id = 1;
  uint64_t tour_budget_ms = 1000;
  uint32_t tour_rounds = 2000;
  float coverage_radius_m = 0.5f;
  uint32_t velocity_window_env_steps = 4;  // the setpoint velocity (planners/setpoint_velocity.h)
  float dwell_reach_m = 0.2f;              // a window must pass this close to its dwells (0: no check)
  // The drone's link: "can" (ifname) or "mavlink" (MAVLink 2 over UDP, docs/mavlink.md).
  std::string link = "can", udp_endpoint = "0.0.0.0:14540";
  uint8_t mavlink_system_id = 1;
  const uint8_t* mavlink_secret = nullptr;  // --mavlink-key-file: 32 bytes, or null (unsigned)

  // The stop bound each core checks: state timeout + one loop period + 5 ms of scheduling margin.
  uint64_t safe_stop_bound_us() const { return (state_ms + loop_ms) * 1000 + 5000; }
};

// Reads the pack, picks the run, returns the process exit code.
int run_daemon(const DaemonSettings& settings);
// pack: 4-byte aligned, outlives the call. Exit codes as above.
int run_single(const DaemonSettings& settings, ByteSpan pack);
int run_fleet(const DaemonSettings& settings, ByteSpan pack);
int run_drone(const DaemonSettings& settings, ByteSpan pack);

// kOk: true. Otherwise prints "xdiffuserd: WHAT: STATUS" and returns false.
bool start_step_ok(Status status, const char* what);

// Heap memory for an arena, zeroed, max_align_t aligned, at least `bytes`.
class HeapArena {
 public:
  explicit HeapArena(size_t bytes)
      : words_(bytes / sizeof(std::max_align_t) + 1),
        arena_(words_.data(), words_.size() * sizeof(std::max_align_t)) {}
  Arena* get() { return &arena_; }

 private:
  std::vector<std::max_align_t> words_;
  Arena arena_;
};

// A planner (planners::Planner or MultiAgentPlanner) configured on the pack in an arena of the
// size a dry run of the same configure measured. The refusal is printed.
template <typename Planner>
struct SizedPlanner {
  template <typename Config>
  bool configure(ByteSpan pack, const Config& config, const Clock* clock, const char* pack_path) {
    auto dry_run = std::make_unique<Planner>();
    const Status s = host::dry_run_arena_bytes(
        [&](Arena& a) { return dry_run->configure(pack, a, config, clock); }, &arena_bytes);
    if (s != Status::kOk) {
      fprintf(stderr, "xdiffuserd: pack %s refused: %s\n", pack_path, status_name(s));
      return false;
    }
    memory = std::make_unique<HeapArena>(arena_bytes);
    return start_step_ok(planner.configure(pack, *memory->get(), config, clock), "planner configure failed");
  }
  std::unique_ptr<HeapArena> memory;
  size_t arena_bytes = 0;
  Planner planner;
};

// The daemon's side of the bus: one VehicleLink per vehicle, each on its own socket on the same
// interface (each link's kernel filters pass only its vehicle's ids, so no link reads another's).
class DaemonLinks {
 public:
  // Opens `vehicles` links (vehicle index v, its node id) with the settings' timeouts, a drone
  // link when drone, a car link when car. Returns 0, or the exit code with the reason printed: 3
  // the interface would not open, 2 a link refused its configuration.
  int open(const DaemonSettings& settings, uint32_t vehicles, bool drone, bool car = false);
  hal::VehicleLink* link(uint32_t v) { return &links_[v]; }
  hal::VehicleLink** all() { return pointers_; }
  size_t bytes_per_link() const { return link_bytes_; }
  // One link_stats event per link (with "vehicle=N " when there are several).
  void log_stats(StdoutLog* log, const Clock& clock) const;

 private:
  hal::SocketCanTransport cans_[hal::can::kMaxVehicles];
  hal::VehicleLink links_[hal::can::kMaxVehicles];
  hal::VehicleLink* pointers_[hal::can::kMaxVehicles] = {};
  std::unique_ptr<HeapArena> memory_;
  size_t link_bytes_ = 0;
  uint32_t count_ = 0;
};

}  // namespace xd::targets
