// ThreadDroneWorker: xdiffuserd's planner thread in drone mode (drone_worker.h): a JobThread
// (job_thread.h) running tours and windows. No heap after start(); nice kNice, below the loop.
#pragma once
#include "drone_worker.h"
#include "job_thread.h"

namespace xd::targets {

class ThreadDroneWorker final : public DroneWorker {
 public:
  ThreadDroneWorker() = default;
  ThreadDroneWorker(const ThreadDroneWorker&) = delete;
  ThreadDroneWorker& operator=(const ThreadDroneWorker&) = delete;
  ~ThreadDroneWorker() { stop(); }

  // planners: configured, outlives the worker. Errors: kInvalidArgument, kIoError (no thread).
  Status start(DronePlanners* planners, const Clock* clock) {
    return thread_.start(&run_drone_job, planners, clock);
  }
  void stop() { thread_.stop(); }

  bool submit(const DroneJob& job, uint64_t deadline_us) override { return thread_.submit(job, deadline_us); }
  bool collect(DroneJobResult* out) override { return thread_.collect(out); }
  void cancel() override { thread_.cancel(); }
  bool busy() const override { return thread_.busy(); }

 private:
  JobThread<DroneJob, DroneJobResult> thread_;
};

}  // namespace xd::targets
