// POI sampling and viewpoint groups (the geometry query itself is in viewpoints_cgal.cc).
#include <math.h>

#include <algorithm>

#include "xd/inspect/viewpoints.h"
#include "xd/rtcore/random.h"

namespace xd::inspect {

std::vector<uint32_t> farthest_point_sampling(const std::vector<sim::Vec3>& points, const std::vector<uint8_t>& eligible,
                                              uint32_t n, uint64_t seed) {
  std::vector<uint32_t> pool;
  for (uint32_t i = 0; i < points.size(); ++i) {
    if (i < eligible.size() && eligible[i]) pool.push_back(i);
  }
  std::vector<uint32_t> chosen;
  if (pool.empty() || n == 0) return chosen;
  Pcg32 rng(seed, 0xf95);
  chosen.push_back(pool[rng.bounded(static_cast<uint32_t>(pool.size()))]);
  std::vector<float> nearest(pool.size(), INFINITY);
  while (chosen.size() < n) {
    const sim::Vec3 last = points[chosen.back()];
    float best = -1.0f;
    uint32_t best_i = 0;
    for (size_t k = 0; k < pool.size(); ++k) {
      nearest[k] = std::min(nearest[k], sim::distance(points[pool[k]], last));
      if (nearest[k] > best) {
        best = nearest[k];
        best_i = pool[k];
      }
    }
    if (best <= 0.0f) break;  // every eligible point is already chosen (or a duplicate)
    chosen.push_back(best_i);
  }
  return chosen;
}

std::vector<uint8_t> visible_mesh_vertices(const sim::Bridge& bridge) {
  std::vector<uint8_t> out(bridge.mesh.vertices.size());
  for (uint32_t v = 0; v < out.size(); ++v) out[v] = sim::vertex_inside_other_part(bridge, v, 1e-3f) ? 0 : 1;
  return out;
}

std::vector<std::vector<uint32_t>> viewpoint_groups(const LineOfSight& sight, const std::vector<sim::Vec3>& pois,
                                                    const std::vector<sim::Vec3>& positions,
                                                    const ViewpointParams& params) {
  std::vector<std::vector<uint32_t>> groups(pois.size());
  for (size_t p = 0; p < pois.size(); ++p) {
    for (uint32_t v = 0; v < positions.size(); ++v) {
      const float d = sim::distance(positions[v], pois[p]);
      if (d > params.observe_radius_m || d <= params.surface_gap_m) continue;
      const sim::Vec3 end = pois[p] + (params.surface_gap_m / d) * (positions[v] - pois[p]);
      if (sight.clear(positions[v], end)) groups[p].push_back(v);
    }
  }
  return groups;
}

}  // namespace xd::inspect
