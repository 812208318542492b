// JobThread: one worker thread that runs one job at a time under a Budget, for the control
// loops of xdiffuserd (ThreadPlanWorker: single plans; ThreadFleetWorker: joint fleet plans).
// Started once before the loop (not real-time: it creates the thread), then woken per job.
// submit() and collect() only exchange the job and the result under a mutex held for a copy,
// never during a job, so the loop never waits for the planner. No heap after start(). The
// thread runs at nice kNice: the loop (nice 0) preempts it whenever it wakes, even on one core.
#pragma once
#include <stdint.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <system_error>
#include <thread>

#include "xd/rtcore/clock.h"
#include "xd/rtcore/status.h"

namespace xd::targets {

template <typename Job, typename Result>
class JobThread {
 public:
  // 10: the loop (nice 0) wins every wake-up, and the planner still gets about a tenth of a
  // core shared with busy nice-0 work (19 starved it in the HIL VM: plans cut short).
  static constexpr int kNice = 10;
  // Runs `job` under `budget` on the thread and fills *out (latency_us is filled in here).
  using Run = Status (*)(void* context, const Job& job, const Budget& budget, Result* out);

  JobThread() = default;
  JobThread(const JobThread&) = delete;
  JobThread& operator=(const JobThread&) = delete;
  ~JobThread() { stop(); }

  // Errors: kInvalidArgument (null, already started), kIoError (no thread).
  Status start(Run run, void* context, const Clock* clock) {
    if (run == nullptr || clock == nullptr || thread_.joinable()) return Status::kInvalidArgument;
    run_ = run;
    context_ = context;
    clock_ = clock;
    quit_ = false;
    try {
      thread_ = std::thread([this] { loop(); });
    } catch (const std::system_error&) {
      return Status::kIoError;
    }
    return Status::kOk;
  }
  // Cancels a running job and joins the thread.
  void stop() {
    if (!thread_.joinable()) return;
    cancel();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  // False (nothing started) while a job runs or its result was not collected.
  bool submit(const Job& job, uint64_t deadline_us) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (busy_ || quit_) return false;
      job_ = job;
      deadline_ = Deadline::after(*clock_, deadline_us);
      cancel_.store(false, std::memory_order_relaxed);
      pending_ = busy_ = true;
      done_ = false;
    }
    wake_.notify_one();
    return true;
  }
  bool collect(Result* out) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!done_) return false;
    *out = result_;
    done_ = busy_ = false;
    return true;
  }
  void cancel() { cancel_.store(true, std::memory_order_relaxed); }
  bool busy() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return busy_;
  }

 private:
  void loop() {
    // Linux applies a nice value per thread. Failure leaves the default priority (the loop's
    // own gap statistics show it).
    (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kNice);
    for (;;) {
      Budget budget;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return pending_ || quit_; });
        if (quit_) return;
        pending_ = false;
        running_ = job_;
        budget.deadline = deadline_;
      }
      budget.clock = clock_;
      budget.cancel = &cancel_;
      const uint64_t t0 = clock_->now_us();
      Result result;
      result.status = run_(context_, running_, budget, &result);
      result.latency_us = clock_->now_us() - t0;
      std::lock_guard<std::mutex> lock(mutex_);
      result_ = result;
      done_ = true;
    }
  }

  Run run_ = nullptr;
  void* context_ = nullptr;
  const Clock* clock_ = nullptr;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<bool> cancel_{false};
  Job running_;  // the thread's own copy while it runs
  // Guarded by mutex_.
  Job job_;
  Deadline deadline_;     // from submit(): the wake-up latency counts against it
  bool pending_ = false;  // submitted, not yet picked up by the thread
  bool busy_ = false;     // submitted, not yet collected
  bool done_ = false;     // finished, not yet collected
  bool quit_ = false;
  Result result_;
};

}  // namespace xd::targets
