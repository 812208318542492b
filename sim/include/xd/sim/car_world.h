// The car world: kinematic bicycles (planners::CarModel) in an OGBench maze layout, simulated
// with Box2D 2.4 so that a car stops at a wall or at another car.
//
// Each car is a dynamic Box2D body whose origin is the rear axle (the reference point of its
// state); its fixture is the model's rectangle, 1.2 m x 0.6 m with the rear axle 0.1 m ahead
// of the rear bumper (so 0.5 m behind the body's centre). One env step of 0.1 s holds the
// controls (acceleration, steering angle; clamped to the model's limits) and runs `substeps`
// Box2D steps: before each, every car's velocity is set so that, unobstructed, its rear axle
// lands exactly on the bicycle's closed-form arc (curvature tan(delta) / wheelbase, speed
// integrated exactly, clamped to [min_speed, max_speed]). A car that ends a substep away from
// where the arc puts it (by more than 1e-4 m or 1e-4 rad) was stopped by a contact: its speed
// becomes 0, it stays where Box2D left it for the rest of the env step, and the step counts as
// a contact step. Velocities are zeroed after every env step: no momentum carries over.
//
// Determinism: the same states and controls give bit-identical states (single thread, fixed
// iteration counts; state_hash). Host only (Box2D allocates). Not thread-safe.
// Cost: about substeps Box2D steps per env step (a few microseconds for one car).
#pragma once
#include <stdint.h>

#include <memory>

#include "xd/planners/car_model.h"
#include "xd/rtcore/status.h"
#include "xd/sim/maze_layout.h"

class b2World;
class b2Body;

namespace xd::sim {

constexpr int kMaxCars = 16;

// A car's state: rear axle position (m), heading (rad, in (-pi, pi]), signed speed (m/s).
struct CarState {
  float x_m = 0.0f, y_m = 0.0f, heading_rad = 0.0f, speed_mps = 0.0f;
};

// The plan/dataset layout of a state (planners::kCarStateDim floats: x, y, cos, sin, v).
void car_plan_state(const CarState& s, float out[planners::kCarStateDim]);

// The bicycle alone, without walls: the state after dt_s under constant controls (clamped
// to the model's limits), on the closed-form arc with the speed integrated exactly. This is
// what CarWorld::step does per substep when nothing is in the way. Pure, O(1).
CarState car_kinematic_step(const planners::CarModel& model, const CarState& s, const planners::CarControl& c,
                            double dt_s);

struct CarWorldDef {
  int car_count = 1;         // 1 .. kMaxCars
  int substeps = 5;          // Box2D steps per env step, 1 .. 50
  bool car_contacts = true;  // false: cars pass through each other (walls still stop them)
  planners::CarModel model;
};

class CarWorld {
 public:
  // Car k starts at rest at the centre of free cell k, heading +x. car_count and substeps are
  // clamped into range; the model is used as given (the caller's limits).
  CarWorld(const MazeLayout& layout, const CarWorldDef& def = CarWorldDef());
  ~CarWorld();
  CarWorld(const CarWorld&) = delete;
  CarWorld& operator=(const CarWorld&) = delete;

  const MazeLayout& layout() const { return layout_; }
  const planners::CarModel& model() const { return model_; }
  int car_count() const { return car_count_; }

  // Teleports a car and resets its contact count. kOutOfRange for a bad index;
  // kInvalidArgument for a non-finite value, a speed outside the model's range, or a body
  // that would overlap a wall or (with car_contacts) another car.
  Status set_state(int car, const CarState& state);
  CarState state(int car) const;

  // One env step for all cars; controls[k] is car k's, clamped to the model's limits.
  // kInvalidArgument for a wrong count or a NaN control (nothing moves then).
  Status step(const planners::CarControl* controls, int count);
  Status step(const planners::CarControl& control) { return step(&control, 1); }

  // Whether the last step stopped the car at a wall or a car, and how many steps did since
  // set_state. 0 / false for a bad index.
  bool contact(int car) const { return car >= 0 && car < car_count_ && contact_[car]; }
  uint32_t contact_steps(int car) const { return car >= 0 && car < car_count_ ? contact_steps_[car] : 0; }

  // FNV-1a 64 over every car's pose, speed and contact count: a determinism fingerprint.
  uint64_t state_hash() const;

 private:
  const MazeLayout& layout_;
  planners::CarModel model_;
  std::unique_ptr<b2World> world_;
  b2Body* cars_[kMaxCars] = {};
  float speed_mps_[kMaxCars] = {};
  bool contact_[kMaxCars] = {};
  uint32_t contact_steps_[kMaxCars] = {};
  int car_count_ = 1;
  int substeps_ = 5;
  bool car_contacts_ = true;
};

}  // namespace xd::sim
