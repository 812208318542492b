// The velocity part of a drone's setpoint, from a position reference: one rule for `xdtool
// survey` (tools/inspect) and xdiffuserd's drone mode (targets/linux/drone_core.h), so that the
// daemon flies the setpoints the survey measured.
//
// A reference sampled once per env step has a step velocity v(k) = (r(k + 1) - r(k)) / dt over
// step k. Handing the tracker v(k) itself turns the velocity in one step wherever the reference
// bends (a denoised window is linear between its knots: up to ~8 m/s^2 at a knot), more than
// the drone can follow. The setpoint is instead the mean of the step velocities over a window of
// window_env_steps steps centred on step k, the two end steps at half weight (a trapezoidal
// mean), so that a bend becomes a ramp over the window:
//
//   h = window_env_steps / 2;  v_set(k) = (v(k-h)/2 + v(k-h+1) + ... + v(k+h-1) + v(k+h)/2) / 2h
//
// h = 0 (window 0 or 1) is v(k). What v(k) is before the reference's first step and after its
// last (the ends of a plan window, of the tour) is the caller's: both callers repeat the end
// steps' velocities (a reference neither stops nor jumps at its ends).
//
// Cost: 2h + 1 calls of step_velocity, no heap, no state. kMaxVelocityWindowEnvSteps bounds it.
#pragma once
#include <stdint.h>

namespace xd::planners {

constexpr uint32_t kMaxVelocityWindowEnvSteps = 64;

// step_velocity(Index k, float out[3]) writes v(k); Index is the caller's step index (an
// integer step, or a float mission time for a reference read between steps). Writes v_set(k)
// to out[0..3). window_env_steps above kMaxVelocityWindowEnvSteps counts as that maximum.
template <typename Index, typename StepVelocity>
void averaged_step_velocity(const StepVelocity& step_velocity, Index k, uint32_t window_env_steps,
                            float out[3]) {
  const uint32_t window =
      window_env_steps < kMaxVelocityWindowEnvSteps ? window_env_steps : kMaxVelocityWindowEnvSteps;
  const int32_t h = static_cast<int32_t>(window / 2);
  if (h == 0) {
    step_velocity(k, out);
    return;
  }
  float first[3], last[3], sum[3];
  step_velocity(k - static_cast<Index>(h), first);
  step_velocity(k + static_cast<Index>(h), last);
  for (int d = 0; d < 3; ++d) sum[d] = 0.5f * (first[d] + last[d]);
  for (int32_t i = -h + 1; i < h; ++i) {
    float v[3];
    step_velocity(k + static_cast<Index>(i), v);
    for (int d = 0; d < 3; ++d) sum[d] = sum[d] + v[d];
  }
  const float scale = 1.0f / static_cast<float>(2 * h);
  for (int d = 0; d < 3; ++d) out[d] = scale * sum[d];
}

}  // namespace xd::planners
