// Offline dataset generators that follow OGBench's recipes
// (data_gen_scripts/generate_locomaze.py), run in the Box2D maze with the scripted oracle:
//
//   stitch:   start in a random free cell, goal a random cell exactly 4 BFS steps away
//             (the start cell when none is); "reach it and stay there". 5000 x 201 rows.
//   navigate: start in a random free cell, goal a random vertex cell; a new vertex-cell goal
//             every time the current one is reached. 1000 x 1001 (medium, large) or
//             500 x 2001 (giant) rows.
//   explore:  a random unit direction, resampled every 10 steps, no goal. OGBench has this
//             for AntMaze only; here 2000 x 501 rows for every point maze (see
//             docs/maze-world.md for why).
// Noise: N(0, 0.5^2) added to the oracle direction (1.0 for explore), then clipped.
// Start and goal positions get OGBench's uniform +-1 m noise about the cell centre.
// Row r of an episode is the observation before step r and the action taken at it; an
// episode of R rows takes R steps and does not store the state after the last one.
//
// All randomness comes from one Pcg32 seeded with `seed`: the same seed and recipe give a
// bit-identical dataset. Host-only (allocates the dataset). Cost: about rows x 5 Box2D steps.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/status.h"
#include "xd/sim/dataset.h"
#include "xd/sim/maze_layout.h"

namespace xd::sim {

enum class DatasetKind : uint8_t { kStitch = 0, kNavigate = 1, kExplore = 2 };

bool parse_dataset_kind(const char* name, DatasetKind* out);
const char* dataset_kind_name(DatasetKind kind);

struct DatasetRecipe {
  DatasetKind kind = DatasetKind::kStitch;
  uint32_t episodes = 5000;
  uint32_t rows_per_episode = 201;
  float action_noise = 0.5f;
  int stitch_goal_cells = 4;  // stitch: BFS distance of the goal
  int explore_hold_steps = 10;  // explore: steps between direction changes
};

// OGBench's sizes and noise for this maze and kind (explore: this project's choice).
DatasetRecipe ogbench_recipe(MazeKind maze, DatasetKind kind);

// Called after each episode with (episodes done, episodes total, user). May be null.
using ProgressFn = void (*)(uint32_t done, uint32_t total, void* user);

// Fills *out (replacing its contents); out->env becomes "pointmaze-<maze>-<kind>".
// kInvalidArgument for zero episodes or rows, or a noise that is negative or not finite;
// kOutOfRange when the dataset would exceed 2^31 rows.
Status generate_dataset(MazeKind maze, const DatasetRecipe& recipe, uint64_t seed, Dataset* out,
                        ProgressFn progress = nullptr, void* progress_user = nullptr);

}  // namespace xd::sim
