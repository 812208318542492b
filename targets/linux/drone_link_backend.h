// The drone's link backend of xdiffuserd --mission, chosen by --link: CAN (DaemonLinks: SocketCAN +
// VehicleLink, docs/can-protocol.md) or MAVLink 2 over UDP (UdpTransport + MavlinkLink,
// docs/mavlink.md). Either way DroneCore gets one object that is both its MissionLink and its
// drone hal::Vehicle. Start-up only (not real-time): opening allocates the link's arena.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <memory>

#include "xd/hal/mavlink_link.h"
#include "xd/hal/udp_transport.h"
#include "xdiffuserd_run.h"

namespace xd::targets {

class DroneLinkBackend {
 public:
  // Returns 0, or the daemon's exit code with the reason on stderr: 3 the interface or socket
  // would not open, 2 the link refused its configuration.
  int open(const DaemonSettings& settings);
  hal::MissionLink* mission();
  hal::Vehicle* vehicle();
  // "can=can0" or "link=mavlink udp=HOST:PORT port=... sysid=... compid=... signed=0|1", for the ready line.
  void describe(char* out, size_t out_bytes) const;
  // The link_stats line(s).
  void log_stats(StdoutLog* log, const Clock& clock) const;

 private:
  bool mavlink_ = false;
  const DaemonSettings* settings_ = nullptr;
  DaemonLinks can_;
  hal::UdpTransport udp_;
  hal::MavlinkLink link_;
  std::unique_ptr<HeapArena> memory_;
};

}  // namespace xd::targets
