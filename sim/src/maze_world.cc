#include "xd/sim/maze_world.h"

#include <box2d/box2d.h>

#include <cmath>

#include "box2d_walls.h"
#include "xd/rtcore/hash.h"

namespace xd::sim {
namespace {

// Box2D's recommended iteration counts; fixed so that reruns are bit-identical.
constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;

int clamp_int(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

float clip_unit(float v) {
  if (v > 1.0f) return 1.0f;
  if (v < -1.0f) return -1.0f;
  return v;  // NaN passes through and is rejected by step()
}

}  // namespace

Vec2 clip_action(Vec2 a) { return {clip_unit(a.x), clip_unit(a.y)}; }

MazeWorld::MazeWorld(const WallMap& wall_map, const MazeWorldDef& def)
    : walls_(wall_map),
      world_(new b2World(b2Vec2(0.0f, 0.0f))),
      agent_count_(clamp_int(def.agent_count, 1, kMaxAgents)),
      substeps_(clamp_int(def.substeps, 1, 50)) {
  world_->SetAllowSleeping(false);
  world_->SetContinuousPhysics(true);

  detail::add_wall_body(world_.get(), walls_);

  const Vec2 start = walls_.spawn();
  for (int k = 0; k < agent_count_; ++k) {
    b2BodyDef body_def;
    body_def.type = b2_dynamicBody;
    body_def.position.Set(start.x, start.y);
    body_def.fixedRotation = true;
    body_def.bullet = true;
    agents_[k] = world_->CreateBody(&body_def);
    b2CircleShape circle;
    circle.m_radius = kCollisionRadius_m;
    b2FixtureDef fixture;
    fixture.shape = &circle;
    fixture.density = 1.0f;
    fixture.friction = 0.0f;
    fixture.restitution = 0.0f;
    // A shared negative group index means "never collide with each other".
    if (!def.agent_contacts) fixture.filter.groupIndex = -1;
    agents_[k]->CreateFixture(&fixture);
  }
}

MazeWorld::~MazeWorld() = default;

Status MazeWorld::set_position(int agent, Vec2 xy) {
  if (agent < 0 || agent >= agent_count_) return Status::kOutOfRange;
  if (!std::isfinite(xy.x) || !std::isfinite(xy.y)) return Status::kInvalidArgument;
  if (walls_.distance_to_walls_m(xy) < kAgentRadius_m) return Status::kInvalidArgument;
  agents_[agent]->SetTransform(b2Vec2(xy.x, xy.y), 0.0f);
  agents_[agent]->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
  return Status::kOk;
}

Vec2 MazeWorld::position(int agent) const {
  if (agent < 0 || agent >= agent_count_) return Vec2{NAN, NAN};
  const b2Vec2& p = agents_[agent]->GetPosition();
  return {p.x, p.y};
}

Status MazeWorld::step(const Vec2* actions, int count) {
  if (actions == nullptr || count != agent_count_) return Status::kInvalidArgument;
  for (int k = 0; k < count; ++k) {
    if (std::isnan(actions[k].x) || std::isnan(actions[k].y)) return Status::kInvalidArgument;
  }
  const float substep_s = kEnvStep_s / static_cast<float>(substeps_);
  for (int k = 0; k < count; ++k) {
    const Vec2 a = clip_action(actions[k]);
    // Velocity that covers the displacement over the whole env step.
    agents_[k]->SetLinearVelocity(b2Vec2(kActionScale_m * a.x / kEnvStep_s, kActionScale_m * a.y / kEnvStep_s));
  }
  for (int s = 0; s < substeps_; ++s) world_->Step(substep_s, kVelocityIterations, kPositionIterations);
  for (int k = 0; k < count; ++k) agents_[k]->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
  return Status::kOk;
}

uint64_t MazeWorld::state_hash() const {
  uint64_t h = kFnv1a64Offset;
  for (int k = 0; k < agent_count_; ++k) {
    const b2Vec2& p = agents_[k]->GetPosition();
    h = fnv1a64(&p.x, sizeof(p.x), h);
    h = fnv1a64(&p.y, sizeof(p.y), h);
  }
  return h;
}

}  // namespace xd::sim
