// What the xdtool commands share besides their CLI11 options (host/include/xd/host/cli.h): a decimal
// reader for numbers inside input files, and a progress bar.
#pragma once
#include <stdint.h>

#include <string>

namespace xd::tool {

// A whole decimal number in 0 .. 2^64 - 1 (xd::host::parse_decimal); false for anything else.
bool parse_u64(const char* text, uint64_t* out);

// "\r[#####.....]  45%  2250/5000 episodes  3.1 s" on stderr, redrawn at most per percent.
class ProgressBar {
 public:
  explicit ProgressBar(const char* unit);
  void update(uint64_t done, uint64_t total);

 private:
  const char* unit_;
  int last_percent_ = -1;
  double start_s_;
};

double monotonic_s();

}  // namespace xd::tool
