// Drone dynamics and libccd sphere-versus-box queries.
#include "xd/sim/drone_world.h"

#include <ccd/ccd.h>
#include <ccd/vec3.h>

#include <math.h>

#include <algorithm>

namespace xd::sim {
namespace {

struct SphereShape {
  Vec3 center;
  float radius_m;
};

void box_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const auto* part = static_cast<const ConvexPart*>(obj);
  const Vec3 p = part->support(
      {static_cast<float>(dir->v[0]), static_cast<float>(dir->v[1]), static_cast<float>(dir->v[2])});
  ccdVec3Set(out, p.x, p.y, p.z);
}

void sphere_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const auto* s = static_cast<const SphereShape*>(obj);
  ccd_vec3_t d;
  ccdVec3Copy(&d, dir);
  const ccd_real_t len = CCD_SQRT(ccdVec3Len2(&d));
  if (len > 0) ccdVec3Scale(&d, s->radius_m / len);
  ccdVec3Set(out, s->center.x + d.v[0], s->center.y + d.v[1], s->center.z + d.v[2]);
}

void box_center(const void* obj, ccd_vec3_t* out) {
  const auto* part = static_cast<const ConvexPart*>(obj);
  ccdVec3Set(out, part->center.x, part->center.y, part->center.z);
}

void sphere_center(const void* obj, ccd_vec3_t* out) {
  const auto* s = static_cast<const SphereShape*>(obj);
  ccdVec3Set(out, s->center.x, s->center.y, s->center.z);
}

float half_extent(const ConvexPart& part, int axis) {
  return axis == 0 ? part.half_extent_m.x : (axis == 1 ? part.half_extent_m.y : part.half_extent_m.z);
}

ccd_t make_ccd() {
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = box_support;
  ccd.support2 = sphere_support;
  ccd.center1 = box_center;
  ccd.center2 = sphere_center;
  ccd.max_iterations = 100;
  ccd.mpr_tolerance = 1e-6;
  return ccd;
}

}  // namespace

BridgeCollider::BridgeCollider(const std::vector<ConvexPart>& parts) : parts_(parts) {
  lo_.resize(parts_.size());
  hi_.resize(parts_.size());
  for (size_t k = 0; k < parts_.size(); ++k) parts_[k].aabb(&lo_[k], &hi_[k]);
}

bool BridgeCollider::near_part(size_t k, Vec3 c, float r) const {
  return c.x >= lo_[k].x - r && c.x <= hi_[k].x + r && c.y >= lo_[k].y - r && c.y <= hi_[k].y + r &&
         c.z >= lo_[k].z - r && c.z <= hi_[k].z + r;
}

bool BridgeCollider::sphere_collides(Vec3 center, float radius_m) const {
  const ccd_t ccd = make_ccd();
  const SphereShape sphere{center, radius_m};
  for (size_t k = 0; k < parts_.size(); ++k) {
    if (near_part(k, center, radius_m) && ccdMPRIntersect(&parts_[k], &sphere, &ccd)) return true;
  }
  return false;
}

// Exact for a sphere and an oriented box: r minus the centre's distance to the box outside it,
// r plus the distance to the nearest face inside it. (libccd's MPR penetration measures along the
// line between the two centres, which for a long chord can be metres: it reported 2.1 m for a
// 0.15 m sphere.)
float BridgeCollider::penetration_depth_m(Vec3 center, float radius_m) const {
  float deepest = 0.0f;
  for (size_t k = 0; k < parts_.size(); ++k) {
    if (!near_part(k, center, radius_m)) continue;
    const ConvexPart& part = parts_[k];
    const Vec3 r = center - part.center;
    float outside_sq = 0.0f, inside = INFINITY;
    for (int a = 0; a < 3; ++a) {
      const float excess = fabsf(dot(r, part.axes[a])) - half_extent(part, a);
      if (excess > 0.0f) outside_sq += excess * excess;
      inside = std::min(inside, -excess);
    }
    const float depth = outside_sq > 0.0f ? radius_m - sqrtf(outside_sq) : radius_m + inside;
    deepest = std::max(deepest, depth);
  }
  return deepest;
}

bool BridgeCollider::segment_free(Vec3 a, Vec3 b, float radius_m, int samples) const {
  for (int i = 0; i < samples; ++i) {
    const float t = samples == 1 ? 0.0f : static_cast<float>(i) / static_cast<float>(samples - 1);
    if (sphere_collides(a + t * (b - a), radius_m)) return false;
  }
  return true;
}

DroneWorld::DroneWorld(const Bridge& bridge, const DroneParams& params, uint32_t drone_count)
    : params_(params),
      world_size_m_(bridge.params.world_size_m),
      collider_(bridge.parts),
      states_(drone_count),
      in_contact_(drone_count, 0),
      contact_steps_(drone_count, 0),
      out_of_bounds_steps_(drone_count, 0),
      max_penetration_m_(drone_count, 0.0f) {}

Vec3 DroneWorld::clip_accel(Vec3 a) const {
  const float m = params_.max_accel_mps2;
  const auto clip = [m](float x) { return x != x ? 0.0f : std::min(m, std::max(-m, x)); };  // NaN -> 0
  return {clip(a.x), clip(a.y), clip(a.z)};
}

void DroneWorld::step(const Vec3* accel_mps2) {
  const float dt = params_.dt_s;
  for (uint32_t i = 0; i < states_.size(); ++i) {
    DroneState& s = states_[i];
    const Vec3 a = clip_accel(accel_mps2[i]);
    s.position_m = s.position_m + dt * s.velocity_mps;
    s.velocity_mps = s.velocity_mps + dt * a;
    const float depth = collider_.penetration_depth_m(s.position_m, params_.radius_m);
    in_contact_[i] = depth > 0.0f || collider_.sphere_collides(s.position_m, params_.radius_m);
    if (in_contact_[i]) ++contact_steps_[i];
    max_penetration_m_[i] = std::max(max_penetration_m_[i], depth);
    const Vec3 p = s.position_m;
    const float hi = world_size_m_;
    if (p.x < 0 || p.y < 0 || p.z < 0 || p.x > hi || p.y > hi || p.z > hi) ++out_of_bounds_steps_[i];
  }
}

void DroneWorld::reset_counters() {
  std::fill(in_contact_.begin(), in_contact_.end(), 0);
  std::fill(contact_steps_.begin(), contact_steps_.end(), 0);
  std::fill(out_of_bounds_steps_.begin(), out_of_bounds_steps_.end(), 0);
  std::fill(max_penetration_m_.begin(), max_penetration_m_.end(), 0.0f);
}

}  // namespace xd::sim
