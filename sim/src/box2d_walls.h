// Private to sim/: the maze's walls as one static Box2D body (a box fixture per wall cell,
// no friction, no restitution), shared by the point maze and the car world.
#pragma once
#include <box2d/box2d.h>

#include "xd/sim/maze_layout.h"

namespace xd::sim::detail {

inline b2Body* add_wall_body(b2World* world, const MazeLayout& layout) {
  b2BodyDef wall_def;
  wall_def.type = b2_staticBody;
  b2Body* walls = world->CreateBody(&wall_def);
  for (const WallBox& w : layout.walls()) {
    b2PolygonShape box;
    box.SetAsBox(w.half_extent_m, w.half_extent_m, b2Vec2(w.center.x, w.center.y), 0.0f);
    b2FixtureDef fixture;
    fixture.shape = &box;
    fixture.friction = 0.0f;
    fixture.restitution = 0.0f;
    walls->CreateFixture(&fixture);
  }
  return walls;
}

}  // namespace xd::sim::detail
