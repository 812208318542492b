// Offline datasets of the car (what a fleet of car-like vehicles would have logged), made in
// the car world with the map-aware expert (car_expert.h) and the onboard tracker
// (planners::PlanFollower::car_command):
//
//   stitch   start anywhere free (OGBench's +-1 m about a random free cell's centre) with a
//            uniform random heading, at rest; goal a noisy point of a cell exactly
//            stitch_goal_cells BFS steps away. The expert's path is tracked with Gaussian
//            noise on both controls; once within 1 m the car brakes and stays (noise still
//            on). A drift the follower would replan on is replanned by the expert (at most 3
//            times). 5000 x 201 rows.
//   explore  random driving: every explore_hold_steps steps a random target speed (forward
//            3 times in 4) and steering angle, kept only if the bicycle can hold it for the
//            hold and then brake to rest with its body 0.1 m off every wall (up to 20 draws,
//            else it brakes), tracked with the same noise. 2000 x 501 rows.
// A rollout with any wall contact is discarded and drawn again (counted in the statistics).
//
// Rows: observation (x, y, cos psi, sin psi, v) before the step (planners::kCarStateDim), action
// (acceleration m/s^2, steering angle rad) as applied (noisy, clamped to the model). The
// dataset stores cos/sin rather than psi: no wrap-around at +-pi for the learner's
// per-dimension normaliser and for interpolation between knots.
// env "carmaze-<maze>-<kind>". All randomness from one Pcg32 seeded with `seed`: the same
// seed and recipe give a bit-identical dataset. Host only (allocates).
#pragma once
#include <stdint.h>

#include "xd/rtcore/status.h"
#include "xd/sim/car_expert.h"
#include "xd/sim/dataset.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/maze_layout.h"

namespace xd::sim {

struct CarDatasetRecipe {
  DatasetKind kind = DatasetKind::kStitch;  // stitch or explore
  uint32_t episodes = 5000;
  uint32_t rows_per_episode = 201;
  float accel_noise_mps2 = 0.3f;  // sigma of the noise on each control
  float steer_noise_rad = 0.05f;
  int stitch_goal_cells = 4;
  int explore_hold_steps = 10;
  uint32_t max_attempts = 100;  // rollouts drawn per kept episode before giving up (kIterationLimit)
  CarExpertParams expert;
};

// The sizes above for this kind (kind navigate: explore's sizes; generate refuses it).
CarDatasetRecipe car_recipe(DatasetKind kind);

struct CarDatasetStats {
  uint32_t episodes = 0;
  uint32_t discarded_contact = 0;  // rollouts thrown away for a wall contact
  uint32_t failed_plans = 0;       // draws the expert found no path for (drawn again)
  uint32_t replans = 0;
  uint32_t reached = 0;  // stitch episodes that came within 1 m of their goal
  uint64_t rows = 0;
  uint64_t reversing_rows = 0;  // v < -0.05 m/s
  double speed_sum_mps = 0.0;   // sum of |v| over rows
};

// Fills *out (replacing it) and *stats (nullable). kInvalidArgument for navigate, zero
// episodes or rows, negative or non-finite noise; kOutOfRange past 2^31 rows;
// kIterationLimit when max_attempts rollouts in a row were discarded.
Status generate_car_dataset(MazeKind maze, const CarDatasetRecipe& recipe, uint64_t seed, Dataset* out,
                            CarDatasetStats* stats, ProgressFn progress = nullptr,
                            void* progress_user = nullptr);

}  // namespace xd::sim
