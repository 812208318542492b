// A procedurally generated bridge for the drone inspection world (paper section "Inspection
// planning"; the paper's own mesh is not published). Deterministic: the same BridgeParams give
// a bit-identical bridge.
//
// The bridge is a set of convex parts, each an oriented box: a deck, rectangular piers, two
// longitudinal girders under the deck, and a Warren truss above it on both sides (top chords,
// verticals, diagonals). The seed varies the span, the number of piers and truss panels, and
// the heights within fixed ranges, so every bridge fits in the world box [0, world_size_m]^3.
//
// The triangle mesh is the union of the parts' surfaces, each box face split into a grid of
// at most mesh_cell_m squares so that POIs sampled on mesh vertices cover the whole surface.
// The mesh is not a boolean union: faces of overlapping parts intersect and vertices inside
// another part exist (see vertex_inside_other_part). Host-only (allocates).
#pragma once
#include <stdint.h>

#include <array>
#include <string>
#include <vector>

#include "xd/rtcore/status.h"
#include "xd/sim/vec3.h"

namespace xd::sim {

// An oriented box: centre, three orthonormal axes and the half extent along each.
struct ConvexPart {
  Vec3 center;
  std::array<Vec3, 3> axes{Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
  Vec3 half_extent_m;
  const char* kind = "";  // "deck", "pier", "girder", "chord", "vertical", "diagonal"

  std::array<Vec3, 8> corners() const;
  // The support point in direction d (libccd's support function): O(1).
  Vec3 support(Vec3 d) const;
  bool contains(Vec3 p, float margin_m) const;  // inside, shrunk by margin_m on every side
  void aabb(Vec3* lo, Vec3* hi) const;
};

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from outside
  std::vector<uint32_t> vertex_part;               // the part each vertex was made for
};

struct BridgeParams {
  uint64_t seed = 1;
  float world_size_m = 10.0f;  // the cubic world box [0, world_size_m]^3; ground at z = 0
  float mesh_cell_m = 0.5f;    // largest side of a mesh face cell
};

struct Bridge {
  BridgeParams params;
  std::vector<ConvexPart> parts;
  TriangleMesh mesh;
};

// Errors: kInvalidArgument when world_size_m is outside [6, 100] or mesh_cell_m outside
// [0.05, 10].
Status generate_bridge(const BridgeParams& params, Bridge* out);

// True when mesh vertex v lies strictly inside a part other than its own (deeper than
// margin_m): such a vertex cannot be seen from outside.
bool vertex_inside_other_part(const Bridge& bridge, uint32_t v, float margin_m);

// OFF (Geomview; CGAL, MeshLab) and Wavefront OBJ (Blender, MeshLab). Text, "%.6g" coordinates.
Status write_off(const TriangleMesh& mesh, const std::string& path, std::string* error);
Status write_obj(const TriangleMesh& mesh, const std::string& path, std::string* error);
// Reads the OFF subset write_off writes (triangles only). kCorrupt with a message otherwise.
Status read_off(const std::string& path, TriangleMesh* out, std::string* error);
// The convex parts, one line each: kind cx cy cz  ax0 ax1 ax2  ... hx hy hz.
Status write_parts(const std::vector<ConvexPart>& parts, const std::string& path, std::string* error);

}  // namespace xd::sim
