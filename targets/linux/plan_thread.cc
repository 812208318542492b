#include "plan_thread.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <system_error>

namespace xd::targets {

Status ThreadPlanWorker::start(planners::Planner* planner, const Clock* clock) {
  if (planner == nullptr || clock == nullptr || thread_.joinable()) return Status::kInvalidArgument;
  planner_ = planner;
  clock_ = clock;
  quit_ = false;
  try {
    thread_ = std::thread([this] { run(); });
  } catch (const std::system_error&) {
    return Status::kIoError;
  }
  return Status::kOk;
}

void ThreadPlanWorker::stop() {
  if (!thread_.joinable()) return;
  cancel();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

bool ThreadPlanWorker::submit(const planners::PlanRequest& request, uint64_t deadline_us) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (busy_ || quit_) return false;
    request_ = request;
    deadline_ = Deadline::after(*clock_, deadline_us);
    cancel_.store(false, std::memory_order_relaxed);
    pending_ = busy_ = true;
    done_ = false;
  }
  wake_.notify_one();
  return true;
}

bool ThreadPlanWorker::collect(PlanResult* out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!done_) return false;
  *out = result_;
  done_ = busy_ = false;
  return true;
}

bool ThreadPlanWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return busy_;
}

void ThreadPlanWorker::run() {
  // Below the control loop: on a busy (or single) core the loop must win every time it wakes.
  // Linux applies a nice value per thread. Failure leaves the default priority (logged nowhere:
  // the loop's own gap statistics show it).
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kPlannerNice);
  for (;;) {
    planners::PlanRequest request;
    Budget budget;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return pending_ || quit_; });
      if (quit_) return;
      pending_ = false;
      request = request_;
      budget.deadline = deadline_;
    }
    budget.clock = clock_;
    budget.cancel = &cancel_;
    PlanResult result;
    const uint64_t t0 = clock_->now_us();
    result.status = planner_->plan(request, budget, &result.plan);
    result.latency_us = clock_->now_us() - t0;
    std::lock_guard<std::mutex> lock(mutex_);
    result_ = result;
    done_ = true;
  }
}

}  // namespace xd::targets
