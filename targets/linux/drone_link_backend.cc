#include "drone_link_backend.h"

#include <stdio.h>
#include <string.h>

#include "mavlink_key.h"
#include "xd/hal/posix_clock.h"

namespace xd::targets {

int DroneLinkBackend::open(const DaemonSettings& settings) {
  settings_ = &settings;
  mavlink_ = settings.link == "mavlink";
  if (!mavlink_) return can_.open(settings, 1, true);
  hal::MavlinkLinkConfig config;
  config.system_id = settings.mavlink_system_id;
  config.vehicle_system_id = settings.mavlink_system_id;
  config.mission_id = settings.mission_id;
  config.state_timeout_us = settings.state_ms * 1000;
  config.vehicle_timeout_us = settings.vehicle_ms * 1000;
  config.signing_secret = settings.mavlink_secret;
  config.signing_link_id = 0;
  config.signing_time_offset_10us = mavlink_signing_offset_10us(hal::PosixClock().now_us());
  memory_ = std::make_unique<HeapArena>(hal::MavlinkLink::arena_bytes(config));
  Status s = udp_.open_server(settings.udp_endpoint.c_str(), 1u << 20);
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: cannot listen on udp %s: %s (errno %d: %s)\n", settings.udp_endpoint.c_str(),
            status_name(s), udp_.last_errno(), strerror(udp_.last_errno()));
    return s == Status::kInvalidArgument ? 2 : 3;
  }
  s = link_.configure(&udp_, config, memory_->get());
  if (s != Status::kOk) {
    fprintf(stderr, "xdiffuserd: mavlink link configure failed: %s\n", status_name(s));
    return 2;
  }
  return 0;
}

hal::MissionLink* DroneLinkBackend::mission() {
  return mavlink_ ? static_cast<hal::MissionLink*>(&link_) : can_.link(0);
}

hal::Vehicle* DroneLinkBackend::vehicle() {
  return mavlink_ ? static_cast<hal::Vehicle*>(&link_) : can_.link(0);
}

void DroneLinkBackend::describe(char* out, size_t out_bytes) const {
  if (!mavlink_) {
    (void)snprintf(out, out_bytes, "can=%s", settings_->ifname.c_str());
  } else {
    (void)snprintf(out, out_bytes, "link=mavlink udp=%s port=%u sysid=%u compid=%u signed=%d",
                   settings_->udp_endpoint.c_str(), udp_.local_port(), settings_->mavlink_system_id,
                   hal::mavlink::kCompIdOnboardComputer, settings_->mavlink_secret != nullptr ? 1 : 0);
  }
}

void DroneLinkBackend::log_stats(StdoutLog* log, const Clock& clock) const {
  if (!mavlink_) {
    can_.log_stats(log, clock);
    return;
  }
  const hal::MavlinkLinkStats& ms = link_.stats();
  const hal::mavlink::ParserStats& p = ms.parser;
  char detail[400];
  (void)snprintf(
      detail, sizeof(detail),
      "rx_datagrams=%u accepted=%u skipped_bytes=%u bad_crc=%u bad_length=%u unknown_id=%u unsigned=%u "
      "bad_signature=%u replayed=%u lost=%u states=%u states_rejected=%u foreign=%u commands=%u "
      "commands_refused=%u commands_dropped=%u tx=%u tx_would_block=%u tx_errors=%u peers=%zu",
      ms.rx_datagrams, p.frames, p.skipped_bytes, p.bad_crc, p.bad_length, p.unknown_id, p.unsigned_frames,
      p.bad_signature, p.replayed, ms.lost, ms.states, ms.states_rejected, ms.foreign, ms.commands_received,
      ms.commands_refused, ms.commands_dropped, ms.tx_frames, ms.tx_would_block, ms.tx_errors,
      udp_.peer_count());
  log->on_event(clock.now_us(), "link_stats", detail);
}

}  // namespace xd::targets
