#include "xd/planners/plan_follower.h"

#include <string.h>

#include "numeric.h"

namespace xd::planners {
namespace {

constexpr float kSecondsPerPlanState = 0.1f;  // one plan state per OGBench env step

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

}  // namespace

const char* follow_decision_name(FollowDecision decision) {
  switch (decision) {
    case FollowDecision::kNoPlan: return "no_plan";
    case FollowDecision::kFollow: return "follow";
    case FollowDecision::kReached: return "reached";
    case FollowDecision::kReplanDrift: return "drift";
    case FollowDecision::kReplanStuck: return "stuck";
    case FollowDecision::kReplanExhausted: return "exhausted";
    case FollowDecision::kGiveUp: return "give_up";
  }
  return "unknown";
}

void PlanFollower::begin_mission(const float* goal, uint32_t dim) {
  dim_ = dim > kMaxStateDim ? kMaxStateDim : dim;
  memcpy(goal_, goal, sizeof(float) * dim_);
  plan_ = Plan();
  replans_ = 0;
  resyncs_ = 0;
  have_pace_ = false;
  pace_steps_per_tdr_ = 0.0f;
  drift_m_ = 0.0f;
  new_mission_ = true;
  stuck_ = false;
}

void PlanFollower::follow(const Plan& plan, uint64_t t0_us) {
  plan_ = plan;
  t0_us_ = t0_us;
  last_resync_index_ = 0;
  car_segment_ = 0;
  new_mission_ = false;
  stuck_ = false;
  // The pace comes from the first whole plan: an approximate or cut-short one covers part of
  // the route with the full horizon, and its pace would make every replan crawl.
  if (!have_pace_ && plan.outcome == PlanOutcome::kExact && !plan.cut_short) {
    have_pace_ = true;
    pace_steps_per_tdr_ = plan.stats.route_cost_tdr > 0.0f && plan.steps > 1
                              ? static_cast<float>(plan.steps - 1) / plan.stats.route_cost_tdr
                              : 0.0f;
  }
}

uint64_t PlanFollower::steps_elapsed(uint64_t now_us) const {
  return now_us > t0_us_ ? (now_us - t0_us_) / params_.env_step_us : 0;
}

uint32_t PlanFollower::due_index(uint64_t now_us) const {
  if (plan_.steps == 0) return 0;
  const uint64_t i = steps_elapsed(now_us) + 1;
  return static_cast<uint32_t>(i < plan_.steps ? i : plan_.steps - 1);
}

uint8_t PlanFollower::progress_pct(uint64_t now_us) const {
  if (plan_.steps < 2) return 0;
  return static_cast<uint8_t>(100u * due_index(now_us) / (plan_.steps - 1));
}

float PlanFollower::distance_to_goal(const float* state) const {
  return detail::euclidean_distance(state, goal_, distance_dim(dim_));
}

FollowDecision PlanFollower::check(const float* state, uint64_t now_us) {
  if (plan_.steps == 0) return FollowDecision::kNoPlan;
  if (distance_to_goal(state) <= params_.goal_tolerance_m) return FollowDecision::kReached;
  const uint64_t k = steps_elapsed(now_us);
  const uint32_t last = plan_.steps - 1;
  const uint32_t expected = static_cast<uint32_t>(k < last ? k : last);
  const uint32_t dim = distance_dim(plan_.state_dim < dim_ ? plan_.state_dim : dim_);
  drift_m_ = detail::euclidean_distance(state, plan_.state(expected), dim);
  if (drift_m_ > params_.replan_distance_m && try_resync(state, expected, dim, now_us)) {
    // Re-timed: the state now due is within resync_distance_m, and the plan is not over.
    drift_m_ = detail::euclidean_distance(state, plan_.state(last_resync_index_), dim);
    return FollowDecision::kFollow;
  }
  FollowDecision decision = FollowDecision::kFollow;
  if (drift_m_ > params_.replan_distance_m) {
    const bool near_first =
        params_.stuck_distance_m > 0.0f &&
        detail::euclidean_distance(state, plan_.state(0), dim) <= params_.stuck_distance_m;
    decision = near_first ? FollowDecision::kReplanStuck : FollowDecision::kReplanDrift;
  } else if (k > uint64_t{last} + params_.exhausted_steps) {
    decision = FollowDecision::kReplanExhausted;
  }
  if (decision != FollowDecision::kFollow && replans_ >= params_.max_replans) return FollowDecision::kGiveUp;
  stuck_ = decision == FollowDecision::kReplanStuck;
  return decision;
}

bool PlanFollower::try_resync(const float* state, uint32_t expected, uint32_t dim, uint64_t now_us) {
  if (!(params_.resync_distance_m > 0.0f)) return false;
  // The latest such state: a vehicle stuck at one spot gets one re-time there, then a replan.
  uint32_t best = 0;
  for (uint32_t j = expected; j > last_resync_index_ + 1 && best == 0; --j) {
    if (detail::euclidean_distance(state, plan_.state(j - 1), dim) <= params_.resync_distance_m) best = j - 1;
  }
  if (best == 0) return false;
  // State `best` due now: k = best whole steps of plan time (due_index() is then best + 1).
  t0_us_ = now_us - uint64_t{best} * params_.env_step_us;
  last_resync_index_ = best;
  ++resyncs_;
  return true;
}

FollowSetpoint PlanFollower::setpoint(uint64_t now_us) const {
  FollowSetpoint sp;
  if (plan_.steps == 0) return sp;
  const uint32_t i = due_index(now_us);
  const uint32_t j = i + 1 < plan_.steps ? i + 1 : i;
  sp.index = i;
  for (uint32_t d = 0; d < plan_.state_dim && d < kMaxStateDim; ++d) {
    sp.position[d] = plan_.state(i)[d];
    sp.velocity_per_s[d] = clampf((plan_.state(j)[d] - sp.position[d]) / kSecondsPerPlanState,
                                  -params_.max_speed_mps, params_.max_speed_mps);
  }
  return sp;
}

CarCommand PlanFollower::car_command(const float* car_state, uint64_t now_us) {
  if (plan_.steps == 0) return brake_car(car_state, params_.car);
  const uint64_t k = steps_elapsed(now_us);
  const uint32_t last = plan_.steps - 1;
  return track_car(plan_, static_cast<uint32_t>(k < last ? k : last), car_state, params_.car, &car_segment_);
}

void PlanFollower::next_request(const float* state, PlanRequest* request) const {
  memcpy(request->start, state, sizeof(float) * dim_);
  memcpy(request->goal, goal_, sizeof(float) * dim_);
  request->feedback = new_mission_ ? RouteFeedback::kNewMission
                                   : (stuck_ ? RouteFeedback::kBlockedAhead : RouteFeedback::kNone);
  request->block_radius = params_.block_radius_m;
  if (have_pace_ && pace_steps_per_tdr_ > 0.0f) {
    request->horizon = HorizonMode::kAdaptive;
    request->steps_per_tdr_unit = pace_steps_per_tdr_;
  }
}

}  // namespace xd::planners
