// The onboard mission file ('XDIM', planners/inspection_mission.h) from host-side POIs and
// viewpoint groups: one encoder for `xdtool mission` and `xdtool survey`. Host-only (allocates).
#pragma once
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/planners/covering_tour.h"
#include "xd/sim/vec3.h"

namespace xd::inspect {

struct MissionFileStats {
  uint32_t pois = 0;
  uint32_t pois_without_viewpoint = 0;  // empty groups
  uint32_t viewpoint_entries = 0;       // sum of the group sizes
};

// groups[p] = ascending vertex ids of `graph` that see pois[p]. Writes the encoded file into
// *bytes (fingerprinted with `graph`). False with *error when the encoder refuses the input.
bool encode_mission_file(const std::vector<sim::Vec3>& pois, const std::vector<std::vector<uint32_t>>& groups,
                         const planners::CostGraph& graph, float observe_radius_m,
                         std::vector<uint8_t>* bytes, MissionFileStats* stats, std::string* error);

}  // namespace xd::inspect
