// The car's body (planners::CarModel: a length x width rectangle, rear axle rear_overhang_m
// ahead of the rear bumper) against the maze's walls and against other cars: the geometric
// checks behind CarWorld::set_state and the expert's collision checking.
//
// A pose is the rear axle's position (metres) and the heading (radians). margin_m grows the
// rectangle on every side (a clearance: the grown rectangle is tested). Exact separating-axis
// tests, no allocation, O(wall cells under the body's bounding box) per call. Host side.
#pragma once
#include "xd/planners/car_model.h"
#include "xd/sim/maze_layout.h"
#include "xd/sim/vec2.h"

namespace xd::sim {

struct CarPose {
  double x_m = 0.0, y_m = 0.0, heading_rad = 0.0;
};

// Corners counter-clockwise from the rear right.
void car_corners(const planners::CarModel& model, const CarPose& pose, double margin_m, double out_xy[4][2]);

// Whether the body grown by margin_m overlaps a wall cell; cells outside the grid are walls.
bool car_hits_walls(const MazeLayout& layout, const planners::CarModel& model, const CarPose& pose,
                    double margin_m);

// Whether two bodies (each grown by margin_m) overlap.
bool cars_overlap(const planners::CarModel& model, const CarPose& a, const CarPose& b, double margin_m);

}  // namespace xd::sim
