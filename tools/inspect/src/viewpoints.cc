// POI sampling and viewpoint groups (the geometry query itself is in viewpoints_cgal.cc).
#include <math.h>

#include <algorithm>

#include "xd/inspect/viewpoints.h"
#include "xd/rtcore/random.h"

namespace xd::inspect {

std::vector<uint32_t> farthest_point_sampling(const std::vector<sim::Vec3>& points,
                                              const std::vector<uint8_t>& eligible, uint32_t n,
                                              uint64_t seed) {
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

std::vector<std::vector<uint32_t>> viewpoint_groups(const LineOfSight& sight,
                                                    const std::vector<sim::Vec3>& pois,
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

namespace {

bool sees(const LineOfSight& sight, sim::Vec3 from, sim::Vec3 poi, const ViewpointParams& params) {
  const float d = sim::distance(from, poi);
  if (d > params.observe_radius_m || d <= params.surface_gap_m) return false;
  return sight.clear(from, poi + (params.surface_gap_m / d) * (from - poi));
}

}  // namespace

bool sees_from_around(const LineOfSight& sight, sim::Vec3 from, sim::Vec3 poi, float o,
                      const ViewpointParams& params) {
  if (!sees(sight, from, poi, params)) return false;
  const sim::Vec3 offsets[6] = {{o, 0, 0}, {-o, 0, 0}, {0, o, 0}, {0, -o, 0}, {0, 0, o}, {0, 0, -o}};
  for (int i = 0; o > 0.0f && i < 6; ++i) {
    if (!sees(sight, from + offsets[i], poi, params)) return false;
  }
  return true;
}

std::vector<std::vector<sim::Vec3>> sample_viewpoints(const LineOfSight& sight,
                                                      const sim::BridgeCollider& collider,
                                                      const std::vector<sim::Vec3>& pois,
                                                      const std::vector<sim::Vec3>& data_positions,
                                                      const ViewpointSampling& sampling,
                                                      const ViewpointParams& params) {
  std::vector<std::vector<sim::Vec3>> out(pois.size());
  const uint32_t radii = std::max(sampling.radii, 1u), directions = std::max(sampling.directions, 1u);
  const float golden = static_cast<float>(M_PI) * (3.0f - sqrtf(5.0f));
  struct Candidate {
    float score;
    uint32_t order;
    sim::Vec3 at;
  };
  std::vector<Candidate> candidates;
  for (size_t p = 0; p < pois.size(); ++p) {
    candidates.clear();
    for (uint32_t r = 0; r < radii; ++r) {
      const float radius = radii == 1 ? sampling.min_radius_m
                                      : sampling.min_radius_m +
                                            (sampling.max_radius_m - sampling.min_radius_m) * r / (radii - 1);
      for (uint32_t k = 0; k < directions; ++k) {
        const float z = 1.0f - 2.0f * (k + 0.5f) / directions;
        const float ring = sqrtf(std::max(0.0f, 1.0f - z * z));
        const float phi = golden * k;
        const sim::Vec3 at = pois[p] + radius * sim::Vec3{ring * cosf(phi), ring * sinf(phi), z};
        if (at.x < sampling.world_min_m || at.y < sampling.world_min_m || at.z < sampling.world_min_m ||
            at.x > sampling.world_max_m || at.y > sampling.world_max_m || at.z > sampling.world_max_m) {
          continue;
        }
        if (collider.sphere_collides(at, sampling.clearance_m) ||
            !sees_from_around(sight, at, pois[p], sampling.robust_offset_m, params)) {
          continue;
        }
        float nearest = 3e38f;
        for (const sim::Vec3& q : data_positions) nearest = std::min(nearest, sim::distance(at, q));
        candidates.push_back(Candidate{nearest, r * directions + k, at});
      }
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.score != b.score ? a.score < b.score : a.order < b.order;
    });
    for (const Candidate& c : candidates) {
      if (out[p].size() >= sampling.per_poi) break;
      bool apart = true;
      for (const sim::Vec3& kept : out[p])
        apart = apart && sim::distance(kept, c.at) >= sampling.separation_m;
      if (apart) out[p].push_back(c.at);
    }
  }
  return out;
}

}  // namespace xd::inspect
