// ReservationTable: where the already planned agents are over quantised time, for prioritized
// multi-agent planning (facts §G). Vertices of the pack graph are continuous points, so the
// table reserves positions, not vertex ids: every reserved agent has one sample per time
// quantum t = 0 .. horizon, holding its (x, y) and the space-time edge it traverses during
// [t, t + 1] (from == to while it waits or parks). Samples past an agent's arrival repeat its
// goal: it parks there until the horizon.
//
// Conflicts are continuous in time: within one quantum both agents move on straight lines, so
// the closest approach of a candidate move to a reserved agent is computed exactly (a clamped
// quadratic), not only at the quantum boundaries. A pair is in conflict when that approach is
// < delta_m. Swap conflicts (the reserved agent traverses the same edge the other way during
// an overlapping interval) are checked explicitly as well, by edge ids.
//
// The goal test of the search needs "nobody comes near my goal after I park": last_time_near()
// answers it for one point in O(agents x horizon); the planner calls it once per agent.
//
// Memory: configure() takes max_agents x (max_horizon + 1) samples from the arena. Nothing
// allocates afterwards. Cost: segment_free() O(reserved agents), swap_conflict() O(reserved
// agents x interval). Positions are the first two state dimensions (x, y in metres).
#pragma once
#include <stdint.h>

#include "xd/rtcore/arena.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

// One agent during the quantum [t, t + 1]: at (x, y) at time t, moving along from -> to.
struct ReservedSample {
  float x = 0.0f, y = 0.0f;
  uint32_t from = 0, to = 0;  // space-time vertex ids; equal while waiting or parked
};

class ReservationTable {
 public:
  static size_t arena_bytes(uint32_t max_agents, uint32_t max_horizon_quanta);

  // max_agents >= 1, max_horizon_quanta >= 1. Errors: kInvalidArgument, kArenaFull, kArenaSealed.
  Status configure(Arena& arena, uint32_t max_agents, uint32_t max_horizon_quanta);

  // Forgets every reservation and sets the horizon (1 .. max) and delta (> 0, finite) for the
  // next plan. Errors: kInvalidArgument (the table is then empty with the old settings).
  Status reset(uint32_t horizon_quanta, float delta_m);

  // Reserves one agent's path: samples[t] for t = 0 .. size - 1 (size <= horizon + 1); the last
  // sample is its goal, held (parked) until the horizon. Errors: kInvalidArgument (empty,
  // longer than the horizon, non-finite), kCapacityExceeded (max_agents already reserved).
  Status reserve(Span<const ReservedSample> samples);

  // True when moving on a straight line from a (at time t) to b (at t + 1) keeps at least
  // delta from every reserved agent over the whole quantum. t + 1 must be <= horizon (false
  // otherwise).
  bool segment_free(float ax, float ay, float bx, float by, uint32_t t) const;

  // True when a reserved agent traverses to -> from (the reverse edge) during a quantum that
  // overlaps [t_begin, t_end). Waits (from == to) never swap.
  bool swap_conflict(uint32_t from, uint32_t to, uint32_t t_begin, uint32_t t_end) const;

  // The last quantum t such that some reserved agent comes closer than delta to (x, y) during
  // [t - 1, t]; -1 if none.
  // An agent parked near the point gives the horizon.
  int32_t last_time_near(float x, float y) const;

  uint32_t agents() const { return agents_; }
  uint32_t horizon() const { return horizon_; }
  float delta_m() const { return delta_m_; }
  // Agent a's sample at quantum t (a < agents(), t <= horizon()).
  const ReservedSample& sample(uint32_t a, uint32_t t) const { return samples_[size_t{a} * stride_ + t]; }

 private:
  Span<ReservedSample> samples_;  // max_agents x stride_
  uint32_t max_agents_ = 0, stride_ = 0;
  uint32_t agents_ = 0, horizon_ = 0;
  float delta_m_ = 0.0f, delta_sq_ = 0.0f;
};

// Squared closest approach over s in [0, 1] of two points moving linearly, a0 -> a1 and
// b0 -> b1 in the same time. Exact up to float rounding; used by the table and by checkers.
float closest_approach_sq(float a0x, float a0y, float a1x, float a1y, float b0x, float b0y, float b1x, float b1y);

}  // namespace xd::planners
