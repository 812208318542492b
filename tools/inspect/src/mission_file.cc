#include "xd/inspect/mission_file.h"

#include <math.h>

#include <algorithm>

#include "xd/planners/inspection_mission.h"
#include "xd/sim/drone_world.h"

namespace xd::inspect {

bool encode_mission_file(const std::vector<sim::Vec3>& pois, const std::vector<std::vector<uint32_t>>& groups,
                         const planners::CostGraph& graph, float observe_radius_m,
                         std::vector<uint8_t>* bytes, MissionFileStats* stats, std::string* error,
                         const MissionSafety* safety, const MissionViewpoints* viewpoints) {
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
  std::vector<float> boxes;
  if (safety != nullptr) {
    if (!safety->blocked_edges.empty()) {
      mission.blocked_edge_count = static_cast<uint32_t>(graph.neighbors.size());
      mission.blocked_edges = Span<const uint8_t>(safety->blocked_edges.data(), safety->blocked_edges.size());
      for (size_t e = 0; e < graph.neighbors.size(); ++e)
        stats->blocked_edges += (safety->blocked_edges[e >> 3] >> (e & 7u)) & 1u;
    }
    boxes = part_boxes(safety->parts);
    mission.part_count = static_cast<uint32_t>(safety->parts.size());
    mission.part_boxes = Span<const float>(boxes.data(), boxes.size());
    mission.clearance_m = safety->clearance_m;
    stats->parts = mission.part_count;
  }
  std::vector<float> viewpoint_xyz;
  if (viewpoints != nullptr && !viewpoints->positions.empty()) {
    for (const sim::Vec3& v : viewpoints->positions)
      viewpoint_xyz.insert(viewpoint_xyz.end(), {v.x, v.y, v.z});
    mission.viewpoint_count = static_cast<uint32_t>(viewpoints->positions.size());
    mission.viewpoint_positions_m = Span<const float>(viewpoint_xyz.data(), viewpoint_xyz.size());
    mission.viewpoint_link_k = viewpoints->link_k;
    mission.viewpoint_link_max_cost = viewpoints->link_max_cost;
    stats->viewpoints = mission.viewpoint_count;
  }
  bytes->assign(planners::inspection_mission_bytes(mission.poi_count, stats->viewpoint_entries,
                                                   mission.blocked_edge_count, mission.part_count,
                                                   mission.viewpoint_count),
                0);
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

std::vector<float> part_boxes(const std::vector<sim::ConvexPart>& parts) {
  std::vector<float> boxes;
  for (const sim::ConvexPart& part : parts) {
    boxes.insert(boxes.end(), {part.center.x, part.center.y, part.center.z});
    for (const sim::Vec3& a : part.axes) boxes.insert(boxes.end(), {a.x, a.y, a.z});
    boxes.insert(boxes.end(), {part.half_extent_m.x, part.half_extent_m.y, part.half_extent_m.z});
  }
  return boxes;
}

std::vector<uint8_t> route_blocks(const planners::CostGraph& graph, const std::vector<sim::Vec3>& positions,
                                  const std::vector<sim::ConvexPart>& parts, float clearance_m,
                                  float sample_spacing_m, uint32_t* blocked) {
  std::vector<uint8_t> bits((graph.neighbors.size() + 7) / 8, 0);
  uint32_t count = 0;
  const sim::BridgeCollider collider(parts);
  const float spacing = std::max(sample_spacing_m, 1e-3f);
  for (uint32_t u = 0; u < graph.vertex_count; ++u) {
    for (uint32_t e = graph.row_offsets[u]; e < graph.row_offsets[u + 1]; ++e) {
      const uint32_t w = graph.neighbors[e];
      if (w < u) continue;  // each undirected edge once; its reverse entries below
      const float length = sim::distance(positions[u], positions[w]);
      const int samples = 2 + static_cast<int>(ceilf(length / spacing));
      if (collider.segment_free(positions[u], positions[w], clearance_m, samples)) continue;
      // Block this entry and every stored entry of the pair, both directions.
      for (uint32_t f = graph.row_offsets[u]; f < graph.row_offsets[u + 1]; ++f) {
        if (graph.neighbors[f] == w && !((bits[f >> 3] >> (f & 7u)) & 1u)) {
          bits[f >> 3] |= static_cast<uint8_t>(1u << (f & 7u));
          ++count;
        }
      }
      for (uint32_t f = graph.row_offsets[w]; f < graph.row_offsets[w + 1]; ++f) {
        if (graph.neighbors[f] == u && !((bits[f >> 3] >> (f & 7u)) & 1u)) {
          bits[f >> 3] |= static_cast<uint8_t>(1u << (f & 7u));
          ++count;
        }
      }
    }
  }
  if (blocked != nullptr) *blocked = count;
  return bits;
}

}  // namespace xd::inspect
