// Fuzzes the candump log line parser. Whatever parses must format back to a line that parses
// to the same frame (format and parse are inverse on valid input).
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "xd/hal/candump_format.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace xd::hal;
  CanFrame frame;
  char ifname[16];
  const char* text = reinterpret_cast<const char*>(data);
  if (parse_candump_line(text, size, &frame, ifname, sizeof(ifname)) != xd::Status::kOk) return 0;
  char line[kCandumpLineMaxBytes];
  const size_t n = format_candump_line(frame, ifname, frame.timestamp_us, line, sizeof(line));
  if (n == 0) __builtin_trap();
  CanFrame again;
  char ifname2[16];
  if (parse_candump_line(line, n, &again, ifname2, sizeof(ifname2)) != xd::Status::kOk) __builtin_trap();
  if (again.id != frame.id || again.len != frame.len || again.flags != frame.flags ||
      again.timestamp_us != frame.timestamp_us || memcmp(again.data, frame.data, frame.len) != 0 ||
      strcmp(ifname, ifname2) != 0) {
    __builtin_trap();
  }
  return 0;
}
