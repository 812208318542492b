#include "xd/planners/waypoints.h"

namespace xd::planners {

Status make_waypoints(Span<const float> route_states, Span<const float> cumulative_cost, uint32_t state_dim,
                      const WaypointParams& params, BoundedVector<Waypoint>* out, WaypointPlan* plan) {
  if (out == nullptr || plan == nullptr) return Status::kInvalidArgument;
  out->clear();
  const size_t n = cumulative_cost.size();
  if (n == 0 || state_dim == 0 || state_dim > kMaxWaypointStateDim || route_states.size() != n * state_dim) {
    return Status::kInvalidArgument;
  }
  if (!(params.interval_tdr > 0.0f) || params.segments == 0 || params.max_segments == 0 ||
      !(params.steps_per_tdr_unit > 0.0f) || !(params.segment_steps_per_tdr_unit >= 0.0f) ||
      params.segment_last_env_step == 0) {
    return Status::kInvalidArgument;
  }
  for (size_t i = 1; i < n; ++i) {
    if (!(cumulative_cost[i] >= cumulative_cost[i - 1])) return Status::kInvalidArgument;
  }
  if (!(cumulative_cost[0] == 0.0f)) return Status::kInvalidArgument;
  const float total = cumulative_cost[n - 1];

  // Dilation into env steps.
  uint32_t segments = params.segments;
  float execution_scale = 1.0f;
  if (params.mode == HorizonMode::kAdaptive) {
    const float wanted = params.steps_per_tdr_unit * total;
    const float plan_pace =
        params.segment_steps_per_tdr_unit > 0.0f ? params.segment_steps_per_tdr_unit : params.steps_per_tdr_unit;
    segments = 1;
    while (segments < params.max_segments && horizon_env_steps(params, segments) < plan_pace * total) ++segments;
    const float horizon = horizon_env_steps(params, segments);
    // At least one env step per plan, and never slower than the K segments' own pace.
    if (wanted < horizon) execution_scale = wanted >= 1.0f ? wanted / horizon : 1.0f / horizon;
  }
  const float dilation = total > 0.0f ? horizon_env_steps(params, segments) / total : 0.0f;

  // Sample the polyline at t = 0, dt, 2 dt, ... and always end at the route's end. The count is
  // checked as a float first: a route of huge costs (a corrupt pack's) must not overflow the cast.
  const float intervals = total / params.interval_tdr;
  if (!(intervals < static_cast<float>(out->capacity()))) return Status::kCapacityExceeded;
  const uint32_t count = static_cast<uint32_t>(intervals) + 1;
  const bool end_on_grid = static_cast<float>(count - 1) * params.interval_tdr >= total;
  const uint32_t total_count = end_on_grid ? count : count + 1;
  if (total_count > out->capacity()) return Status::kCapacityExceeded;
  size_t segment = 0;  // route edge [segment, segment + 1] holds the current time
  for (uint32_t m = 0; m < total_count; ++m) {
    const float t = m + 1 == total_count ? total : static_cast<float>(m) * params.interval_tdr;
    while (segment + 1 < n - 1 && cumulative_cost[segment + 1] < t) ++segment;
    Waypoint w{};
    if (n == 1) {
      for (uint32_t d = 0; d < state_dim; ++d) w.state[d] = route_states[d];
    } else {
      const float t0 = cumulative_cost[segment], t1 = cumulative_cost[segment + 1];
      const float a = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0f;
      const float alpha = a < 0.0f ? 0.0f : a > 1.0f ? 1.0f : a;
      for (uint32_t d = 0; d < state_dim; ++d) {
        const float s0 = route_states[segment * state_dim + d];
        const float s1 = route_states[(segment + 1) * state_dim + d];
        w.state[d] = s0 + alpha * (s1 - s0);
      }
    }
    w.time_tdr = t;
    w.time_env_steps = t * dilation;
    (void)out->push_back(w);
  }
  plan->segments = segments;
  plan->dilation = dilation;
  plan->horizon_env_steps = total * dilation;
  plan->execution_scale = execution_scale;
  return Status::kOk;
}

}  // namespace xd::planners
