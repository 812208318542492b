#include "drone_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

namespace xd::targets {

using hal::can::PlanReason;
using hal::can::PlanState;

namespace {

constexpr float kDronePositionLimit_m = 19.9f;  // the protocol's +-20 m, with room for rounding

planners::FlightLimits flight_limits(const planners::Planner& planner,
                                     const planners::InspectionMission& mission,
                                     const DroneDaemonConfig& config) {
  planners::FlightLimits limits;
  // Walks on the pack graph with the mission's viewpoints inserted (drone_tour_limits).
  limits.max_walk_vertices = 4 * (planner.pack().graph().vertex_count + mission.viewpoint_count) + 8;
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

Status DroneCore::configure(hal::MissionLink* link, hal::Vehicle* vehicle, DroneWorker* worker,
                            const planners::Planner* planner, const planners::InspectionMission* mission,
                            const Clock* clock, const DroneDaemonConfig& config, EventSink* sink,
                            Arena* arena) {
  SessionConfig session;
  session.setpoint_period_us = config.setpoint_period_us;
  session.status_period_us = config.status_period_us;
  session.resume_after_us = config.resume_after_us;
  session.safe_stop_bound_us = config.safe_stop_bound_us;
  session.hold_dims = 3;
  session.accepts_goals = false;  // it flies its preloaded mission; a 2-D goal means nothing to it
  if (link == nullptr || vehicle == nullptr || worker == nullptr || planner == nullptr ||
      mission == nullptr || clock == nullptr || arena == nullptr || config.env_step_us == 0 ||
      !VehicleSession::valid(session) || config.tour_budget_us == 0 || config.plan_deadline_us == 0 ||
      !(config.coverage_radius_m > 0.0f) || !(config.max_setpoint_speed_mps > 0.0f) ||
      config.velocity_window_env_steps > planners::kMaxVelocityWindowEnvSteps ||
      !(config.dwell_reach_m >= 0.0f) || !(config.dwell_reach_m < 1e6f) || vehicle->state_dim() != 6) {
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
  stats_ = DroneDaemonStats();
  XD_RETURN_IF_ERROR(session_.configure(link, vehicle, session, 0, &stats_, sink, arena));
  session_.preload_mission(config.mission_id);  // a start with this id flies it
  session_.set_status_note(&DroneCore::status_note, this);
  observed_stamp_us_ = 0;
  link_ = link;
  worker_ = worker;
  planner_ = planner;
  mission_file_ = mission;
  clock_ = clock;
  config_ = config;
  sink_ = sink;
  stats_.pois_total = mission->poi_count;
  phase_ = Phase::kNone;
  source_ = Source::kNone;
  job_ = PlanInFlight();
  mission_t_ = 0.0f;
  return Status::kOk;
}

void DroneCore::emit(uint64_t now_us, const char* name, const char* detail) {
  if (sink_ != nullptr) sink_->on_event(now_us, name, detail);
}

void DroneCore::here(float* s) const {
  const hal::can::DroneState& d = session_.drone_sample().state;
  s[0] = d.x_m, s[1] = d.y_m, s[2] = d.z_m, s[3] = d.vx_mps, s[4] = d.vy_mps, s[5] = d.vz_mps;
}

// The tail of the session's "status" events: how far the mission got.
void DroneCore::status_note(const void* core, char* out, size_t size) {
  const DroneCore& c = *static_cast<const DroneCore*>(core);
  snprintf(out, size, "mission_s=%.2f covered=%u/%u",
           static_cast<double>(c.mission_t_ * c.config_.flight.env_step_s), c.coverage_.covered(),
           c.stats_.pois_total);
}

void DroneCore::drop_job_in_flight() {
  if (!job_.active) return;
  job_.discard = true;
  worker_->cancel();
}

// The mission's part of a command the session applied.
void DroneCore::react(const CommandOutcome& command) {
  switch (command.effect) {
    case CommandEffect::kDuplicate:
    case CommandEffect::kRejected:
    case CommandEffect::kNewGoal:  // not a drone command: the session rejects it
      return;
    case CommandEffect::kStart:
      phase_ = Phase::kTour;
      source_ = Source::kNone;
      return;
    case CommandEffect::kAbort:
      drop_job_in_flight();
      phase_ = Phase::kNone;
      source_ = Source::kNone;
      return;
  }
}

// The onboard tour from the vertex nearest the drone; the drone holds meanwhile.
void DroneCore::submit_tour(uint64_t now_us) {
  const planners::GraphView& g = planner_->pack().graph();
  const float* p = session_.position();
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
  memcpy(start_xyz_, p, sizeof(start_xyz_));
  if (!session_.holding()) session_.hold_here();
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
    session_.hold_here();
    session_.fail_plan(PlanReason::kNoPath, now_us);
    return;
  }
  job_out_.waypoint_count = static_cast<uint32_t>(window.waypoints.size());
  memcpy(job_out_.waypoints, window.waypoints.data(), window.waypoints.size_bytes());
  job_out_.request.seed = config_.request.seed * 1000003u + static_cast<uint64_t>(mission_t_);
  if (!worker_->submit(job_out_, config_.plan_deadline_us)) return;                    // busy: next step
  if (source_ == Source::kNone && !session_.holding()) session_.hold_here();           // nothing to fly yet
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
      snprintf(detail, sizeof(detail), "mission=%u waited_ms=%.1f deadline_ms=%.1f",
               session_.mission().mission_id, static_cast<double>(now_us - job_.submitted_us) / 1000.0,
               static_cast<double>(deadline) / 1000.0);
      emit(now_us, "plan_overrun", detail);
    }
    return;
  }
  job_.active = false;
  if (job_in_.kind == DroneJobKind::kWindow && job_in_.latency_us > stats_.max_plan_us) {
    stats_.max_plan_us = job_in_.latency_us;
  }
  if (job_.discard || !session_.moving()) {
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
  // The tour's own graph: the pack graph with the mission's viewpoints (they are group members).
  const planners::GraphView& g = result.graph;
  Status st = result.status;
  if (mission_file_->viewpoint_count > 0) {
    char inserted[128];
    snprintf(inserted, sizeof(inserted),
             "mission=%u viewpoints=%u/%u links=%u too_close=%u unlinked=%u insert_ms=%.1f",
             session_.mission().mission_id, result.viewpoints.viewpoints, mission_file_->viewpoint_count,
             result.viewpoints.links, result.viewpoints.links_too_close,
             result.viewpoints.viewpoints_unlinked, static_cast<double>(result.insert_us) / 1000.0);
    emit(now_us, "viewpoints", inserted);
    stats_.viewpoints = result.viewpoints.viewpoints;
    stats_.viewpoint_links = result.viewpoints.links;
    stats_.insert_us = result.insert_us;
  }
  if (st == Status::kOk && tour.walk.empty()) st = Status::kNotFound;
  if (st == Status::kOk) st = flight_.schedule(g, mission_file_->groups, tour, start_xyz_, config_.flight);
  if (st == Status::kOk) st = coverage_.reset(g, mission_file_->groups, config_.coverage_radius_m);
  // At most 11 conversions per format: glibc's printf allocates for longer ones.
  char detail[192];
  snprintf(detail, sizeof(detail),
           "mission=%u status=%s outcome=%s root=%u cost=%.2f walk=%zu groups=%u/%u tour_ms=%.1f dwells=%u "
           "end_s=%.2f",
           session_.mission().mission_id, status_name(st), planners::tour_outcome_name(tour.outcome),
           job_out_.root, static_cast<double>(tour.cost), tour.walk.size(), tour.groups_covered,
           tour.groups_total, static_cast<double>(result.latency_us) / 1000.0, flight_.dwells(),
           static_cast<double>(flight_.end_env_steps() * config_.flight.env_step_s));
  emit(now_us, "tour", detail);
  if (st != Status::kOk) {
    // A budget that ran out before the tour began (the insertion took it all) is the budget's.
    const bool budget = st == Status::kDeadlineExceeded || st == Status::kIterationLimit;
    phase_ = Phase::kNone;
    session_.hold_here();
    session_.fail_plan(budget ? PlanReason::kBudget : PlanReason::kNoPath, now_us);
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
    session_.release_hold();
    session_.enter(PlanState::kExecuting, PlanReason::kNone, now_us);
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
  // The mission's parts (when it carries them): a plan is flown only as far as it keeps the
  // clearance. Its first execute_env_steps knots must (the survey's check), and all of them in
  // the last window (its end is held); past those it is flown up to the knot before the first
  // close one, which a late next window never gets past: the mission clock holds there.
  uint32_t flyable = usable ? plan.steps : 0;
  uint32_t close_knot = 0;  // 0: none
  if (usable && mission_file_->part_count > 0) {
    const planners::ClearanceCheck check =
        planners::check_part_clearance(plan.state(1), plan.steps - 1, planners::kFlightStateDim,
                                       mission_file_->part_boxes, mission_file_->clearance_m);
    if (!check.ok) {
      close_knot = check.first_violation + 1;  // plan state index
      flyable = close_knot;
    }
  }
  const bool too_close =
      usable && (flyable < plan.steps && (pending_last_ || flyable <= config_.flight.execute_env_steps));
  if (too_close) ++stats_.windows_too_close;
  // A viewpoint the schedule dwells at within the knots to be flown must be reached, or the POI
  // it is there for may go unseen (the survey's check).
  bool misses_dwell = false;
  if (usable && !too_close && config_.dwell_reach_m > 0.0f) {
    const uint32_t to_fly = flyable - 1;
    const uint32_t knots = pending_last_ || to_fly < config_.flight.execute_env_steps
                               ? to_fly
                               : config_.flight.execute_env_steps;
    misses_dwell = !flight_.reaches_dwells(pending_t0_, plan.state(1), knots, planners::kFlightStateDim,
                                           config_.dwell_reach_m);
    if (misses_dwell) ++stats_.windows_missing_dwell;
  }
  if (usable && !too_close && !misses_dwell) {
    for (uint32_t i = 0; i < flyable; ++i)
      memcpy(&plan_xyz_[3 * size_t{i}], plan.state(i), sizeof(float) * 3);
    plan_steps_ = flyable;
    source_ = Source::kPlan;
  } else {
    if (!usable) ++stats_.windows_not_exact;  // fly the tour's waypoints for this window
    source_ = Source::kTour;
  }
  window_t0_ = pending_t0_;
  window_last_ = pending_last_;
  char detail[192];
  snprintf(
      detail, sizeof(detail),
      "mission=%u t0_s=%.2f late_s=%.2f last=%d status=%s outcome=%s steps=%u segments=%u latency_ms=%.1f "
      "close_knot=%u source=%s",
      session_.mission().mission_id, static_cast<double>(window_t0_ * config_.flight.env_step_s),
      static_cast<double>((mission_t_ - window_t0_) * config_.flight.env_step_s), window_last_ ? 1 : 0,
      status_name(result.status), planners::plan_outcome_name(plan.outcome), plan.steps, plan.stats.segments,
      static_cast<double>(result.latency_us) / 1000.0, close_knot,
      !usable ? "tour" : (too_close ? "tour_too_close" : (misses_dwell ? "tour_missing_dwell" : "plan")));
  emit(now_us, "window", detail);
  if (session_.holding()) session_.release_hold();  // the first setpoint of the window goes out now
  session_.enter(PlanState::kExecuting, PlanReason::kNone, now_us);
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

void DroneCore::step_velocity(float t, float* v) const {
  float lo = 0.0f, hi = 0.0f;  // the first and the last step's start
  if (source_ == Source::kTour) {
    hi = flight_.end_env_steps() - 1.0f;
  } else {
    lo = window_t0_;
    hi = window_t0_ + static_cast<float>(plan_steps_ >= 2 ? plan_steps_ - 2 : 0);
  }
  t = t > hi ? hi : t;
  t = t < lo ? lo : t;
  float a[3], b[3];
  (void)reference(t, a);
  (void)reference(t + 1.0f, b);
  for (int d = 0; d < 3; ++d) v[d] = (b[d] - a[d]) / config_.flight.env_step_s;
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
    float end_xyz[3];
    (void)reference(mission_t_, end_xyz);
    session_.hold_at(end_xyz);
    char detail[96];
    snprintf(detail, sizeof(detail), "mission=%u covered=%u/%u mission_s=%.2f", session_.mission().mission_id,
             coverage_.covered(), coverage_.total(), static_cast<double>(stats_.mission_s));
    emit(now_us, "mission_done", detail);
    session_.enter(PlanState::kReached, PlanReason::kNone, now_us);
    return;
  }
  if (!window_last_ && !job_.active &&
      mission_t_ >= window_t0_ + static_cast<float>(config_.flight.execute_env_steps)) {
    submit_window(now_us);
  }
}

void DroneCore::write_outputs(uint64_t now_us) {
  const SetpointDue due = session_.setpoint_due(now_us, source_ != Source::kNone);
  if (due != SetpointDue::kNone) {
    const float* hold = session_.hold_position();
    float p[3] = {hold[0], hold[1], hold[2]}, v[3] = {0.0f, 0.0f, 0.0f};
    if (due == SetpointDue::kFly) {
      // One env step ahead (where the drone should be after its next step), with the step
      // velocities around now averaged: the survey's reference and its PID's velocity term.
      (void)reference(mission_t_ + 1.0f, p);
      planners::averaged_step_velocity([this](float t, float* out) { step_velocity(t, out); }, mission_t_,
                                       config_.velocity_window_env_steps, v);
      const float lim = config_.max_setpoint_speed_mps;
      for (int d = 0; d < 3; ++d) v[d] = clampf(v[d], -lim, lim);
    }
    hal::can::DroneSetpoint sp;
    sp.x_m = clampf(p[0], -kDronePositionLimit_m, kDronePositionLimit_m);
    sp.y_m = clampf(p[1], -kDronePositionLimit_m, kDronePositionLimit_m);
    sp.z_m = clampf(p[2], -kDronePositionLimit_m, kDronePositionLimit_m);
    sp.vx_mps = v[0], sp.vy_mps = v[1], sp.vz_mps = v[2];
    session_.send_drone_setpoint(sp, now_us);
  }
  if (session_.status_due(now_us)) {
    const uint8_t covered_pct =
        static_cast<uint8_t>(coverage_.total() == 0 ? 0 : 100u * coverage_.covered() / coverage_.total());
    session_.write_status(now_us, covered_pct,
                          phase_ == Phase::kWindows ? flight_.remaining_m(mission_t_) : 0.0f);
  }
  if (link_->write_heartbeat(node_state_of(session_.state()), now_us) != Status::kOk) ++stats_.tx_failures;
}

Status DroneCore::step() {
  if (link_ == nullptr) return Status::kNotConfigured;
  const uint64_t now_us = clock_->now_us();
  ++stats_.steps;
  const Status read_status = session_.read(now_us);

  CommandOutcome command;
  while (session_.next_command(now_us, &command)) react(command);

  const SafetyAction safety = session_.apply_safety(now_us);
  if (safety == SafetyAction::kStopped) {
    // A link fault also forgets the reference: the resume replans from wherever the drone is then.
    drop_job_in_flight();
    source_ = Source::kNone;
  }

  // The flown path, seen by every new state while the mission flies.
  const hal::DroneStateSample& drone = session_.drone_sample();
  if (session_.have_state() && drone.stamp_us != observed_stamp_us_ && phase_ == Phase::kWindows &&
      session_.moving()) {
    observed_stamp_us_ = drone.stamp_us;
    const float* p = session_.position();
    if (coverage_.observe(p) > 0) {
      stats_.pois_covered = coverage_.covered();
      session_.touch_status();
      char detail[96];
      snprintf(detail, sizeof(detail), "covered=%u/%u mission_s=%.2f x=%.3f y=%.3f z=%.3f",
               coverage_.covered(), coverage_.total(),
               static_cast<double>(mission_t_ * config_.flight.env_step_s), static_cast<double>(p[0]),
               static_cast<double>(p[1]), static_cast<double>(p[2]));
      emit(now_us, "coverage", detail);
    }
  }

  poll_job(now_us);
  const bool link_ok = session_.link_ok();
  if (session_.state() == PlanState::kPlanning && link_ok && !job_.active) {
    if (phase_ == Phase::kTour) {
      submit_tour(now_us);
    } else if (phase_ == Phase::kWindows && source_ == Source::kNone && config_.follow_tour_only) {
      source_ = Source::kTour;  // resume: the tour's waypoints from the mission time reached
      session_.release_hold();
      session_.enter(PlanState::kExecuting, PlanReason::kNone, now_us);
    } else if (phase_ == Phase::kWindows && source_ == Source::kNone) {
      submit_window(now_us);
    }
  } else if (session_.state() == PlanState::kExecuting && link_ok) {
    fly(now_us);
  }
  last_step_us_ = now_us;
  write_outputs(clock_->now_us());
  return read_status;
}

}  // namespace xd::targets
