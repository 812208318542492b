// The onboard mission file ('XDIM', planners/inspection_mission.h) from host-side POIs and
// viewpoint groups: one encoder for `xdtool mission` and `xdtool survey`. Host-only (allocates).
#pragma once
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/planners/covering_tour.h"
#include "xd/sim/bridge.h"
#include "xd/sim/vec3.h"

namespace xd::inspect {

struct MissionFileStats {
  uint32_t pois = 0;
  uint32_t pois_without_viewpoint = 0;  // empty groups
  uint32_t viewpoint_entries = 0;       // sum of the group sizes
  uint32_t blocked_edges = 0;           // stored (directed) graph edges in the route blocks
  uint32_t parts = 0;                   // convex parts carried for the plans' clearance check
  uint32_t viewpoints = 0;              // sampled viewpoints carried for onboard insertion (v3)
};

// The viewpoints a mission adds to the graph (mission file v3, 'MVPT'): group members
// graph.vertex_count + j name positions[j]. The vehicle links each to its link_k nearest graph
// vertices in TDR space within link_max_cost (planners/viewpoint_graph.h).
struct MissionViewpoints {
  std::vector<sim::Vec3> positions;
  uint32_t link_k = 8;
  float link_max_cost = 0.0f;
};

// The parts as the mission file's oriented boxes (kMissionPartFloats floats each).
std::vector<float> part_boxes(const std::vector<sim::ConvexPart>& parts);

// What the mission carries for a flight that keeps off the structure (mission file v2): the
// route blocks (one bit per stored edge of the graph, empty for none) and the parts with the
// clearance the drone's centre keeps from them (its radius plus a margin).
struct MissionSafety {
  std::vector<uint8_t> blocked_edges;
  std::vector<sim::ConvexPart> parts;
  float clearance_m = 0.0f;
};

// The route blocks of `graph` among `parts`: every stored edge whose straight segment between
// its ends' positions comes closer than clearance_m to a part. The swept sphere is sampled by
// libccd sphere tests (sim::BridgeCollider) at most sample_spacing_m apart, ends included, so
// a sampled sphere misses the swept one by at most r - sqrt(r^2 - (spacing / 2)^2). Both
// directions of an edge get the same bit. *blocked (nullable) gets the number of stored edges
// blocked. Cost: O(E x length / spacing x parts near), host-side.
std::vector<uint8_t> route_blocks(const planners::CostGraph& graph, const std::vector<sim::Vec3>& positions,
                                  const std::vector<sim::ConvexPart>& parts, float clearance_m,
                                  float sample_spacing_m, uint32_t* blocked);

// groups[p] = ascending vertex ids of `graph` (and ids >= graph.vertex_count of the viewpoints)
// that see pois[p]. Writes the encoded file into
// *bytes (fingerprinted with `graph`). False with *error when the encoder refuses the input.
bool encode_mission_file(const std::vector<sim::Vec3>& pois, const std::vector<std::vector<uint32_t>>& groups,
                         const planners::CostGraph& graph, float observe_radius_m,
                         std::vector<uint8_t>* bytes, MissionFileStats* stats, std::string* error,
                         const MissionSafety* safety = nullptr,
                         const MissionViewpoints* viewpoints = nullptr);

}  // namespace xd::inspect
