#include "mavlink_key.h"

#include <ctype.h>
#include <time.h>

#include <vector>

#include "xd/host/file_reader.h"

namespace xd::targets {

bool read_mavlink_key_file(const char* path, uint8_t* secret32, std::string* why) {
  std::vector<uint8_t> bytes;
  const std::string error = host::read_whole_file(path, 4096, &bytes);
  if (!error.empty()) {
    *why = error;
    return false;
  }
  std::string digits;
  for (uint8_t c : bytes) {
    if (isspace(c)) continue;
    if (!isxdigit(c)) {
      *why = std::string(path) + ": not a hex digit in the key";
      return false;
    }
    digits += static_cast<char>(c);
  }
  if (digits.size() != 64) {
    *why = std::string(path) + ": the key must be 64 hex digits (32 bytes), got " +
           std::to_string(digits.size());
    return false;
  }
  for (size_t i = 0; i < 32; ++i)
    secret32[i] = static_cast<uint8_t>(std::stoi(digits.substr(2 * i, 2), nullptr, 16));
  return true;
}

uint64_t mavlink_signing_offset_10us(uint64_t monotonic_now_us) {
  constexpr uint64_t kEpoch2015_s = 1420070400;  // 2015-01-01 00:00:00 UTC
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  const uint64_t since_2015_10us = (static_cast<uint64_t>(ts.tv_sec) - kEpoch2015_s) * 100000u +
                                   static_cast<uint64_t>(ts.tv_nsec) / 10000u;
  return since_2015_10us - monotonic_now_us / 10u;
}

}  // namespace xd::targets
