// The MAVLink signing secret of xdiffuserd and xd_vehicle_sim (--mavlink-key-file), and the
// signature clock. Start-up only.
#pragma once
#include <stdint.h>

#include <string>

namespace xd::targets {

// Reads a file holding the 32-byte secret as 64 hex digits (surrounding whitespace allowed), so
// that the secret never appears on a command line. False with *why on anything else.
bool read_mavlink_key_file(const char* path, uint8_t* secret32, std::string* why);

// now_us (CLOCK_MONOTONIC) / 10 + this = the signature timestamp: 10 us units since
// 2015-01-01 00:00 UTC, from CLOCK_REALTIME now, so that a restarted sender still counts upwards.
uint64_t mavlink_signing_offset_10us(uint64_t monotonic_now_us);

}  // namespace xd::targets
