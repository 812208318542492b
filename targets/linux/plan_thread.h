// ThreadPlanWorker: xdiffuserd's planner thread (see plan_worker.h). One thread, started once
// before the control loop (not real-time: it creates the thread), then woken per request.
// The planner and its arena belong to the thread while a plan runs; submit() and collect()
// only exchange the request and the result under a mutex held for a copy, never during a plan,
// so the control loop never waits for the planner. No heap after start(). The thread runs at
// nice kPlannerNice: the loop (nice 0) preempts it whenever it wakes, even on one core.
#pragma once
#include <condition_variable>
#include <mutex>
#include <thread>

#include "plan_worker.h"

namespace xd::targets {

class ThreadPlanWorker final : public PlanWorker {
 public:
  // 10: the loop (nice 0) wins every wake-up, and the planner still gets about a tenth of a
  // core shared with busy nice-0 work (19 starved it in the HIL VM: plans cut short).
  static constexpr int kPlannerNice = 10;

  ThreadPlanWorker() = default;
  ThreadPlanWorker(const ThreadPlanWorker&) = delete;
  ThreadPlanWorker& operator=(const ThreadPlanWorker&) = delete;
  ~ThreadPlanWorker() { stop(); }

  // planner: configured, outlives the worker. Errors: kInvalidArgument (null), kIoError (no thread).
  Status start(planners::Planner* planner, const Clock* clock);
  // Cancels a running plan and joins the thread.
  void stop();

  bool submit(const planners::PlanRequest& request, uint64_t deadline_us) override;
  bool collect(PlanResult* out) override;
  void cancel() override { cancel_.store(true, std::memory_order_relaxed); }
  bool busy() const override;
  const planners::Planner& planner() const override { return *planner_; }

 private:
  void run();

  planners::Planner* planner_ = nullptr;
  const Clock* clock_ = nullptr;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<bool> cancel_{false};
  // Guarded by mutex_.
  planners::PlanRequest request_;
  Deadline deadline_;  // from submit(): the wake-up latency counts against it
  bool pending_ = false;  // submitted, not yet picked up by the thread
  bool busy_ = false;     // submitted, not yet collected
  bool done_ = false;     // finished, not yet collected
  bool quit_ = false;
  PlanResult result_;
};

}  // namespace xd::targets
