// InlineJob: runs one job inside submit() on the caller's thread, under a Budget on the
// caller's clock: the test double of JobThread (job_thread.h), with the same Run signature and
// the same submit / collect / cancel / busy contract. Real-time: no heap, no threads.
#pragma once
#include <stdint.h>

#include <atomic>

#include "xd/rtcore/clock.h"
#include "xd/rtcore/status.h"

namespace xd::targets {

template <typename Job, typename Result>
class InlineJob {
 public:
  using Run = Status (*)(void* context, const Job& job, const Budget& budget, Result* out);
  InlineJob(Run run, void* context, const Clock* clock) : run_(run), context_(context), clock_(clock) {}

  // Runs the job now; false while the previous result was not collected.
  bool submit(const Job& job, uint64_t deadline_us) {
    if (busy_) return false;
    busy_ = true;
    cancel_.store(false, std::memory_order_relaxed);
    Budget budget;
    budget.clock = clock_;
    budget.deadline = Deadline::after(*clock_, deadline_us);
    budget.cancel = &cancel_;
    const uint64_t t0 = clock_->now_us();
    result_.status = run_(context_, job, budget, &result_);
    result_.latency_us = clock_->now_us() - t0;
    return true;
  }
  bool collect(Result* out) {
    if (!busy_) return false;
    *out = result_;
    busy_ = false;
    return true;
  }
  void cancel() { cancel_.store(true, std::memory_order_relaxed); }
  bool busy() const { return busy_; }

 private:
  Run run_;
  void* context_;
  const Clock* clock_;
  std::atomic<bool> cancel_{false};
  Result result_;
  bool busy_ = false;
};

}  // namespace xd::targets
