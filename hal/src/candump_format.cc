#include "xd/hal/candump_format.h"

#include <string.h>

namespace xd::hal {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";
constexpr size_t kIfnameMax = 15;  // IFNAMSIZ - 1

// A bounded writer into the caller's buffer; `ok` drops to false on overflow.
struct LineWriter {
  char* out;
  size_t cap;
  size_t n = 0;
  bool ok = true;
  void put(char c) {
    if (n + 1 >= cap) {  // keep room for the NUL
      ok = false;
      return;
    }
    out[n++] = c;
  }
  void hex(uint64_t value, int digits) {
    for (int i = digits - 1; i >= 0; --i) put(kHex[(value >> (4 * i)) & 0xF]);
  }
  void decimal(uint64_t value, int min_digits) {
    char tmp[24];
    int k = 0;
    do {
      tmp[k++] = static_cast<char>('0' + value % 10);
      value /= 10;
    } while (value != 0 && k < 24);
    while (k < min_digits) tmp[k++] = '0';
    while (k > 0) put(tmp[--k]);
  }
};

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

size_t format_candump_line(const CanFrame& frame, const char* ifname, uint64_t timestamp_us,
                           char* out, size_t cap) {
  if (out == nullptr || cap == 0 || ifname == nullptr || !can_frame_valid(frame)) return 0;
  const size_t name_len = strnlen(ifname, kIfnameMax + 1);
  if (name_len == 0 || name_len > kIfnameMax) return 0;
  LineWriter w{out, cap};
  w.put('(');
  w.decimal(timestamp_us / 1000000u, 1);
  w.put('.');
  w.decimal(timestamp_us % 1000000u, 6);
  w.put(')');
  w.put(' ');
  for (size_t i = 0; i < name_len; ++i) w.put(ifname[i]);
  w.put(' ');
  w.hex(frame.id, frame.is_extended() ? 8 : 3);
  w.put('#');
  if (frame.is_fd()) {
    w.put('#');
    w.hex((frame.flags & kCanFlagBrs) != 0 ? 1 : 0, 1);
  }
  for (uint8_t i = 0; i < frame.len; ++i) w.hex(frame.data[i], 2);
  w.put('\n');
  if (!w.ok) return 0;
  out[w.n] = '\0';
  return w.n;
}

Status parse_candump_line(const char* line, size_t len, CanFrame* frame, char* ifname,
                          size_t ifname_cap) {
  if (line == nullptr || frame == nullptr || ifname == nullptr || ifname_cap < kIfnameMax + 1) {
    return Status::kInvalidArgument;
  }
  if (len > 0 && line[len - 1] == '\n') --len;
  if (len > 0 && line[len - 1] == '\r') --len;
  size_t i = 0;
  auto at = [&](size_t k) { return k < len ? line[k] : '\0'; };

  // (seconds.micro)
  if (at(i++) != '(') return Status::kCorrupt;
  uint64_t seconds = 0;
  size_t digits = 0;
  while (at(i) >= '0' && at(i) <= '9') {
    if (++digits > 12) return Status::kCorrupt;  // keeps seconds * 1e6 far from overflow
    seconds = seconds * 10 + static_cast<uint64_t>(at(i++) - '0');
  }
  if (digits == 0 || at(i++) != '.') return Status::kCorrupt;
  uint64_t micros = 0;
  for (int k = 0; k < 6; ++k) {
    const char c = at(i++);
    if (c < '0' || c > '9') return Status::kCorrupt;
    micros = micros * 10 + static_cast<uint64_t>(c - '0');
  }
  if (at(i++) != ')' || at(i++) != ' ') return Status::kCorrupt;

  // interface
  size_t name_len = 0;
  while (i < len && line[i] != ' ') {
    if (name_len >= kIfnameMax) return Status::kCorrupt;
    const char c = line[i++];
    if (c <= ' ' || c > '~' || c == '#') return Status::kCorrupt;
    ifname[name_len++] = c;
  }
  if (name_len == 0 || at(i++) != ' ') return Status::kCorrupt;

  // id
  CanFrame f;
  size_t id_digits = 0;
  uint32_t id = 0;
  while (hex_value(at(i)) >= 0) {
    if (++id_digits > 8) return Status::kCorrupt;
    id = id << 4 | static_cast<uint32_t>(hex_value(at(i++)));
  }
  if (id_digits == 3) {
    f.flags = 0;
  } else if (id_digits == 8) {
    f.flags = kCanFlagExtended;
  } else {
    return Status::kCorrupt;
  }
  f.id = id;
  if (at(i++) != '#') return Status::kCorrupt;
  if (at(i) == '#') {
    ++i;
    const int fd_flags = hex_value(at(i++));
    // BRS (1), ESI (2), and FDF (4): Linux's candump also prints the kernel's CANFD_FDF bit.
    if (fd_flags < 0 || fd_flags > 7) return Status::kCorrupt;
    f.flags = static_cast<uint8_t>(f.flags | kCanFlagFd | ((fd_flags & 1) != 0 ? kCanFlagBrs : 0));
  }
  const size_t max_bytes = f.is_fd() ? kCanFdMaxBytes : kCanClassicMaxBytes;
  size_t n = 0;
  while (i < len) {
    const int hi = hex_value(at(i));
    const int lo = hex_value(at(i + 1));
    if (hi < 0 || lo < 0 || n >= max_bytes) return Status::kCorrupt;
    f.data[n++] = static_cast<uint8_t>(hi << 4 | lo);
    i += 2;
  }
  f.len = static_cast<uint8_t>(n);
  if (!can_frame_valid(f)) return Status::kCorrupt;
  f.timestamp_us = seconds * 1000000u + micros;
  ifname[name_len] = '\0';
  *frame = f;
  return Status::kOk;
}

}  // namespace xd::hal
