// DroneWorker: where DroneCore's long calls run, so that its control loop never waits for one
// (plan_worker.h is the maze daemon's counterpart). Two kinds of job:
//   - kTour: the onboard covering tour of the preloaded mission from a root vertex
//     (CoveringTourSolver::solve under the job's deadline: the tour budget);
//   - kWindow: one receding-horizon window, Planner::plan_along on the window's waypoints
//     (InspectionFlight::window) under the plan deadline.
// Implementations: InlineDroneWorker (below: inside submit(), for deterministic tests) and
// ThreadDroneWorker (drone_thread.h: xdiffuserd's planner thread). The result's views (the plan's
// states, the tour's walk, the tour's graph) point into the planner's, the solver's and the
// mission graph's memory: valid until the next job of the same kind; DroneCore copies the plan it
// flies before submitting the next one, and submits no tour while it flies one.
#pragma once
#include <stdint.h>

#include "inline_job.h"
#include "xd/planners/covering_tour.h"
#include "xd/planners/inspection_mission.h"
#include "xd/planners/viewpoint_graph.h"
#include "xd/planners/waypoints.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/clock.h"

namespace xd::targets {

// Window waypoints one job carries: InspectionFlight's window for K <= 3 at an interval >= 8
// env steps has at most 364 / 8 + 2 = 47.
constexpr uint32_t kMaxDroneWindowWaypoints = 64;

enum class DroneJobKind : uint8_t { kTour, kWindow };

struct DroneJob {
  DroneJobKind kind = DroneJobKind::kWindow;
  uint32_t root = 0;              // kTour
  planners::PlanRequest request;  // kWindow
  uint32_t waypoint_count = 0;
  planners::Waypoint waypoints[kMaxDroneWindowWaypoints];
};

struct DroneJobResult {
  DroneJobKind kind = DroneJobKind::kWindow;
  Status status = Status::kNotConfigured;
  uint64_t latency_us = 0;    // submit -> finished, on the worker's clock
  planners::Plan plan;        // kWindow
  planners::TourResult tour;  // kTour
  // kTour: the graph the tour was solved on (the pack graph, with the mission's viewpoints when
  // it has some: its vertex ids are the tour's and the groups'), and the insertion's figures.
  planners::GraphView graph;
  planners::ViewpointGraphStats viewpoints;
  uint64_t insert_us = 0;
};

// What the jobs run on: the planner, the tour solver and the mission (its graph is the pack's).
// All configured by the caller and outliving the worker. A mission with viewpoints needs both
// `mission` and `mission_graph` (configured for it: drone_viewpoint_limits); without them its
// tour is refused (kInvalidArgument: group members past the pack graph's vertices).
struct DronePlanners {
  planners::Planner* planner = nullptr;
  planners::CoveringTourSolver* solver = nullptr;
  planners::VertexGroups groups;  // the mission's viewpoint groups
  planners::TourOptions tour_options;
  // The mission's route blocks (one bit per stored graph edge), empty for none: the tour never
  // walks a blocked edge.
  Span<const uint8_t> blocked_edges;
  const planners::InspectionMission* mission = nullptr;
  // Rebuilt by every tour job (it is the graph of DroneJobResult::graph); null: the tour runs on
  // the pack graph.
  planners::ViewpointGraph* mission_graph = nullptr;
};

// The insertion's limits for `mission`: its viewpoint count and link k (at least 1 each).
planners::ViewpointGraphLimits drone_viewpoint_limits(const planners::InspectionMission& mission);

// The tour solver's limits for `mission` on the pack graph `graph` with the mission's M
// viewpoints inserted (V + M vertices, walks up to 4 (V + M) + 8).
planners::TourLimits drone_tour_limits(const planners::GraphView& graph,
                                       const planners::InspectionMission& mission);

// Runs one job on a DronePlanners* context: the Run of InlineJob and JobThread.
Status run_drone_job(void* planners, const DroneJob& job, const Budget& budget, DroneJobResult* out);

class DroneWorker {
 public:
  // False (nothing started) while a job runs or its result was not collected. Real-time.
  virtual bool submit(const DroneJob& job, uint64_t deadline_us) = 0;
  virtual bool collect(DroneJobResult* out) = 0;
  virtual void cancel() = 0;
  virtual bool busy() const = 0;

 protected:
  ~DroneWorker() = default;
};

class InlineDroneWorker final : public DroneWorker {
 public:
  // planners: configured, outlives the worker. clock: the deadlines' clock.
  InlineDroneWorker(DronePlanners* planners, const Clock* clock) : job_(&run_drone_job, planners, clock) {}
  bool submit(const DroneJob& job, uint64_t deadline_us) override { return job_.submit(job, deadline_us); }
  bool collect(DroneJobResult* out) override { return job_.collect(out); }
  void cancel() override { job_.cancel(); }
  bool busy() const override { return job_.busy(); }

 private:
  InlineJob<DroneJob, DroneJobResult> job_;
};

}  // namespace xd::targets
