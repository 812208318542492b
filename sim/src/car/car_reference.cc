#include "xd/sim/car_reference.h"

#include <cmath>
#include <vector>

namespace xd::sim {

int car_optimal_steps(const MazeLayout& layout, const planners::CarModel& model, const CarPose& start,
                      double goal_x_m, double goal_y_m, float success_radius_m, uint64_t seed,
                      const CarReferenceParams& params) {
  CarExpertParams expert_params;
  expert_params.turning_radius_m = model.wheelbase_m / std::tan(static_cast<double>(model.max_steer_rad));
  expert_params.clearance_m = params.clearance_m;
  expert_params.max_iterations = params.max_iterations;
  expert_params.goal_headings = 16;
  expert_params.accel_mps2 = model.max_accel_mps2;
  expert_params.forward_speed_mps = model.max_speed_mps;
  expert_params.reverse_speed_mps = -model.min_speed_mps;
  expert_params.reverse_cost_factor = model.max_speed_mps / -model.min_speed_mps;
  expert_params.cusp_cost_m = params.cusp_cost_m;
  CarExpert expert(layout, model, expert_params);
  int best = -1;
  std::vector<float> states;
  const double r2 = static_cast<double>(success_radius_m) * success_radius_m;
  for (uint32_t k = 0; k < params.attempts; ++k) {
    CarPath path;
    const Status s = expert.plan(start, goal_x_m, goal_y_m, seed + k, &path);
    if (s == Status::kInvalidArgument) return -1;
    if (s != Status::kOk) continue;
    const uint32_t n = time_car_path(path, expert_params, &states);
    for (uint32_t i = 0; i < n; ++i) {
      const double dx = states[i * planners::kCarStateDim] - goal_x_m;
      const double dy = states[i * planners::kCarStateDim + 1] - goal_y_m;
      if (dx * dx + dy * dy <= r2) {
        if (best < 0 || static_cast<int>(i) < best) best = static_cast<int>(i);
        break;
      }
    }
  }
  return best;
}

}  // namespace xd::sim
