#include "cli_args.h"

#include <chrono>
#include <cstdio>

#include "xd/host/decimal.h"

namespace xd::tool {

bool parse_u64(const char* text, uint64_t* out) {
  return text != nullptr && host::parse_decimal(text, 0, UINT64_MAX, out).empty();
}

double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

ProgressBar::ProgressBar(const char* unit) : unit_(unit), start_s_(monotonic_s()) {}

void ProgressBar::update(uint64_t done, uint64_t total) {
  const int percent = total == 0 ? 100 : static_cast<int>(100 * done / total);
  if (percent == last_percent_ && done != total) return;
  last_percent_ = percent;
  char bar[31];
  for (int k = 0; k < 30; ++k) bar[k] = k < percent * 30 / 100 ? '#' : '.';
  bar[30] = '\0';
  std::fprintf(stderr, "\r[%s] %3d%%  %llu/%llu %s  %.1f s", bar, percent, static_cast<unsigned long long>(done),
               static_cast<unsigned long long>(total), unit_, monotonic_s() - start_s_);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace xd::tool
