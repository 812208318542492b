#include "drone_worker.h"

namespace xd::targets {

planners::TourLimits drone_tour_limits(const planners::GraphView& graph,
                                       const planners::InspectionMission& mission) {
  const uint32_t members = mission.groups.offsets.empty() ? 0 : mission.groups.offsets[mission.poi_count];
  return planners::TourLimits{graph.vertex_count, mission.poi_count > 0 ? mission.poi_count : 1, members + 1,
                              4 * graph.vertex_count + 8};
}

Status run_drone_job(void* context, const DroneJob& job, const Budget& budget, DroneJobResult* out) {
  DronePlanners& p = *static_cast<DronePlanners*>(context);
  out->kind = job.kind;
  if (job.kind == DroneJobKind::kTour) {
    planners::CostGraph graph = planners::CostGraph::of(p.planner->pack().graph());
    graph.blocked = p.blocked_edges;
    return p.solver->solve(graph, p.groups, job.root, budget, &out->tour, p.tour_options);
  }
  if (job.waypoint_count > kMaxDroneWindowWaypoints) return Status::kCapacityExceeded;
  return p.planner->plan_along(job.request, Span<const planners::Waypoint>(job.waypoints, job.waypoint_count),
                               budget, &out->plan);
}

}  // namespace xd::targets
