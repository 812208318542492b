// xdiffuserd's CAN side, the same for its three runs (single vehicle, fleet, drone): open the
// SocketCAN interface and configure a VehicleLink on it. Start-up only (not real-time).
#pragma once
#include <stdint.h>

#include "xd/hal/socketcan.h"
#include "xd/hal/vehicle_link.h"
#include "xd/rtcore/arena.h"

namespace xd::targets {

// Opens ifname with a 1 MiB receive buffer (seconds of traffic, should the loop ever stall, e.g.
// a whole-VM stall under emulation) and configures *link on *can from arena. Returns 0, or the
// daemon's exit code with the reason on stderr: 3 the interface would not open, 2 the link
// refused its configuration (vehicle names it in the message when >= 0).
int open_daemon_link(const char* ifname, const hal::VehicleLinkConfig& config, Arena* arena,
                     hal::SocketCanTransport* can, hal::VehicleLink* link, int vehicle = -1);

}  // namespace xd::targets
