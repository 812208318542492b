#include "xd/inspect/mission_file.h"

#include "xd/planners/inspection_mission.h"

namespace xd::inspect {

bool encode_mission_file(const std::vector<sim::Vec3>& pois, const std::vector<std::vector<uint32_t>>& groups,
                         const planners::CostGraph& graph, float observe_radius_m,
                         std::vector<uint8_t>* bytes, MissionFileStats* stats, std::string* error) {
  if (pois.size() != groups.size()) {
    *error = "mission file: one viewpoint group per POI";
    return false;
  }
  std::vector<uint32_t> offsets{0}, members;
  std::vector<float> poi_xyz;
  *stats = MissionFileStats{};
  for (size_t p = 0; p < groups.size(); ++p) {
    members.insert(members.end(), groups[p].begin(), groups[p].end());
    offsets.push_back(static_cast<uint32_t>(members.size()));
    poi_xyz.insert(poi_xyz.end(), {pois[p].x, pois[p].y, pois[p].z});
    stats->pois_without_viewpoint += groups[p].empty() ? 1 : 0;
  }
  stats->pois = static_cast<uint32_t>(pois.size());
  stats->viewpoint_entries = static_cast<uint32_t>(members.size());
  planners::InspectionMission mission;
  mission.poi_count = stats->pois;
  mission.vertex_count = graph.vertex_count;
  mission.graph_fingerprint = planners::graph_fingerprint(graph);
  mission.observe_radius_m = observe_radius_m;
  mission.poi_positions_m = Span<const float>(poi_xyz.data(), poi_xyz.size());
  mission.groups =
      planners::VertexGroups{mission.poi_count, Span<const uint32_t>(offsets.data(), offsets.size()),
                             Span<const uint32_t>(members.data(), members.size())};
  bytes->assign(planners::inspection_mission_bytes(mission.poi_count, stats->viewpoint_entries), 0);
  size_t size = 0;
  const Status st =
      planners::encode_inspection_mission(mission, MutableByteSpan(bytes->data(), bytes->size()), &size);
  if (st != Status::kOk) {
    *error = std::string("mission file: encoder refused the mission (") + status_name(st) + ")";
    return false;
  }
  bytes->resize(size);
  return true;
}

}  // namespace xd::inspect
