// The drone world: point-mass drones with the paper's double integrator among the convex
// parts of a bridge, collisions through libccd.
//
// Dynamics (per drone, per step): a is clipped to |a|inf <= max_accel, then
//   p' = p + dt * v,  v' = v + dt * a      (explicit Euler, as the paper writes it)
// A drone is a sphere of radius_m. It is in contact when the sphere intersects a part
// (libccd MPR); contact time is the number of steps ending in contact times dt. Leaving the
// world box [0, size]^3 is counted separately (out_of_bounds_steps); the world does not stop
// a drone. Several drones share one world; they do not collide with each other (the paper's
// task has one drone; inter-drone contact belongs to the multi-agent work).
// The penetration depth is computed exactly for the boxes (libccd's MPR estimate is not a
// depth). Host-only (the world allocates per drone), so it stays in sim/.
#pragma once
#include <stdint.h>

#include <vector>

#include "xd/sim/bridge.h"
#include "xd/sim/vec3.h"

namespace xd::sim {

struct DroneParams {
  float dt_s = 0.05f;
  float max_accel_mps2 = 3.0f;  // |a|inf bound
  float radius_m = 0.15f;
};

struct DroneState {
  Vec3 position_m;
  Vec3 velocity_mps;
};

// Sphere-versus-parts queries. Parts are copied; each query tests only the parts whose
// bounding box, grown by the radius, contains the centre (O(parts) compares, then libccd).
class BridgeCollider {
 public:
  explicit BridgeCollider(const std::vector<ConvexPart>& parts);

  bool sphere_collides(Vec3 center, float radius_m) const;
  // Deepest penetration of the sphere into any part (exact for its oriented boxes: how far the
  // sphere must move to clear the part), 0 if none.
  float penetration_depth_m(Vec3 center, float radius_m) const;
  // `samples` evenly spaced spheres from a to b, both ends included (samples >= 2).
  bool segment_free(Vec3 a, Vec3 b, float radius_m, int samples) const;
  size_t part_count() const { return parts_.size(); }

 private:
  bool near_part(size_t k, Vec3 c, float r) const;
  std::vector<ConvexPart> parts_;
  std::vector<Vec3> lo_, hi_;
};

class DroneWorld {
 public:
  DroneWorld(const Bridge& bridge, const DroneParams& params, uint32_t drone_count);

  uint32_t drone_count() const { return static_cast<uint32_t>(states_.size()); }
  const DroneParams& params() const { return params_; }
  const BridgeCollider& collider() const { return collider_; }
  float world_size_m() const { return world_size_m_; }

  void set_state(uint32_t drone, const DroneState& state) { states_[drone] = state; }
  const DroneState& state(uint32_t drone) const { return states_[drone]; }
  // One step of every drone: accel_mps2 has drone_count() entries (clipped here).
  void step(const Vec3* accel_mps2);
  // Clips a to the box |a|inf <= max_accel.
  Vec3 clip_accel(Vec3 a) const;

  bool in_contact(uint32_t drone) const { return in_contact_[drone] != 0; }
  uint32_t contact_steps(uint32_t drone) const { return contact_steps_[drone]; }
  float contact_s(uint32_t drone) const { return static_cast<float>(contact_steps_[drone]) * params_.dt_s; }
  float max_penetration_m(uint32_t drone) const { return max_penetration_m_[drone]; }
  uint32_t out_of_bounds_steps(uint32_t drone) const { return out_of_bounds_steps_[drone]; }
  void reset_counters();

 private:
  DroneParams params_;
  float world_size_m_;
  BridgeCollider collider_;
  std::vector<DroneState> states_;
  std::vector<uint8_t> in_contact_;
  std::vector<uint32_t> contact_steps_;
  std::vector<uint32_t> out_of_bounds_steps_;
  std::vector<float> max_penetration_m_;
};

}  // namespace xd::sim
