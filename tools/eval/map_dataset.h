// Offline datasets on a user's map for the point, the first stage of a pack for that map. The
// OGBench recipes of sim/dataset_gen.h, with the map-aware expert in place of the maze oracle
// (which reads the mazes' 4 m cells):
//
//   stitch:  start at a random free place, goal a random free place whose optimum from the start
//            is stitch_min_steps .. stitch_max_steps (default 40 .. 120 env steps, about the 16 m
//            of OGBench's "4 cells away"); the expert descends the optimum's field (optimal_steps.h)
//            with N(0, noise^2) added per axis, then clipped; "reach it and stay there".
//   explore: a random unit direction, resampled every explore_hold_steps steps, plus N(0, 1.0^2)
//            (the maze explore recipe, which needs no map).
// Free places have the point's 0.7 m clearance plus 0.1 m. Row r is the observation before step
// r and the action taken at it, as for the mazes. All randomness comes from one Pcg32 seeded with
// `seed`: the same map, recipe and seed give a bit-identical dataset.
// Host only (allocates). Cost: rows x 5 Box2D steps, plus two optimum searches per stitch episode.
#pragma once
#include <cstdint>
#include <string>

#include "optimal_steps.h"
#include "xd/rtcore/status.h"
#include "xd/sim/dataset.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/wall_map.h"

namespace xd::eval {

struct MapDatasetRecipe {
  sim::DatasetKind kind = sim::DatasetKind::kStitch;  // stitch or explore (navigate: not on maps)
  uint32_t episodes = 5000;
  uint32_t rows_per_episode = 201;
  float action_noise = 0.5f;
  int stitch_min_steps = 40;
  int stitch_max_steps = 120;
  int explore_hold_steps = 10;
};

// OGBench's sizes and noise for the kind (explore: 2000 x 501, noise 1.0).
MapDatasetRecipe map_recipe(sim::DatasetKind kind);

// Fills *out; out->env becomes "pointmap-<map_name>-<kind>". kInvalidArgument for a bad recipe
// (navigate, zero sizes, a negative or non-finite noise, bad step bounds), kOutOfRange over 2^31
// rows, kNotFound (with *error) when the map has no room for starts and goals in the step range.
Status generate_map_dataset(const sim::WallMap& walls, const OptimalSteps& optimum,
                            const std::string& map_name, const MapDatasetRecipe& recipe, uint64_t seed,
                            sim::Dataset* out, std::string* error, sim::ProgressFn progress = nullptr,
                            void* progress_user = nullptr);

}  // namespace xd::eval
