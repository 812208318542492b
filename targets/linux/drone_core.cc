#include "drone_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

namespace xd::targets {

using hal::LinkHealth;
using hal::can::MissionCommand;
using hal::can::plan_reason_name;
using hal::can::plan_state_name;
using hal::can::PlanReason;
using hal::can::PlanState;

namespace {

constexpr float kDronePositionLimit_m = 19.9f;  // the protocol's +-20 m, with room for rounding

planners::FlightLimits flight_limits(const planners::Planner& planner,
                                     const planners::InspectionMission& mission,
                                     const DroneDaemonConfig& config) {
  planners::FlightLimits limits;
  limits.max_walk_vertices = 4 * planner.pack().graph().vertex_count + 8;
  limits.max_groups = mission.poi_count > 0 ? mission.poi_count : 1;
  limits.max_window_segments = config.flight.window_segments > 0 ? config.flight.window_segments : 1;
  limits.min_waypoint_interval_env_steps =
      config.flight.waypoint_interval_env_steps > 0 ? config.flight.waypoint_interval_env_steps : 1;
  return limits;
}

}  // namespace

size_t DroneCore::arena_bytes(const planners::Planner& planner, const planners::InspectionMission& mission,
                              const DroneDaemonConfig& config) {
  const planners::FlightLimits limits = flight_limits(planner, mission, config);
  return sizeof(float) * 3 * size_t{planner.max_plan_steps()} +
         planners::InspectionFlight::arena_bytes(limits) +
         planners::ViewpointCoverage::arena_bytes(limits.max_groups) + 64;
}

Status DroneCore::configure(hal::VehicleLink* link, hal::Vehicle* vehicle, DroneWorker* worker,
                            const planners::Planner* planner, const planners::InspectionMission* mission,
                            const Clock* clock, const DroneDaemonConfig& config, EventSink* sink,
                            Arena* arena) {
  if (link == nullptr || vehicle == nullptr || worker == nullptr || planner == nullptr ||
      mission == nullptr || clock == nullptr || arena == nullptr || config.env_step_us == 0 ||
      config.setpoint_period_us == 0 || config.status_period_us == 0 || config.tour_budget_us == 0 ||
      config.plan_deadline_us == 0 || !(config.coverage_radius_m > 0.0f) ||
      !(config.max_setpoint_speed_mps > 0.0f) || vehicle->state_dim() != 6) {
    return Status::kInvalidArgument;
  }
  if (!planner->configured()) return Status::kNotConfigured;
  const planners::GraphView& graph = planner->pack().graph();
  if (graph.state_dim != planners::kFlightStateDim || mission->vertex_count != graph.vertex_count ||
      mission->graph_fingerprint != planners::graph_fingerprint(planners::CostGraph::of(graph))) {
    return Status::kInvalidArgument;
  }
  const planners::FlightParams& f = config.flight;
  if (!(f.pace_env_steps_per_tdr > 0.0f) || !(f.env_step_s > 0.0f) || !(f.lead_in_speed_mps > 0.0f) ||
      f.window_segments == 0 || f.window_segments > planner->config().max_segments ||
      f.execute_env_steps == 0 || f.waypoint_interval_env_steps == 0 ||
      planners::InspectionFlight::horizon_env_steps(f.window_segments) / f.waypoint_interval_env_steps + 2 >
          kMaxDroneWindowWaypoints) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(planner->check_request(config.request));
  const planners::FlightLimits limits = flight_limits(*planner, *mission, config);
  XD_RETURN_IF_ERROR(arena->persistent_array(3 * size_t{planner->max_plan_steps()}, &plan_xyz_));
  XD_RETURN_IF_ERROR(flight_.configure(limits, *arena));
  XD_RETURN_IF_ERROR(coverage_.configure(limits.max_groups, *arena));
  link_ = link;
  vehicle_link_ = vehicle;
  worker_ = worker;
  planner_ = planner;
  mission_file_ = mission;
  clock_ = clock;
  config_ = config;
  sink_ = sink;
  stats_ = DroneDaemonStats();
  stats_.pois_total = mission->poi_count;
  state_ = PlanState::kIdle;
  reason_ = PlanReason::kNone;
  health_ = LinkHealth::kNotConfigured;
  mission_ = Mission();
  mission_.have_goal = true;  // preloaded: a start with this id flies it
  mission_.mission_id = config.mission_id;
  have_state_ = holding_ = setpoint_sent_once_ = false;
  phase_ = Phase::kNone;
  source_ = Source::kNone;
  job_ = PlanInFlight();
  mission_t_ = 0.0f;
  status_dirty_ = true;
  return Status::kOk;
}

void DroneCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

void DroneCore::here(float* s) const {
  const hal::can::DroneState& d = drone_.state;
  s[0] = d.x_m, s[1] = d.y_m, s[2] = d.z_m, s[3] = d.vx_mps, s[4] = d.vy_mps, s[5] = d.vz_mps;
}

void DroneCore::enter(PlanState state, PlanReason reason, uint64_t now_us) {
  if (state == state_ && reason == reason_) return;
  char detail[192];
  snprintf(detail, sizeof(detail),
           "state=%s reason=%s mission=%u from=%s x=%.3f y=%.3f z=%.3f mission_s=%.2f covered=%u/%u",
           plan_state_name(state), plan_reason_name(reason), mission_.mission_id, plan_state_name(state_),
           static_cast<double>(drone_.state.x_m), static_cast<double>(drone_.state.y_m),
           static_cast<double>(drone_.state.z_m), static_cast<double>(mission_t_ * config_.flight.env_step_s),
           coverage_.covered(), stats_.pois_total);
  state_ = state;
  reason_ = reason;
  status_dirty_ = true;
  emit(now_us, "status", detail);
}

// A hold at the last known position with zero velocity, sent now. A link fault also forgets the
// reference: the resume replans from wherever the drone is then.
void DroneCore::command_stop(PlanReason reason, uint64_t now_us) {
  holding_ = have_state_;
  hold_[0] = drone_.state.x_m;
  hold_[1] = drone_.state.y_m;
  hold_[2] = drone_.state.z_m;
  last_setpoint_us_ = 0;
  setpoint_sent_once_ = false;
  if (reason == PlanReason::kLinkLost || reason == PlanReason::kStateStale) {
    ++stats_.safe_stops;
    source_ = Source::kNone;
    const uint64_t latency = now_us > drone_.stamp_us ? now_us - drone_.stamp_us : 0;
    if (have_state_ && latency > stats_.max_stop_latency_us) stats_.max_stop_latency_us = latency;
    if (have_state_ && latency > config_.safe_stop_bound_us) {
      ++stats_.stop_bound_violations;
      emit(now_us, "stop_bound_exceeded", "the stop came later than safe_stop_bound_us");
    }
    char detail[128];
    snprintf(detail, sizeof(detail), "reason=%s since_last_state_ms=%.1f hold_x=%.3f hold_y=%.3f hold_z=%.3f",
             plan_reason_name(reason), have_state_ ? static_cast<double>(latency) / 1000.0 : -1.0,
             static_cast<double>(hold_[0]), static_cast<double>(hold_[1]), static_cast<double>(hold_[2]));
    emit(now_us, "safe_stop", detail);
    enter(PlanState::kSafeStop, reason, now_us);
  }
}

void DroneCore::drop_job_in_flight() {
  if (!job_.active) return;
  job_.discard = true;
  worker_->cancel();
}

void DroneCore::handle_command(const MissionCommand& command, uint64_t now_us) {
  ++stats_.commands;
  const Mission before = mission_;
  const CommandEffect effect = apply_command(command, state_, reason_, &mission_);
  if (effect == CommandEffect::kDuplicate) {
    ++stats_.duplicate_commands;
    return;
  }
  char detail[128];
  describe_command(effect, command, mission_, "", detail, sizeof(detail));
  switch (effect) {
    case CommandEffect::kDuplicate: return;
    case CommandEffect::kNewGoal:
      // The drone flies its preloaded mission; a 2-D goal means nothing to it.
      mission_ = before;
      snprintf(detail, sizeof(detail), "cmd=set_goal mission=%u rejected=drone_flies_its_preloaded_mission",
               command.mission_id);
      [[fallthrough]];
    case CommandEffect::kRejected:
      ++stats_.rejected_commands;
      emit(now_us, "command", detail);
      status_dirty_ = true;
      return;
    case CommandEffect::kStart:
      emit(now_us, "command", detail);
      phase_ = Phase::kTour;
      source_ = Source::kNone;
      enter(PlanState::kPlanning, PlanReason::kNone, now_us);
      return;
    case CommandEffect::kAbort:
      emit(now_us, "command", detail);
      drop_job_in_flight();
      phase_ = Phase::kNone;
      source_ = Source::kNone;
      command_stop(PlanReason::kAborted, now_us);
      enter(PlanState::kSafeStop, PlanReason::kAborted, now_us);
      return;
  }
}

// The onboard tour from the vertex nearest the drone; the drone holds meanwhile.
void DroneCore::submit_tour(uint64_t now_us) {
  const planners::GraphView& g = planner_->pack().graph();
  const float p[3] = {drone_.state.x_m, drone_.state.y_m, drone_.state.z_m};
  uint32_t root = 0;
  float best = INFINITY;
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    const float* s = g.state(v);
    const float d =
        (s[0] - p[0]) * (s[0] - p[0]) + (s[1] - p[1]) * (s[1] - p[1]) + (s[2] - p[2]) * (s[2] - p[2]);
    if (d < best) best = d, root = v;
  }
  job_out_.kind = DroneJobKind::kTour;
  job_out_.root = root;
  if (!worker_->submit(job_out_, config_.tour_budget_us)) return;  // busy: next step
  memcpy(start_xyz_, p, sizeof(p));
  if (!holding_) command_stop(PlanReason::kNone, now_us);
  job_.begin(now_us);
  ++stats_.tours;
}

// The next receding-horizon window from the drone's state at the current mission time.
void DroneCore::submit_window(uint64_t now_us) {
  float s[planners::kFlightStateDim];
  here(s);
  job_out_.kind = DroneJobKind::kWindow;
  job_out_.request = config_.request;
  planners::FlightWindow window;
  Status st = flight_.window(mission_t_, s, &job_out_.request, &window);
  if (st == Status::kOk && window.waypoints.size() > kMaxDroneWindowWaypoints) st = Status::kCapacityExceeded;
  if (st != Status::kOk) {
    char detail[64];
    snprintf(detail, sizeof(detail), "why=window_refused status=%s", status_name(st));
    emit(now_us, "plan_failed", detail);
    ++stats_.plan_failures;
    command_stop(PlanReason::kNone, now_us);
    enter(PlanState::kFailed, PlanReason::kNoPath, now_us);
    return;
  }
  job_out_.waypoint_count = static_cast<uint32_t>(window.waypoints.size());
  memcpy(job_out_.waypoints, window.waypoints.data(), window.waypoints.size_bytes());
  job_out_.request.seed = config_.request.seed * 1000003u + static_cast<uint64_t>(mission_t_);
  if (!worker_->submit(job_out_, config_.plan_deadline_us)) return;                    // busy: next step
  if (source_ == Source::kNone && !holding_) command_stop(PlanReason::kNone, now_us);  // nothing to fly yet
  pending_t0_ = mission_t_;
  pending_last_ = window.last;
  job_.begin(now_us);
}

void DroneCore::poll_job(uint64_t now_us) {
  if (!job_.active) return;
  if (!worker_->collect(&job_in_)) {
    const uint64_t deadline = phase_ == Phase::kTour ? config_.tour_budget_us : config_.plan_deadline_us;
    if (job_.newly_overdue(now_us, deadline, config_.plan_overrun_grace_us)) {
      ++stats_.overruns;
      worker_->cancel();
      char detail[96];
      snprintf(detail, sizeof(detail), "mission=%u waited_ms=%.1f deadline_ms=%.1f", mission_.mission_id,
               static_cast<double>(now_us - job_.submitted_us) / 1000.0,
               static_cast<double>(deadline) / 1000.0);
      emit(now_us, "plan_overrun", detail);
    }
    return;
  }
  job_.active = false;
  if (job_in_.kind == DroneJobKind::kWindow && job_in_.latency_us > stats_.max_plan_us) {
    stats_.max_plan_us = job_in_.latency_us;
  }
  if (job_.discard || !moving(state_)) {
    ++stats_.plans_discarded;
    emit(now_us, "plan_dropped", "why=stopped_while_planning");
    return;
  }
  if (job_in_.kind == DroneJobKind::kTour) {
    adopt_tour(job_in_, now_us);
  } else {
    adopt_window(job_in_, now_us);
  }
}

void DroneCore::adopt_tour(const DroneJobResult& result, uint64_t now_us) {
  const planners::TourResult& tour = result.tour;
  const planners::GraphView& g = planner_->pack().graph();
  Status st = result.status;
  if (st == Status::kOk && tour.walk.empty()) st = Status::kNotFound;
  if (st == Status::kOk) st = flight_.schedule(g, mission_file_->groups, tour, start_xyz_, config_.flight);
  if (st == Status::kOk) st = coverage_.reset(g, mission_file_->groups, config_.coverage_radius_m);
  // At most 11 conversions per format: glibc's printf allocates for longer ones.
  char detail[192];
  snprintf(detail, sizeof(detail),
           "mission=%u status=%s outcome=%s root=%u cost=%.2f walk=%zu groups=%u/%u tour_ms=%.1f dwells=%u "
           "end_s=%.2f",
           mission_.mission_id, status_name(st), planners::tour_outcome_name(tour.outcome), job_out_.root,
           static_cast<double>(tour.cost), tour.walk.size(), tour.groups_covered, tour.groups_total,
           static_cast<double>(result.latency_us) / 1000.0, flight_.dwells(),
           static_cast<double>(flight_.end_env_steps() * config_.flight.env_step_s));
  emit(now_us, "tour", detail);
  if (st != Status::kOk) {
    ++stats_.plan_failures;
    phase_ = Phase::kNone;
    command_stop(PlanReason::kNone, now_us);
    enter(PlanState::kFailed, PlanReason::kNoPath, now_us);
    return;
  }
  stats_.tour_cost = tour.cost;
  stats_.tour_us = result.latency_us;
  phase_ = Phase::kWindows;
  mission_t_ = 0.0f;
  last_step_us_ = now_us;
  if (config_.follow_tour_only) {
    source_ = Source::kTour;
    window_t0_ = 0.0f;
    window_last_ = true;
    holding_ = false;
    setpoint_sent_once_ = false;
    enter(PlanState::kExecuting, PlanReason::kNone, now_us);
    return;
  }
  submit_window(now_us);  // still planning: the first window
}

void DroneCore::adopt_window(const DroneJobResult& result, uint64_t now_us) {
  const planners::Plan& plan = result.plan;
  ++stats_.windows;
  const bool usable = result.status == Status::kOk && plan.outcome == planners::PlanOutcome::kExact &&
                      plan.steps >= 2 && plan.state_dim == planners::kFlightStateDim &&
                      3 * size_t{plan.steps} <= plan_xyz_.size();
  if (usable) {
    for (uint32_t i = 0; i < plan.steps; ++i)
      memcpy(&plan_xyz_[3 * size_t{i}], plan.state(i), sizeof(float) * 3);
    plan_steps_ = plan.steps;
    source_ = Source::kPlan;
  } else {
    ++stats_.windows_not_exact;  // fly the tour's waypoints for this window
    source_ = Source::kTour;
  }
  window_t0_ = pending_t0_;
  window_last_ = pending_last_;
  char detail[192];
  snprintf(
      detail, sizeof(detail),
      "mission=%u t0_s=%.2f late_s=%.2f last=%d status=%s outcome=%s steps=%u segments=%u latency_ms=%.1f "
      "source=%s",
      mission_.mission_id, static_cast<double>(window_t0_ * config_.flight.env_step_s),
      static_cast<double>((mission_t_ - window_t0_) * config_.flight.env_step_s), window_last_ ? 1 : 0,
      status_name(result.status), planners::plan_outcome_name(plan.outcome), plan.steps, plan.stats.segments,
      static_cast<double>(result.latency_us) / 1000.0, usable ? "plan" : "tour");
  emit(now_us, "window", detail);
  if (holding_) {
    holding_ = false;
    setpoint_sent_once_ = false;  // the first setpoint of the window goes out now
  }
  enter(PlanState::kExecuting, PlanReason::kNone, now_us);
}

bool DroneCore::reference(float t, float* xyz) const {
  if (source_ == Source::kTour) {
    float s[planners::kFlightStateDim];
    flight_.state_at(t, s);
    memcpy(xyz, s, sizeof(float) * 3);
    return true;
  }
  const float last = static_cast<float>(plan_steps_ - 1);
  float u = t - window_t0_;
  const bool inside = u <= last;
  u = u < 0.0f ? 0.0f : (inside ? u : last);
  const uint32_t i = static_cast<uint32_t>(u);
  const uint32_t j = i + 1 < plan_steps_ ? i + 1 : i;
  const float w = u - static_cast<float>(i);
  for (int d = 0; d < 3; ++d)
    xyz[d] = plan_xyz_[3 * size_t{i} + d] + w * (plan_xyz_[3 * size_t{j} + d] - plan_xyz_[3 * size_t{i} + d]);
  return inside;
}

// Mission time, the next window, the end of the tour.
void DroneCore::fly(uint64_t now_us) {
  const float elapsed = static_cast<float>(now_us - last_step_us_) / static_cast<float>(config_.env_step_us);
  float xyz[3];
  // Past the end of the last plan the tour's end is what counts; past the end of another, the
  // next window is late: the mission clock holds at the plan's end.
  if (reference(mission_t_ + elapsed + 1.0f, xyz) || window_last_) {
    mission_t_ += elapsed;
  } else {
    ++stats_.reference_waits;
  }
  stats_.mission_s = mission_t_ * config_.flight.env_step_s;
  if (window_last_ && flight_.done(mission_t_)) {
    ++stats_.missions_reached;
    (void)reference(mission_t_, hold_);
    holding_ = true;
    setpoint_sent_once_ = false;
    char detail[96];
    snprintf(detail, sizeof(detail), "mission=%u covered=%u/%u mission_s=%.2f", mission_.mission_id,
             coverage_.covered(), coverage_.total(), static_cast<double>(stats_.mission_s));
    emit(now_us, "mission_done", detail);
    enter(PlanState::kReached, PlanReason::kNone, now_us);
    return;
  }
  if (!window_last_ && !job_.active &&
      mission_t_ >= window_t0_ + static_cast<float>(config_.flight.execute_env_steps)) {
    submit_window(now_us);
  }
}

void DroneCore::write_outputs(uint64_t now_us) {
  const bool executing =
      state_ == PlanState::kExecuting && source_ != Source::kNone && !holding_ && have_state_;
  if ((executing || holding_) &&
      (!setpoint_sent_once_ || now_us - last_setpoint_us_ >= config_.setpoint_period_us)) {
    hal::can::DroneSetpoint sp;
    float p[3] = {hold_[0], hold_[1], hold_[2]}, v[3] = {0.0f, 0.0f, 0.0f};
    if (executing) {
      // One env step ahead (where the drone should be after its next step), with the velocity
      // between now and then: the survey's reference and its PID's velocity term.
      float now_xyz[3];
      (void)reference(mission_t_ + 1.0f, p);
      (void)reference(mission_t_, now_xyz);
      const float lim = config_.max_setpoint_speed_mps;
      for (int d = 0; d < 3; ++d) v[d] = clampf((p[d] - now_xyz[d]) / config_.flight.env_step_s, -lim, lim);
    }
    sp.x_m = clampf(p[0], -kDronePositionLimit_m, kDronePositionLimit_m);
    sp.y_m = clampf(p[1], -kDronePositionLimit_m, kDronePositionLimit_m);
    sp.z_m = clampf(p[2], -kDronePositionLimit_m, kDronePositionLimit_m);
    sp.vx_mps = v[0], sp.vy_mps = v[1], sp.vz_mps = v[2];
    if (vehicle_link_->write_drone_setpoint(sp, now_us) == Status::kOk) {
      ++stats_.setpoints_sent;
      last_setpoint_ = sp;
      setpoint_sent_once_ = true;
      last_setpoint_us_ = now_us;
    } else {
      ++stats_.tx_failures;
    }
  }
  if (status_dirty_ || now_us - last_status_us_ >= config_.status_period_us) {
    hal::can::PlanStatus status;
    status.state = state_;
    status.mission_id = mission_.mission_id;
    status.reason = reason_;
    status.progress_pct =
        static_cast<uint8_t>(coverage_.total() == 0 ? 0 : 100u * coverage_.covered() / coverage_.total());
    status.distance_to_goal_m =
        clampf(phase_ == Phase::kWindows ? flight_.remaining_m(mission_t_) : 0.0f, 0.0f, 600.0f);
    if (link_->write_status(status, now_us) == Status::kOk) {
      ++stats_.status_sent;
      status_dirty_ = false;
      last_status_us_ = now_us;
    } else {
      ++stats_.tx_failures;
    }
  }
  if (link_->write_heartbeat(node_state_of(state_), now_us) != Status::kOk) ++stats_.tx_failures;
}

Status DroneCore::step() {
  if (link_ == nullptr) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  const Status read_status = read_links(link_, vehicle_link_, now_us);
  hal::DroneStateSample sample;
  if (vehicle_link_->latest_drone_state(&sample)) {
    drone_ = sample;
    have_state_ = true;
  }
  const LinkHealth health = vehicle_link_->health(now_us);
  if (health != health_) {
    char detail[96];
    health_change_detail(health, health_, detail, sizeof(detail));
    emit(now_us, "link", detail);
    if (health == LinkHealth::kOk) health_ok_since_us_ = now_us;
    health_ = health;
  }

  MissionCommand command;
  while (link_->pop_command(&command) == Status::kOk) handle_command(command, now_us);

  const bool link_ok = health == LinkHealth::kOk && have_state_;
  if (moving(state_) && !link_ok) {
    drop_job_in_flight();
    command_stop(stop_reason_of(health), now_us);
  } else if (state_ == PlanState::kSafeStop && link_ok &&
             (reason_ == PlanReason::kLinkLost || reason_ == PlanReason::kStateStale) &&
             now_us - health_ok_since_us_ >= config_.resume_after_us && phase_ != Phase::kNone) {
    ++stats_.resumes;
    emit(now_us, "resume", "why=link_ok");
    enter(PlanState::kPlanning, PlanReason::kNone, now_us);
  }

  // The flown path, seen by every new state while the mission flies.
  if (have_state_ && drone_.stamp_us != observed_stamp_us_ && phase_ == Phase::kWindows && moving(state_)) {
    observed_stamp_us_ = drone_.stamp_us;
    const float p[3] = {drone_.state.x_m, drone_.state.y_m, drone_.state.z_m};
    if (coverage_.observe(p) > 0) {
      stats_.pois_covered = coverage_.covered();
      status_dirty_ = true;
      char detail[96];
      snprintf(detail, sizeof(detail), "covered=%u/%u mission_s=%.2f x=%.3f y=%.3f z=%.3f",
               coverage_.covered(), coverage_.total(),
               static_cast<double>(mission_t_ * config_.flight.env_step_s), static_cast<double>(p[0]),
               static_cast<double>(p[1]), static_cast<double>(p[2]));
      emit(now_us, "coverage", detail);
    }
  }

  poll_job(now_us);
  if (state_ == PlanState::kPlanning && link_ok && !job_.active) {
    if (phase_ == Phase::kTour) {
      submit_tour(now_us);
    } else if (phase_ == Phase::kWindows && source_ == Source::kNone && config_.follow_tour_only) {
      source_ = Source::kTour;  // resume: the tour's waypoints from the mission time reached
      holding_ = false;
      setpoint_sent_once_ = false;
      enter(PlanState::kExecuting, PlanReason::kNone, now_us);
    } else if (phase_ == Phase::kWindows && source_ == Source::kNone) {
      submit_window(now_us);
    }
  } else if (state_ == PlanState::kExecuting && link_ok) {
    fly(now_us);
  }
  last_step_us_ = now_us;
  write_outputs(clock_->now_us());
  return read_status;
}

}  // namespace xd::targets
