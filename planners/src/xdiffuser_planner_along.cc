// Planner::plan_along: the guided denoiser on externally given timed waypoints. Kept apart
// from xdiffuser_planner.cc so the single-agent plan call stays as it is.

#include "numeric.h"
#include "xd/planners/xdiffuser_planner.h"

namespace xd::planners {

Status Planner::plan_along(const PlanRequest& request, Span<const Waypoint> waypoints, const Budget& budget,
                           Plan* out) {
  if (out == nullptr) return Status::kInvalidArgument;
  *out = Plan{};
  if (!configured_) return Status::kNotConfigured;
  const PackMeta& m = pack_.meta();
  const uint32_t ddim_steps = request.ddim_steps == 0 ? m.default_ddim_steps : request.ddim_steps;
  if (waypoints.empty() || request.segments > config_.max_segments || request.candidates == 0 ||
      request.candidates > config_.max_candidates || ddim_steps == 0 || ddim_steps > m.diffusion_steps_t ||
      !(request.guidance_scale == kPackGuidance ||
        (request.guidance_scale >= 0.0f && request.guidance_scale <= 1.0f)) ||
      !(request.guidance_radius_env_steps >= 0.0f && request.guidance_radius_env_steps <= 1024.0f)) {
    return Status::kInvalidArgument;
  }
  if (waypoints.size() > waypoint_norm_storage_.size()) return Status::kCapacityExceeded;
  for (size_t i = 0; i < waypoints.size(); ++i) {
    const float t = waypoints[i].time_env_steps;
    if (!detail::is_finite(t) || t < 0.0f || (i > 0 && t < waypoints[i - 1].time_env_steps)) {
      return Status::kInvalidArgument;
    }
  }
  WaypointParams geometry;
  geometry.segment_stride_env_steps = m.segment_env_steps - m.overlap_env_steps;
  geometry.segment_last_env_step = (m.segment_knots - 1) * m.knot_stride_env_steps;
  uint32_t segments = request.segments;
  if (segments == 0) {
    segments = 1;
    while (segments < config_.max_segments &&
           horizon_env_steps(geometry, segments) < waypoints[waypoints.size() - 1].time_env_steps) {
      ++segments;
    }
  }
  route_size_ = 0;  // the waypoints are not this planner's route: no route feedback against them
  out->state_dim = m.state_dim;
  PlanStats& stats = out->stats;
  const uint64_t t_begin = now_us();
  out->outcome = check_state(request.start, true);
  if (out->outcome == PlanOutcome::kExact) out->outcome = check_state(request.goal, false);
  stats.validate_us = now_us() - t_begin;
  if (out->outcome != PlanOutcome::kExact) {
    stats.total_us = stats.validate_us;
    return Status::kOk;
  }
  const uint32_t count = static_cast<uint32_t>(waypoints.size());
  for (uint32_t i = 0; i < count; ++i) {
    waypoint_norm_storage_[i] = waypoints[i];
    pack_.normalize(waypoints[i].state, waypoint_norm_storage_[i].state);
  }
  float start_norm[kMaxStateDim], goal_norm[kMaxStateDim];
  pack_.normalize(request.start, start_norm);
  pack_.normalize(request.goal, goal_norm);
  SamplerParams sampler;
  sampler.segments = segments;
  sampler.ddim_steps = ddim_steps;
  sampler.cfg_weight = m.cfg_weight;
  sampler.guidance_scale = effective_guidance_scale(request, pack_.sampler());
  sampler.guidance_radius_env_steps = effective_guidance_radius_env_steps(request, m);
  sampler.candidates = request.candidates;
  sampler.seed = request.seed;
  sampler.prev_chunk_updated = request.prev_chunk_updated;
  Budget denoise_budget = budget;  // iteration caps count search expansions, not DDIM steps
  denoise_budget.max_iterations = UINT32_MAX;
  SampleStats sampled;
  const uint64_t t_denoise = now_us();
  XD_RETURN_IF_ERROR(sampler_.sample(start_norm, goal_norm, Span<const Waypoint>(waypoint_norm_storage_.data(), count),
                                     sampler, request.precision, denoise_budget, knots_, &sampled));
  if (sampled.ddim_steps_done < ddim_steps) out->outcome = PlanOutcome::kApproximate;
  XD_RETURN_IF_ERROR(write_trajectory(knots_, CompositionalSampler::plan_knots(m, segments), 1.0f, out));
  stats.denoise_us = now_us() - t_denoise;
  stats.segments = segments;
  stats.waypoints = count;
  stats.network_calls = sampled.network_calls;
  stats.ddim_steps_done = sampled.ddim_steps_done;
  stats.overlap_mse = sampled.overlap_mse;
  out->waypoints = waypoints;
  out->states = Span<const float>(trajectory_.data(), size_t{out->steps} * m.state_dim);
  out->times_s = Span<const float>(times_.data(), out->steps);
  stats.total_us = now_us() - t_begin;
  return Status::kOk;
}

}  // namespace xd::planners
