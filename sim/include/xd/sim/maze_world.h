// The maze simulated with Box2D 2.4: one static body holding a box fixture per wall box (a
// MazeLayout's wall cells, or an occupancy map's merged boxes: wall_map.h), and one dynamic
// circle (radius 0.7 m) per agent. Reproduces OGBench's PointMaze step:
// the point is displaced by 0.2 * clip(a, -1, 1) per 0.1 s env step unless a wall (or another
// agent) stops it.
//
// How a step works: each agent's velocity is set to displacement / 0.1 s, the world advances
// in `substeps` Box2D steps (default 5 x 0.02 s, like OGBench's frame_skip 5 x 0.02 s), then
// every velocity is zeroed, so no momentum carries over. Friction and restitution are zero,
// agents are bullets (continuous collision), sleeping is off. A point pushed into a wall first
// stops >= 0.700 m from its face and settles at about 0.7115 m (kCollisionRadius_m below;
// measured in tests/sim/maze_world_test.cc, see docs/maze-world.md). It never tunnels.
//
// Determinism: the same positions and actions give bit-identical states (single thread,
// fixed iteration counts). Host-only: Box2D allocates inside the world. Not thread-safe.
// Cost: about 1-3 us per env step for one agent on a desktop core (see docs/maze-world.md).
#pragma once
#include <stdint.h>

#include <memory>

#include "xd/rtcore/status.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/vec2.h"

class b2World;
class b2Body;

namespace xd::sim {

constexpr float kAgentRadius_m = 0.7f;  // OGBench's point radius: the clearance we guarantee
// The Box2D circle is a little larger than the point. Box2D's continuous collision stops a
// fast body where the shapes' cores are (r + skin - 3 * linearSlop) apart, i.e. 0.695 m from
// a face for r = 0.7 with the 0.01 m polygon skin and 0.005 m slop. The extra 6.5 mm keeps
// even that transient stop >= 0.700 m; at rest against a face the point sits 0.7115 m away.
constexpr float kCollisionRadius_m = 0.7065f;
constexpr float kEnvStep_s = 0.1f;
constexpr float kActionScale_m = 0.2f;  // displacement per unit action per env step
constexpr int kMaxAgents = 16;

struct MazeWorldDef {
  int agent_count = 1;         // 1 .. kMaxAgents
  int substeps = 5;            // Box2D steps per env step, 1 .. 50
  bool agent_contacts = true;  // false: agents pass through each other (walls still stop them)
};

class MazeWorld {
 public:
  // Agents start at walls.spawn() (a maze: the centre of the first free cell); place them with
  // set_position. An invalid def (agent_count or substeps out of range) is clamped into range.
  // walls (or the layout) outlives the world.
  MazeWorld(const WallMap& walls, const MazeWorldDef& def = MazeWorldDef());
  MazeWorld(const MazeLayout& layout, const MazeWorldDef& def = MazeWorldDef())
      : MazeWorld(layout.wall_map(), def) {}
  ~MazeWorld();
  MazeWorld(const MazeWorld&) = delete;
  MazeWorld& operator=(const MazeWorld&) = delete;

  const WallMap& walls() const { return walls_; }
  int agent_count() const { return agent_count_; }

  // Teleports an agent (velocity zero). kOutOfRange for a bad agent index; kInvalidArgument
  // for a non-finite xy or one whose disk would overlap a wall.
  Status set_position(int agent, Vec2 xy);
  Vec2 position(int agent) const;

  // One 0.1 s env step for all agents: actions[k] is agent k's action, clipped to [-1, 1]
  // per axis here. count must equal agent_count(). kInvalidArgument for a wrong count or a
  // NaN action (nothing moves then).
  Status step(const Vec2* actions, int count);
  Status step(Vec2 action) { return step(&action, 1); }

  // FNV-1a 64 over the bit patterns of every agent's position: a determinism fingerprint.
  uint64_t state_hash() const;

 private:
  const WallMap& walls_;
  std::unique_ptr<b2World> world_;
  b2Body* agents_[kMaxAgents] = {};
  int agent_count_ = 1;
  int substeps_ = 5;
};

// clip(v, -1, 1) per axis; NaN stays NaN.
Vec2 clip_action(Vec2 a);

}  // namespace xd::sim
