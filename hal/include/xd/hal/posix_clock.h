// The POSIX monotonic clock (CLOCK_MONOTONIC) as an xd::Clock, for Linux targets and tools.
// Cost: one vDSO call (~20 ns). Never allocates, never blocks.
#pragma once
#include "xd/rtcore/clock.h"

namespace xd::hal {

class PosixClock final : public Clock {
 public:
  uint64_t now_us() const override;
};

}  // namespace xd::hal
