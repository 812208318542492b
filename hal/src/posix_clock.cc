#include "xd/hal/posix_clock.h"

#include <time.h>

namespace xd::hal {

uint64_t PosixClock::now_us() const {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000ull + static_cast<uint64_t>(ts.tv_nsec) / 1000ull;
}

}  // namespace xd::hal
