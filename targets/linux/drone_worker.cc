#include "drone_worker.h"

namespace xd::targets {

planners::TourLimits drone_tour_limits(const planners::GraphView& graph,
                                       const planners::InspectionMission& mission) {
  const uint32_t members = mission.groups.offsets.empty() ? 0 : mission.groups.offsets[mission.poi_count];
  const uint32_t vertices = graph.vertex_count + mission.viewpoint_count;
  return planners::TourLimits{vertices, mission.poi_count > 0 ? mission.poi_count : 1, members + 1,
                              4 * vertices + 8};
}

planners::ViewpointGraphLimits drone_viewpoint_limits(const planners::InspectionMission& mission) {
  return planners::ViewpointGraphLimits{mission.viewpoint_count > 0 ? mission.viewpoint_count : 1,
                                        mission.viewpoint_link_k > 0 ? mission.viewpoint_link_k : 1};
}

Status run_drone_job(void* context, const DroneJob& job, const Budget& budget, DroneJobResult* out) {
  DronePlanners& p = *static_cast<DronePlanners*>(context);
  out->kind = job.kind;
  if (job.kind == DroneJobKind::kTour) {
    out->tour = planners::TourResult();
    out->viewpoints = planners::ViewpointGraphStats();
    out->insert_us = 0;
    out->graph = p.planner->pack().graph();
    planners::CostGraph graph = planners::CostGraph::of(out->graph);
    graph.blocked = p.blocked_edges;
    if (p.mission_graph != nullptr && p.mission != nullptr) {
      // The viewpoints join the graph inside the tour's budget: the tour gets what is left.
      const uint64_t t0 = budget.clock != nullptr ? budget.clock->now_us() : 0;
      const Status st =
          p.mission_graph->build(*p.planner, *p.mission, p.blocked_edges, budget, &out->viewpoints);
      out->insert_us = budget.clock != nullptr ? budget.clock->now_us() - t0 : 0;
      if (st != Status::kOk) return st;
      out->graph = p.mission_graph->graph();
      graph = p.mission_graph->cost_graph();
    }
    return p.solver->solve(graph, p.groups, job.root, budget, &out->tour, p.tour_options);
  }
  if (job.waypoint_count > kMaxDroneWindowWaypoints) return Status::kCapacityExceeded;
  return p.planner->plan_along(job.request, Span<const planners::Waypoint>(job.waypoints, job.waypoint_count),
                               budget, &out->plan);
}

}  // namespace xd::targets
