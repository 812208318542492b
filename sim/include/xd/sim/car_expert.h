// The car's map-aware expert (host side only: it reads the maze): Reeds-Shepp paths through
// the maze with the footprint checked against the walls, timed into the states a plan has.
//
//   plan   OMPL's RRT-Connect in ReedsSheppStateSpace (turning radius turning_radius_m, above
//          the car's 2.0 m so that a tracker keeps steering in hand), every state's body grown
//          by clearance_m and checked against the walls every check_step_m along a motion;
//          a motion's cost is its Reeds-Shepp length with reversing and cusps priced in
//          (below); the goal is the goal position with any of goal_headings evenly spaced headings
//          (those whose body fits). The path is then shortened by OMPL's simplifier. The
//          budget is an iteration count, never a time: the same seed gives the same path.
//   time   each run of one gear (a segment between cusps) gets a trapezoidal speed profile
//          from rest to rest (accel_mps2, forward_speed_mps or reverse_speed_mps); one state
//          (x, y, cos psi, sin psi, v) per 0.1 s env step, the last one at the end at rest.
//
// Randomness: the sampler and OMPL's planner and simplifier are seeded from the call's seed
// (OMPL's own per-process RNG seeding is not relied on). Not thread-safe (one per thread).
// Cost: milliseconds to tens of milliseconds per plan in the mazes (docs/car.md).
#pragma once
#include <stdint.h>

#include <memory>
#include <vector>

#include "xd/planners/car_model.h"
#include "xd/rtcore/status.h"
#include "xd/sim/car_footprint.h"
#include "xd/sim/maze_layout.h"

namespace xd::sim {

struct CarExpertParams {
  double turning_radius_m = 2.4;
  double clearance_m = 0.15;
  double check_step_m = 0.05;
  uint32_t max_iterations = 20000;  // RRT-Connect iterations per plan
  uint32_t goal_headings = 8;
  bool simplify = true;
  // The planner's cost: metres forward, reverse_cost_factor per metre in reverse, cusp_cost_m
  // per gear change (the time a reversal costs: forward 1.5 m/s against reverse 0.8 m/s).
  double reverse_cost_factor = 2.0;
  double cusp_cost_m = 2.0;
  double accel_mps2 = 1.0;
  double forward_speed_mps = 1.5;
  double reverse_speed_mps = 0.8;
};

// One Reeds-Shepp primitive: an arc (curvature +-1/turning radius) or a straight line, driven
// length_m (negative: in reverse) from `start`.
struct CarPathPiece {
  CarPose start;
  double curvature_per_m = 0.0;
  double length_m = 0.0;
};

struct CarPath {
  std::vector<CarPathPiece> pieces;
  double length_m = 0.0;  // sum of |length_m|
  uint32_t cusps = 0;     // gear changes
  double reverse_m = 0.0;
};

// The pose after driving distance_m (signed) on an arc of curvature_per_m from `from` (exact).
CarPose advance_on_arc(const CarPose& from, double curvature_per_m, double distance_m);

class CarExpert {
 public:
  CarExpert(const MazeLayout& layout, const planners::CarModel& model,
            const CarExpertParams& params = CarExpertParams());
  ~CarExpert();
  CarExpert(const CarExpert&) = delete;
  CarExpert& operator=(const CarExpert&) = delete;

  // A path from `start` to `goal` (any heading). kInvalidArgument when the start's body (with
  // the clearance) is not free or no goal heading fits; kIterationLimit when no path was found within
  // max_iterations. O(max_iterations) collision checks at most.
  Status plan(const CarPose& start, double goal_x_m, double goal_y_m, uint64_t seed, CarPath* out);

  // Whether the body at `pose`, grown by the clearance, is free of walls.
  bool valid(const CarPose& pose) const;

  const CarExpertParams& params() const { return params_; }
  const planners::CarModel& model() const { return model_; }

 private:
  struct Ompl;
  const MazeLayout& layout_;
  planners::CarModel model_;
  CarExpertParams params_;
  std::unique_ptr<Ompl> ompl_;
};

// The timed states of a path (planners::kCarStateDim floats each, appended to *states after
// clearing it): state k at k x 0.1 s. Returns the number of states (>= 1).
uint32_t time_car_path(const CarPath& path, const CarExpertParams& params, std::vector<float>* states);

}  // namespace xd::sim
