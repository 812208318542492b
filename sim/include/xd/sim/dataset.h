// An offline dataset of trajectories: what the generators in sim/ write and the learning
// tools read. Host-side (allocates). The learning tools must treat it as all they know of the
// world: no maze map travels with it.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <vector>

namespace xd::sim {

struct Dataset {
  std::string env;               // e.g. "pointmaze-giant-stitch"
  uint32_t observation_dim = 2;  // point maze: (x, y) in metres
  uint32_t action_dim = 2;       // point maze: clip(a, -1, 1), 0.2 m per unit per step
  std::vector<float> observations;     // rows() x observation_dim, row-major
  std::vector<float> actions;          // rows() x action_dim; row r is the action taken at row r
  std::vector<uint32_t> episode_ends;  // exclusive end row of each episode, strictly ascending

  size_t rows() const { return observation_dim == 0 ? 0 : observations.size() / observation_dim; }
  size_t episodes() const { return episode_ends.size(); }
  uint32_t episode_begin(size_t e) const { return e == 0 ? 0 : episode_ends[e - 1]; }
  uint32_t episode_end(size_t e) const { return episode_ends[e]; }
  const float* observation(size_t row) const { return observations.data() + row * observation_dim; }
};

}  // namespace xd::sim
