#include "xd/sim/car_world.h"

#include <box2d/box2d.h>

#include <cmath>

#include "../box2d_walls.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/car_footprint.h"
#include "xd/sim/maze_world.h"

namespace xd::sim {
namespace {

constexpr int kVelocityIterations = 8;  // Box2D's recommended counts, fixed for bit-identical reruns
constexpr int kPositionIterations = 3;
// A substep that ends farther than this from the arc's pose was obstructed. Float rounding of
// a free substep stays below 1e-5 m at maze coordinates (< 50 m).
constexpr double kObstructed_m = 1e-4;
constexpr double kObstructed_rad = 1e-4;
constexpr double kPi = 3.14159265358979323846;

int clamp_int(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

double wrap_angle(double a) {
  a = std::fmod(a, 2.0 * kPi);
  if (a > kPi) a -= 2.0 * kPi;
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

// sin(u) / u, exact to double rounding also near 0.
double sinc(double u) { return std::fabs(u) < 1e-4 ? 1.0 - u * u / 6.0 : std::sin(u) / u; }

// Signed distance over h seconds from speed v0 under acceleration a with the speed clamped to
// [lo, hi]; *v1 is the speed at the end.
double travel_m(double v0, double a, double h, double lo, double hi, double* v1) {
  const double free_v1 = v0 + a * h;
  if (free_v1 >= lo && free_v1 <= hi) {
    *v1 = free_v1;
    return v0 * h + 0.5 * a * h * h;
  }
  const double limit = free_v1 > hi ? hi : lo;
  const double t = (limit - v0) / a;  // a != 0 here: v0 is in range
  *v1 = limit;
  return v0 * t + 0.5 * a * t * t + limit * (h - t);
}

}  // namespace

void car_plan_state(const CarState& s, float out[planners::kCarStateDim]) {
  out[planners::kCarX] = s.x_m;
  out[planners::kCarY] = s.y_m;
  out[planners::kCarCos] = static_cast<float>(std::cos(static_cast<double>(s.heading_rad)));
  out[planners::kCarSin] = static_cast<float>(std::sin(static_cast<double>(s.heading_rad)));
  out[planners::kCarSpeed] = s.speed_mps;
}

CarState car_kinematic_step(const planners::CarModel& model, const CarState& s, const planners::CarControl& c,
                            double dt_s) {
  const double a = clampd(c.accel_mps2, -model.max_accel_mps2, model.max_accel_mps2);
  const double steer = clampd(c.steer_rad, -model.max_steer_rad, model.max_steer_rad);
  double v1;
  const double d = travel_m(s.speed_mps, a, dt_s, model.min_speed_mps, model.max_speed_mps, &v1);
  const double dpsi = std::tan(steer) / model.wheelbase_m * d;
  const double chord = d * sinc(0.5 * dpsi), mid = s.heading_rad + 0.5 * dpsi;
  return CarState{static_cast<float>(s.x_m + chord * std::cos(mid)),
                  static_cast<float>(s.y_m + chord * std::sin(mid)),
                  static_cast<float>(wrap_angle(s.heading_rad + dpsi)), static_cast<float>(v1)};
}

CarWorld::CarWorld(const MazeLayout& layout, const CarWorldDef& def)
    : layout_(layout),
      model_(def.model),
      world_(new b2World(b2Vec2(0.0f, 0.0f))),
      car_count_(clamp_int(def.car_count, 1, kMaxCars)),
      substeps_(clamp_int(def.substeps, 1, 50)),
      car_contacts_(def.car_contacts) {
  world_->SetAllowSleeping(false);
  world_->SetContinuousPhysics(true);
  detail::add_wall_body(world_.get(), layout_);
  for (int k = 0; k < car_count_; ++k) {
    const Vec2 at = MazeLayout::cell_center(layout_.free_cells()[static_cast<size_t>(k)]);
    b2BodyDef body_def;
    body_def.type = b2_dynamicBody;
    body_def.position.Set(at.x, at.y);
    body_def.bullet = true;  // continuous collision against the other cars too
    cars_[k] = world_->CreateBody(&body_def);
    b2PolygonShape box;
    const float centre_ahead_m = 0.5f * model_.length_m - model_.rear_overhang_m;
    box.SetAsBox(0.5f * model_.length_m, 0.5f * model_.width_m, b2Vec2(centre_ahead_m, 0.0f), 0.0f);
    b2FixtureDef fixture;
    fixture.shape = &box;
    fixture.density = 1.0f;
    fixture.friction = 0.0f;
    fixture.restitution = 0.0f;
    if (!def.car_contacts) fixture.filter.groupIndex = -1;  // a shared negative group never collides
    cars_[k]->CreateFixture(&fixture);
  }
}

CarWorld::~CarWorld() = default;

Status CarWorld::set_state(int car, const CarState& s) {
  if (car < 0 || car >= car_count_) return Status::kOutOfRange;
  if (!std::isfinite(s.x_m) || !std::isfinite(s.y_m) || !std::isfinite(s.heading_rad) ||
      !std::isfinite(s.speed_mps)) {
    return Status::kInvalidArgument;
  }
  if (s.speed_mps < model_.min_speed_mps || s.speed_mps > model_.max_speed_mps)
    return Status::kInvalidArgument;
  const CarPose pose{s.x_m, s.y_m, s.heading_rad};
  if (car_hits_walls(layout_, model_, pose, 0.0)) return Status::kInvalidArgument;
  if (car_contacts_) {
    for (int k = 0; k < car_count_; ++k) {
      if (k == car) continue;
      const CarState o = state(k);
      if (cars_overlap(model_, pose, CarPose{o.x_m, o.y_m, o.heading_rad}, 0.0))
        return Status::kInvalidArgument;
    }
  }
  cars_[car]->SetTransform(b2Vec2(s.x_m, s.y_m), static_cast<float>(wrap_angle(s.heading_rad)));
  cars_[car]->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
  cars_[car]->SetAngularVelocity(0.0f);
  speed_mps_[car] = s.speed_mps;
  contact_[car] = false;
  contact_steps_[car] = 0;
  return Status::kOk;
}

CarState CarWorld::state(int car) const {
  if (car < 0 || car >= car_count_) return CarState{NAN, NAN, NAN, NAN};
  const b2Vec2& p = cars_[car]->GetPosition();
  return CarState{p.x, p.y, static_cast<float>(wrap_angle(cars_[car]->GetAngle())), speed_mps_[car]};
}

Status CarWorld::step(const planners::CarControl* controls, int count) {
  if (controls == nullptr || count != car_count_) return Status::kInvalidArgument;
  for (int k = 0; k < count; ++k) {
    if (std::isnan(controls[k].accel_mps2) || std::isnan(controls[k].steer_rad))
      return Status::kInvalidArgument;
  }
  const double h = static_cast<double>(kEnvStep_s) / substeps_;
  double accel[kMaxCars], curvature[kMaxCars];
  bool stopped[kMaxCars] = {};
  b2Vec2 target_p[kMaxCars];
  double target_angle[kMaxCars];
  for (int k = 0; k < count; ++k) {
    accel[k] = clampd(controls[k].accel_mps2, -model_.max_accel_mps2, model_.max_accel_mps2);
    const double steer = clampd(controls[k].steer_rad, -model_.max_steer_rad, model_.max_steer_rad);
    curvature[k] = std::tan(steer) / model_.wheelbase_m;
  }
  for (int s = 0; s < substeps_; ++s) {
    for (int k = 0; k < count; ++k) {
      b2Body* body = cars_[k];
      const b2Vec2 p = body->GetPosition();
      const double angle = body->GetAngle();
      double distance_m = 0.0;
      if (!stopped[k]) {
        double v1;
        distance_m = travel_m(speed_mps_[k], accel[k], h, model_.min_speed_mps, model_.max_speed_mps, &v1);
        speed_mps_[k] = static_cast<float>(v1);
      }
      // The rear axle's chord of the arc: length s sinc(dpsi / 2), at heading psi + dpsi / 2.
      const double dpsi = curvature[k] * distance_m;
      const double chord = distance_m * sinc(0.5 * dpsi);
      const double mid = angle + 0.5 * dpsi;
      target_p[k] = b2Vec2(static_cast<float>(p.x + chord * std::cos(mid)),
                           static_cast<float>(p.y + chord * std::sin(mid)));
      target_angle[k] = angle + dpsi;
      // Box2D moves the centre of mass: aim it where the target pose puts it.
      const b2Vec2 centre_local = body->GetLocalCenter();
      const b2Rot q(static_cast<float>(target_angle[k]));
      const b2Vec2 target_centre = target_p[k] + b2Mul(q, centre_local);
      const b2Vec2 centre = body->GetWorldCenter();
      const float inv_h = static_cast<float>(1.0 / h);
      body->SetLinearVelocity(inv_h * (target_centre - centre));
      body->SetAngularVelocity(static_cast<float>(dpsi / h));
    }
    world_->Step(static_cast<float>(h), kVelocityIterations, kPositionIterations);
    for (int k = 0; k < count; ++k) {
      const b2Vec2 p = cars_[k]->GetPosition();
      const double dx = p.x - target_p[k].x, dy = p.y - target_p[k].y;
      if (dx * dx + dy * dy > kObstructed_m * kObstructed_m ||
          std::fabs(cars_[k]->GetAngle() - target_angle[k]) > kObstructed_rad) {
        stopped[k] = true;
        speed_mps_[k] = 0.0f;
      }
    }
  }
  for (int k = 0; k < count; ++k) {
    cars_[k]->SetLinearVelocity(b2Vec2(0.0f, 0.0f));
    cars_[k]->SetAngularVelocity(0.0f);
    contact_[k] = stopped[k];
    if (stopped[k]) ++contact_steps_[k];
  }
  return Status::kOk;
}

uint64_t CarWorld::state_hash() const {
  uint64_t h = kFnv1a64Offset;
  for (int k = 0; k < car_count_; ++k) {
    const b2Vec2& p = cars_[k]->GetPosition();
    const float angle = cars_[k]->GetAngle();
    h = fnv1a64(&p.x, sizeof(p.x), h);
    h = fnv1a64(&p.y, sizeof(p.y), h);
    h = fnv1a64(&angle, sizeof(angle), h);
    h = fnv1a64(&speed_mps_[k], sizeof(speed_mps_[k]), h);
    h = fnv1a64(&contact_steps_[k], sizeof(contact_steps_[k]), h);
  }
  return h;
}

}  // namespace xd::sim
