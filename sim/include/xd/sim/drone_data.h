// Offline drone data after the paper's recipe (section "Inspection planning"):
//   free space on a 3-D grid (rho = 0.25 m, 18-connected, 5 sphere samples per edge),
//   random start/goal pairs drawn uniformly in the cubic world box, each attached to the
//   grid through its 6 nearest grid vertices, A* with the Euclidean heuristic,
//   a per-axis PID tracking the path on the double integrator (dt 0.05 s, |a|inf <= 3),
//   rollouts clipped to 200 steps, colliding rollouts discarded, 5000 trajectories.
// States are (p, v) in R^6; actions are the clipped accelerations (R^3).
//
// Choices the paper leaves open (documented in docs/inspection.md): the path is followed by
// a carrot moving along it at a cruise speed drawn per episode in [1, 2] m/s; a rollout that
// reaches the goal early hovers there until row 200, so every episode has 200 rows; planning
// uses the drone radius plus plan_margin_m so that tracking error rarely turns into contact.
// Deterministic: one Pcg32 from the seed. Host-only (allocates).
#pragma once
#include <stdint.h>

#include <vector>

#include "xd/rtcore/status.h"
#include "xd/sim/dataset.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/drone_world.h"

namespace xd::sim {

// Per-axis PID on the double integrator: a = kp e + kd (v_ref - v) + ki int(e), e = p_ref - p.
// The integral is clamped to +-integral_limit so that a long saturation does not wind it up.
struct AxisPid {
  float kp = 6.0f;
  float kd = 4.0f;
  float ki = 0.5f;
  float integral_limit = 1.0f;
};

class PidTracker3 {
 public:
  explicit PidTracker3(const AxisPid& gains = AxisPid{}) : gains_(gains) {}
  void reset() { integral_ = Vec3{}; }
  Vec3 command(const DroneState& s, Vec3 p_ref, Vec3 v_ref, float dt_s);

 private:
  AxisPid gains_;
  Vec3 integral_;
};

// The free-space lattice: vertices at (i, j, k) * rho for 1 <= i, j, k < size / rho.
class FreeSpaceGrid {
 public:
  // Marks every vertex whose sphere (radius_m) is collision-free. Cost: vertices x parts.
  FreeSpaceGrid(const BridgeCollider& collider, float world_size_m, float resolution_m, float radius_m,
                int edge_samples);

  uint32_t vertex_count() const { return static_cast<uint32_t>(free_.size()); }
  uint32_t free_count() const { return free_count_; }
  bool free(uint32_t v) const { return free_[v] != 0; }
  Vec3 position(uint32_t v) const;
  // A* from p to q, both attached through their 6 nearest free grid vertices with a free
  // segment. Returns false when either cannot be attached or no path exists; else the
  // polyline p, grid vertices..., q.
  bool plan(Vec3 p, Vec3 q, std::vector<Vec3>* path);

 private:
  uint32_t index(int i, int j, int k) const { return static_cast<uint32_t>((k * n_ + j) * n_ + i); }
  bool edge_free(uint32_t v, int dir);
  int attach(Vec3 p, uint32_t* vertices, float* costs) const;

  const BridgeCollider& collider_;
  float resolution_m_;
  float radius_m_;
  int edge_samples_;
  int n_;  // vertices per axis
  std::vector<uint8_t> free_;
  uint32_t free_count_ = 0;
  std::vector<uint8_t> edge_state_;  // vertex x 18 directions: 0 unknown, 1 free, 2 blocked
  std::vector<float> g_;
  std::vector<uint32_t> parent_;
  std::vector<uint32_t> touched_;
};

struct DroneDataRecipe {
  uint32_t episodes = 5000;
  uint32_t rows_per_episode = 200;
  float grid_resolution_m = 0.25f;
  int edge_samples = 5;
  float plan_margin_m = 0.05f;
  float min_speed_mps = 1.0f;
  float max_speed_mps = 2.0f;
  uint32_t max_attempts = 0;  // 0: 20 x episodes
  AxisPid pid;
};

struct DroneDataStats {
  uint32_t attempts = 0;
  uint32_t discarded_no_path = 0;   // start or goal not attachable, or disconnected
  uint32_t discarded_contact = 0;   // the rollout touched the bridge
  uint32_t discarded_out_of_box = 0;
  uint32_t grid_vertices = 0;
  uint32_t grid_free_vertices = 0;
};

// out->env = "drone-bridge-s<bridge seed>"; observation_dim 6, action_dim 3.
// Errors: kInvalidArgument for zero episodes/rows or bad recipe numbers; kOutOfRange when
// max_attempts run out before `episodes` trajectories were accepted.
Status generate_drone_dataset(const Bridge& bridge, const DroneParams& drone, const DroneDataRecipe& recipe,
                              uint64_t seed, Dataset* out, DroneDataStats* stats, ProgressFn progress = nullptr,
                              void* progress_user = nullptr);

}  // namespace xd::sim
