// CanFrame: one classic CAN or CAN FD frame as the protocol, the transports and the logs see it.
// Plain data, no heap, 80 bytes. Independent of Linux headers so the codec builds for a
// microcontroller too; the SocketCAN backend converts to struct canfd_frame.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace xd::hal {

constexpr uint32_t kCanStandardIdMask = 0x7FFu;       // 11-bit identifier
constexpr uint32_t kCanExtendedIdMask = 0x1FFFFFFFu;  // 29-bit identifier
constexpr uint8_t kCanClassicMaxBytes = 8;
constexpr uint8_t kCanFdMaxBytes = 64;

// CanFrame::flags bits.
constexpr uint8_t kCanFlagFd = 0x01;        // CAN FD frame (FDF); up to 64 data bytes
constexpr uint8_t kCanFlagBrs = 0x02;       // FD bit-rate switch
constexpr uint8_t kCanFlagExtended = 0x04;  // 29-bit identifier

struct CanFrame {
  uint32_t id = 0;            // 11 or 29 bits, without flag bits
  uint8_t len = 0;            // data bytes: 0..8 classic; FD: 0..8,12,16,20,24,32,48,64
  uint8_t flags = 0;          // kCanFlag*
  uint8_t reserved[2] = {0, 0};
  uint64_t timestamp_us = 0;  // receive time on the caller's monotonic clock; 0 = unknown
  uint8_t data[kCanFdMaxBytes] = {};

  bool is_fd() const { return (flags & kCanFlagFd) != 0; }
  bool is_extended() const { return (flags & kCanFlagExtended) != 0; }
};

// True for a length a frame of this kind can carry on the wire (FD has no 9..11, 13..15, ...).
constexpr bool can_length_valid(uint8_t len, bool fd) {
  if (!fd) return len <= kCanClassicMaxBytes;
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
         len == 64;
}

// True when id, len and flags are consistent (id fits its width, length is legal).
constexpr bool can_frame_valid(const CanFrame& f) {
  const uint32_t mask = (f.flags & kCanFlagExtended) != 0 ? kCanExtendedIdMask : kCanStandardIdMask;
  return (f.id & ~mask) == 0 && can_length_valid(f.len, (f.flags & kCanFlagFd) != 0) &&
         ((f.flags & kCanFlagBrs) == 0 || (f.flags & kCanFlagFd) != 0) &&
         (f.flags & ~(kCanFlagFd | kCanFlagBrs | kCanFlagExtended)) == 0;
}

// Identifier acceptance filter, as CAN_RAW_FILTER: accept when (id & mask) == (filter.id & mask).
// `extended` selects which identifier width the filter applies to.
struct CanFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = false;
};

inline bool can_filter_accepts(const CanFilter& filter, const CanFrame& f) {
  if (filter.extended != f.is_extended()) return false;
  return (f.id & filter.mask) == (filter.id & filter.mask);
}

}  // namespace xd::hal
