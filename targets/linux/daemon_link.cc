#include "daemon_link.h"

#include <stdio.h>
#include <string.h>

namespace xd::targets {

int open_daemon_link(const char* ifname, const hal::VehicleLinkConfig& config, Arena* arena,
                     hal::SocketCanTransport* can, hal::VehicleLink* link, int vehicle) {
  hal::SocketCanConfig can_config;
  can_config.rx_buffer_bytes = 1u << 20;
  Status s = can->open(ifname, can_config);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: cannot open %s: %s (errno %d: %s)\n", ifname, status_name(s),
            can->last_errno(), strerror(can->last_errno()));
    return 3;
  }
  s = link->configure(can, config, arena);
  if (s != Status::kOk) {
    if (vehicle >= 0) {
      fprintf(stderr, "xdiffuserd: link %d configure failed: %s\n", vehicle, status_name(s));
    } else {
      fprintf(stderr, "xdiffuserd: link configure failed: %s\n", status_name(s));
    }
    return 2;
  }
  return 0;
}

}  // namespace xd::targets
