// The project's one CGAL translation unit (about 12 s and 1 GB to compile): the AABB tree of
// the bridge mesh for line-of-sight queries. Everything else about viewpoints is in viewpoints.cc.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <list>

#include "xd/inspect/viewpoints.h"

namespace xd::inspect {
namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Segment = Kernel::Segment_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point to_point(sim::Vec3 v) { return Point(v.x, v.y, v.z); }
}  // namespace

struct LineOfSight::Tree {
  std::vector<Triangle> triangles;
  ::xd::inspect::Tree tree;
};

LineOfSight::LineOfSight(const sim::TriangleMesh& mesh) : tree_(new Tree) {
  for (const auto& t : mesh.triangles) {
    const Triangle tri(to_point(mesh.vertices[t[0]]), to_point(mesh.vertices[t[1]]), to_point(mesh.vertices[t[2]]));
    if (!tri.is_degenerate()) tree_->triangles.push_back(tri);
  }
  tree_->tree.insert(tree_->triangles.begin(), tree_->triangles.end());
  tree_->tree.build();
}

LineOfSight::~LineOfSight() = default;

bool LineOfSight::clear(sim::Vec3 a, sim::Vec3 b) const {
  return !tree_->tree.do_intersect(Segment(to_point(a), to_point(b)));
}

size_t LineOfSight::triangle_count() const { return tree_->triangles.size(); }

}  // namespace xd::inspect
