// The candump log line format (`candump -L`, read by canplayer, log2asc, cantools):
//   (1436509052.249713) vcan0 123#DEADBEEF        classic frame, 3 hex digits for 11-bit ids
//   (1436509052.249713) vcan0 12345678#00          29-bit id: 8 hex digits
//   (1436509052.249713) vcan0 190##3<64 bytes hex> CAN FD: '##', then one hex digit of FD flags
//                                                   (1 = BRS, 2 = ESI), then the data
// Portable (no stdio, no heap); the file writer on top of it is xd/hal/candump_log.h.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_frame.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

// Longest line: "(" 20 digits "." 6 ") " ifname(15) " " 8 "##" 1 + 128 "\n" + NUL.
constexpr size_t kCandumpLineMaxBytes = 200;

// Writes one line ending in '\n' and a NUL; returns its length without the NUL, or 0 when the
// frame is invalid (can_frame_valid), ifname is empty/longer than 15 chars or `cap` is too small.
size_t format_candump_line(const CanFrame& frame, const char* ifname, uint64_t timestamp_us,
                           char* out, size_t cap);

// Parses one line (a trailing '\n' or "\r\n" is allowed). On kOk fills *frame (timestamp_us
// set from the line) and copies the interface name into ifname (NUL-terminated, needs 16 bytes).
// Errors: kInvalidArgument (null arguments), kCorrupt for any malformed text. O(len), no heap.
Status parse_candump_line(const char* line, size_t len, CanFrame* frame, char* ifname,
                          size_t ifname_cap);

}  // namespace xd::hal
