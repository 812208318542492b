// Viewpoints for the drone inspection mission (paper, "Inspection planning"):
//   POIs: seeded farthest-point sampling on the bridge mesh vertices that can be seen at all
//     (vertices buried inside another part are skipped);
//   a vertex position sees a POI when it is within r_obs (1 m) and the segment between them
//     does not cross the mesh (a CGAL AABB-tree segment query; the paper uses distance only).
// The positions are any vertex set: dataset states today (a Euclidean k-NN stand-in graph),
// the TDR pack graph's vertex states once a drone pack exists. Host-only (allocates).
#pragma once
#include <stdint.h>

#include <memory>
#include <vector>

#include "xd/sim/bridge.h"
#include "xd/sim/drone_world.h"
#include "xd/sim/vec3.h"

namespace xd::inspect {

// n points of `points` (only where eligible[i] != 0) by farthest-point sampling: the first is
// drawn with the seed, each next one maximises the distance to those chosen (ties: smaller
// index). Returns fewer when fewer are eligible. O(n * points).
std::vector<uint32_t> farthest_point_sampling(const std::vector<sim::Vec3>& points,
                                              const std::vector<uint8_t>& eligible, uint32_t n,
                                              uint64_t seed);

// Mesh vertices that are not strictly inside another part of the bridge (deeper than 1 mm).
std::vector<uint8_t> visible_mesh_vertices(const sim::Bridge& bridge);

// Line of sight against a triangle mesh, through a CGAL AABB tree built once (the one
// CGAL translation unit of the project, viewpoints_cgal.cc).
class LineOfSight {
 public:
  explicit LineOfSight(const sim::TriangleMesh& mesh);
  ~LineOfSight();
  LineOfSight(const LineOfSight&) = delete;
  LineOfSight& operator=(const LineOfSight&) = delete;
  // True when the segment a-b meets no triangle.
  bool clear(sim::Vec3 a, sim::Vec3 b) const;
  size_t triangle_count() const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

struct ViewpointParams {
  float observe_radius_m = 1.0f;
  // The segment stops this far short of the POI: the POI lies on the mesh, so the full
  // segment always touches it.
  float surface_gap_m = 0.02f;
};

// groups[p] = ascending indices of the positions that see poi_positions[p].
std::vector<std::vector<uint32_t>> viewpoint_groups(const LineOfSight& sight,
                                                    const std::vector<sim::Vec3>& pois,
                                                    const std::vector<sim::Vec3>& positions,
                                                    const ViewpointParams& params);

// Viewpoints sampled around the POIs, for the vertices a mission adds to the graph: candidates
// on spheres around each POI (radii evenly from min_radius_m to max_radius_m, directions on a
// Fibonacci sphere: deterministic), kept when inside [world_min_m, world_max_m]^3, their sphere
// of clearance_m misses every part (libccd) and they see the POI (viewpoint_groups' test), from
// the candidate and from the six points robust_offset_m away along the axes.
struct ViewpointSampling {
  float min_radius_m = 0.45f;
  float max_radius_m = 0.8f;  // below r_obs: the drone hovers there with some tracking error
  uint32_t radii = 3;
  uint32_t directions = 96;
  float clearance_m = 0.35f;
  float separation_m = 0.25f;  // between the candidates kept for one POI
  // The POI must also be seen from the six points this far from the candidate along the axes:
  // the drone hovers there with tracking error (0 checks the candidate only).
  float robust_offset_m = 0.2f;
  uint32_t per_poi = 6;  // candidates kept per POI (the caller keeps fewer)
  float world_min_m = 0.25f, world_max_m = 9.75f;
};

// True when `from` sees `poi` (viewpoint_groups' test) and so do the six points offset_m from it
// along the axes (offset 0: `from` only).
bool sees_from_around(const LineOfSight& sight, sim::Vec3 from, sim::Vec3 poi, float offset_m,
                      const ViewpointParams& params);

// candidates[p]: up to per_poi viewpoints of pois[p], best first: nearest to any of
// data_positions (the graph's vertex positions: states like the data the TDR encoder learnt),
// each at least separation_m from those before it. Empty where none passes. O(pois x radii x
// directions x (parts + data_positions)), host-side.
std::vector<std::vector<sim::Vec3>> sample_viewpoints(const LineOfSight& sight,
                                                      const sim::BridgeCollider& collider,
                                                      const std::vector<sim::Vec3>& pois,
                                                      const std::vector<sim::Vec3>& data_positions,
                                                      const ViewpointSampling& sampling,
                                                      const ViewpointParams& params);

}  // namespace xd::inspect
