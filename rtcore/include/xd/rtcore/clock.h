// Monotonic time in microseconds, Deadline and Budget: the termination condition of every
// bounded-time call (OMPL's PlannerTerminationCondition, without the heap).
//
// The core never reads a platform clock itself: the platform supplies a Clock (hal/ has the
// POSIX one, targets/ their own), and tests use ManualClock so that no unit test depends on
// wall time.
#pragma once
#include <stdint.h>

#include <atomic>

#include "xd/rtcore/status.h"

namespace xd {

class Clock {
 public:
  // Microseconds since an arbitrary fixed origin; never decreases. Must not allocate or block.
  virtual uint64_t now_us() const = 0;

 protected:
  ~Clock() = default;  // not deletable through the interface: no operator delete pulled in
};

// A clock that moves only when told to. For tests and deterministic replays.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(uint64_t start_us = 0) : now_us_(start_us) {}
  uint64_t now_us() const override { return now_us_; }
  void advance_us(uint64_t delta_us) { now_us_ += delta_us; }
  void set_us(uint64_t now_us) { now_us_ = now_us; }

 private:
  uint64_t now_us_;
};

struct Deadline {
  static constexpr uint64_t kNever = UINT64_MAX;
  uint64_t at_us = kNever;

  static Deadline never() { return Deadline{}; }
  // Saturates instead of wrapping when now + timeout overflows.
  static Deadline after(const Clock& clock, uint64_t timeout_us) {
    const uint64_t now = clock.now_us();
    return Deadline{timeout_us > kNever - now ? kNever : now + timeout_us};
  }
  bool expired(uint64_t now_us) const { return at_us != kNever && now_us >= at_us; }
  uint64_t remaining_us(uint64_t now_us) const { return now_us >= at_us ? 0 : at_us - now_us; }
};

// What a bounded call may spend. All limits are optional; the default is unlimited.
struct Budget {
  const Clock* clock = nullptr;                 // needed only when deadline is set
  Deadline deadline = Deadline::never();
  uint32_t max_iterations = UINT32_MAX;         // e.g. graph expansions
  const std::atomic<bool>* cancel = nullptr;    // polled with relaxed loads
};

// Counts iterations against a Budget. Call poll() once per loop iteration: it returns kOk to
// go on, or why to stop (kCancelled, kDeadlineExceeded, kIterationLimit), and keeps that reason.
// Cost: one relaxed load, one clock read, one compare per poll.
class BudgetMeter {
 public:
  explicit BudgetMeter(const Budget& budget) : budget_(budget) {}

  Status poll() {
    if (stop_ != Status::kOk) return stop_;
    if (budget_.cancel != nullptr && budget_.cancel->load(std::memory_order_relaxed)) {
      stop_ = Status::kCancelled;
    } else if (iterations_ >= budget_.max_iterations) {
      stop_ = Status::kIterationLimit;
    } else if (budget_.clock != nullptr && budget_.deadline.expired(budget_.clock->now_us())) {
      stop_ = Status::kDeadlineExceeded;
    } else {
      ++iterations_;
    }
    return stop_;
  }
  uint32_t iterations() const { return iterations_; }
  Status stop_reason() const { return stop_; }

 private:
  Budget budget_;
  uint32_t iterations_ = 0;
  Status stop_ = Status::kOk;
};

}  // namespace xd
