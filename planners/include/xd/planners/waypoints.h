// Waypoints: step 3 of XDiffuser. Turns a route (states with cumulative TDR cost t_r) into
// timed waypoints W = {(w_m, t_m)}: the route polyline is sampled every interval_tdr units of
// nominal time (paper: delta t = 12), and the times are then dilated into env steps.
//
// Dilation (paper §4.2): by default the waypoints are spread over the horizon of a fixed number
// of segments K (CompDiffuser's per-maze counts, facts §B.4), so that the plan has the chunk count
// the denoiser was tuned for, and the plan is executed at that dilated pace (the paper's setting).
// In adaptive mode the plan's timing follows the learned temporal distance instead: the route
// should take steps_per_tdr_unit * t_R env steps, K is the fewest segments that cover that, the
// waypoints are spread over those K segments (the pace the denoiser was trained on), and the
// plan is then executed faster by execution_scale = wanted / horizon(K) <= 1, so the vehicle
// arrives when the TDR says it can.
//
// Cost: O(route length + waypoints). Writes into caller storage; never allocates.
#pragma once
#include <stdint.h>

#include "xd/rtcore/bounded_vector.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

constexpr uint32_t kMaxWaypointStateDim = 8;

struct Waypoint {
  float state[kMaxWaypointStateDim];  // first state_dim entries used
  float time_tdr;                     // nominal time along the route (cumulative TDR cost)
  float time_env_steps;               // after dilation: when the plan should pass w_m
};

enum class HorizonMode : uint8_t { kFixedSegments, kAdaptive };

struct WaypointParams {
  float interval_tdr = 12.0f;          // delta t, > 0
  HorizonMode mode = HorizonMode::kFixedSegments;
  uint32_t segments = 8;               // K for kFixedSegments, >= 1
  uint32_t max_segments = 16;          // cap for kAdaptive
  float steps_per_tdr_unit = 1.0f;     // kAdaptive: env steps per unit of TDR cost, > 0
  // Segment geometry in env steps (see denoiser_layout.h): horizon(K) = (K-1) * stride + last.
  uint32_t segment_stride_env_steps = 104;
  uint32_t segment_last_env_step = 156;
};

struct WaypointPlan {
  uint32_t segments = 0;          // K
  float horizon_env_steps = 0;    // plan time of the final waypoint (the goal)
  float dilation = 0;             // plan env steps per TDR unit of the waypoint times
  float execution_scale = 1.0f;   // executed env steps per plan env step, in (0, 1]
};

// Env steps covered by K segments: the time of the last knot of the last segment.
inline float horizon_env_steps(const WaypointParams& p, uint32_t segments) {
  return static_cast<float>((segments - 1) * p.segment_stride_env_steps + p.segment_last_env_step);
}

// route_states: route.size() x state_dim, cumulative_cost: route.size() (non-decreasing).
// The first waypoint is the route's first state at time 0, the last is its final state.
// Errors: kInvalidArgument (empty route, bad params, non-monotonic costs, state_dim too big),
// kCapacityExceeded (more waypoints than out's capacity; out is left empty).
Status make_waypoints(Span<const float> route_states, Span<const float> cumulative_cost, uint32_t state_dim,
                      const WaypointParams& params, BoundedVector<Waypoint>* out, WaypointPlan* plan);

}  // namespace xd::planners
