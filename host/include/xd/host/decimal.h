// The one reader of whole numbers typed by a user (every integer option of every host program,
// through xd/host/cli.h, and numbers inside option values such as synthetic:corridor:N).
// Decimal digits only: no sign (so -1 cannot wrap to 2^64 - 1), no 0x, no octal (010 is ten),
// no suffix, no spaces; a value beyond [lo, hi], 2^64 and more included, is refused.
// Host only (std::string). Cost: linear in the text.
#pragma once
#include <stdint.h>

#include <string>

namespace xd::host {

// Reads `text` into *value. "" on success, else the reason (*value untouched):
// "Value 0x10 not in range 0 to 255: decimal digits only" or "Value 256 not in range 0 to 255".
std::string parse_decimal(const std::string& text, uint64_t lo, uint64_t hi, uint64_t* value);

}  // namespace xd::host
