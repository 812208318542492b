// Private to sim/: the walls as one static Box2D body (a box fixture per wall box: a maze's wall
// cells or a map's merged boxes, no friction, no restitution), shared by the point maze and the car world.
#pragma once
#include <box2d/box2d.h>

#include "xd/sim/maze_layout.h"

namespace xd::sim::detail {

inline b2Body* add_wall_body(b2World* world, const WallMap& wall_map) {
  b2BodyDef wall_def;
  wall_def.type = b2_staticBody;
  b2Body* walls = world->CreateBody(&wall_def);
  for (const WallRect& w : wall_map.walls()) {
    b2PolygonShape box;
    box.SetAsBox(w.half_x_m, w.half_y_m, b2Vec2(w.center.x, w.center.y), 0.0f);
    b2FixtureDef fixture;
    fixture.shape = &box;
    fixture.friction = 0.0f;
    fixture.restitution = 0.0f;
    walls->CreateFixture(&fixture);
  }
  return walls;
}

inline b2Body* add_wall_body(b2World* world, const MazeLayout& layout) {
  return add_wall_body(world, layout.wall_map());
}

}  // namespace xd::sim::detail
