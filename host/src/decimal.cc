#include "xd/host/decimal.h"

namespace xd::host {

std::string parse_decimal(const std::string& text, uint64_t lo, uint64_t hi, uint64_t* value) {
  const std::string range = std::to_string(lo) + " to " + std::to_string(hi);
  if (text.empty()) return "Value \"\" not in range " + range + ": decimal digits only";
  uint64_t x = 0;
  bool overflow = false;
  for (const char c : text) {
    if (c < '0' || c > '9') return "Value " + text + " not in range " + range + ": decimal digits only";
    const uint64_t digit = static_cast<uint64_t>(c - '0');
    // On overflow it keeps scanning: a later letter is the better reason.
    if (x > (UINT64_MAX - digit) / 10) overflow = true;
    if (!overflow) x = x * 10 + digit;
  }
  if (overflow || x < lo || x > hi) return "Value " + text + " not in range " + range;
  *value = x;
  return "";
}

}  // namespace xd::host
