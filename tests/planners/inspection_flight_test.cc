// InspectionFlight (timed waypoints with dwells, receding-horizon windows) and ViewpointCoverage:
// the onboard half of the survey that `xdtool survey` and xdiffuserd's drone mode share.
#include <gtest/gtest.h>

#include <math.h>
#include <string.h>

#include <array>
#include <vector>

#include "alloc_counter.h"
#include "xd/planners/inspection_flight.h"
#include "xd/planners/setpoint_velocity.h"
#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

// Vertices on a line along x, 1 m apart at height 2 m, each with a recorded velocity that the
// schedule must not use. Edges are implied by the walk (the flight does not read them).
struct LineGraph {
  std::vector<float> states;
  std::vector<uint32_t> offsets;
  GraphView view;
  explicit LineGraph(uint32_t n) {
    for (uint32_t v = 0; v < n; ++v) {
      const float s[6] = {static_cast<float>(v), 1.0f, 2.0f, 9.0f, 9.0f, 9.0f};
      states.insert(states.end(), s, s + 6);
    }
    offsets.assign(n + 1, 0);
    view.vertex_count = n;
    view.state_dim = 6;
    view.states = Span<const float>(states.data(), states.size());
    view.row_offsets = Span<const uint32_t>(offsets.data(), offsets.size());
  }
};

struct Groups {
  std::vector<uint32_t> offsets{0}, members;
  void add(std::vector<uint32_t> m) {
    members.insert(members.end(), m.begin(), m.end());
    offsets.push_back(static_cast<uint32_t>(members.size()));
  }
  VertexGroups view() const {
    return VertexGroups{static_cast<uint32_t>(offsets.size() - 1),
                        Span<const uint32_t>(offsets.data(), offsets.size()),
                        Span<const uint32_t>(members.data(), members.size())};
  }
};

// A walk 0, 1, ..., n-1, ..., 1, 0 with unit edge costs.
struct Walk {
  std::vector<uint32_t> walk;
  std::vector<float> cost;
  TourResult tour;
  explicit Walk(uint32_t n) {
    for (uint32_t v = 0; v < n; ++v) walk.push_back(v);
    for (uint32_t v = n - 1; v-- > 0;) walk.push_back(v);
    for (size_t i = 0; i < walk.size(); ++i) cost.push_back(static_cast<float>(i));
    tour.walk = Span<const uint32_t>(walk.data(), walk.size());
    tour.cumulative_cost = Span<const float>(cost.data(), cost.size());
    tour.cost = cost.back();
  }
};

struct Flight {
  alignas(16) static inline uint8_t buffer[1 << 18];
  Arena arena{buffer, sizeof buffer};
  InspectionFlight flight;
  Status configure(uint32_t walk, uint32_t groups) {
    FlightLimits limits;
    limits.max_walk_vertices = walk;
    limits.max_groups = groups;
    return flight.configure(limits, arena);
  }
};

// The nominal schedule (no speed profile): walk times straight from the tour's costs.
FlightParams params() {
  FlightParams p;
  p.pace_env_steps_per_tdr = 10.0f;  // 10 env steps (0.5 s) per 1 m edge
  p.dwell_env_steps = 20;
  p.max_accel_mps2 = 0.0f;
  return p;
}

FlightParams profiled() {
  FlightParams p = params();
  p.max_accel_mps2 = 1.5f;
  p.corner_speed_change_mps = 0.4f;
  p.max_speed_mps = 1.5f;  // below the nominal 2 m/s: the cap binds
  return p;
}

// Any polyline of vertices (states at rest).
struct PathGraph {
  std::vector<float> states;
  std::vector<uint32_t> offsets;
  GraphView view;
  explicit PathGraph(const std::vector<std::array<float, 3>>& points) {
    for (const auto& q : points) states.insert(states.end(), {q[0], q[1], q[2], 0.0f, 0.0f, 0.0f});
    offsets.assign(points.size() + 1, 0);
    view.vertex_count = static_cast<uint32_t>(points.size());
    view.state_dim = 6;
    view.states = Span<const float>(states.data(), states.size());
    view.row_offsets = Span<const uint32_t>(offsets.data(), offsets.size());
  }
};

TEST(InspectionFlight, TimesFromCumulativeCostWithLeadInAndADwellWhereAPoiIsFirstCovered) {
  const LineGraph g(6);
  Groups groups;
  groups.add({3});     // first covered at walk index 3
  groups.add({3, 5});  // also at 3: one dwell covers both
  groups.add({4});     // at 4
  const Walk w(6);
  Flight f;
  ASSERT_EQ(f.configure(64, 8), Status::kOk);
  f.arena.seal();
  const float start[3] = {-1.0f, 1.0f, 2.0f};  // 1 m before vertex 0
  test::AllocCounter counter;
  ASSERT_EQ(f.flight.schedule(g.view, groups.view(), w.tour, start, params()), Status::kOk);
  EXPECT_EQ(counter.allocations(), 0u);
  const Span<const Waypoint> t = f.flight.timed();
  // start, then 11 walk vertices, plus two dwell repeats (vertex 3 and vertex 4).
  ASSERT_EQ(t.size(), 1u + 11u + 2u);
  EXPECT_EQ(f.flight.dwells(), 2u);
  const float lead_in = 1.0f / (1.0f * 0.05f);  // 20 env steps at 1 m/s
  EXPECT_EQ(t[0].time_env_steps, 0.0f);
  EXPECT_FLOAT_EQ(t[1].time_env_steps, lead_in);                  // vertex 0
  EXPECT_FLOAT_EQ(t[4].time_env_steps, lead_in + 30.0f);          // vertex 3 arrives
  EXPECT_FLOAT_EQ(t[5].time_env_steps, lead_in + 50.0f);          // ... and leaves after the dwell
  EXPECT_FLOAT_EQ(t[6].time_env_steps, lead_in + 20.0f + 40.0f);  // vertex 4
  EXPECT_FLOAT_EQ(t[7].time_env_steps, lead_in + 40.0f + 40.0f);  // its dwell
  EXPECT_FLOAT_EQ(f.flight.end_env_steps(), lead_in + 40.0f + 100.0f);
  for (size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i].time_env_steps, t[i - 1].time_env_steps);
  // Velocities: the walk's own (1 m per 0.5 s = 2 m/s along x mid-edge), not the recorded 9 m/s;
  // the end is at rest.
  EXPECT_NEAR(t[2].state[3], 2.0f, 1e-5f);
  EXPECT_EQ(t[2].state[4], 0.0f);
  for (int d = 3; d < 6; ++d) EXPECT_EQ(t[t.size() - 1].state[d], 0.0f);
  // Interpolation, clamped at both ends.
  float s[6];
  f.flight.state_at(lead_in + 5.0f, s);
  EXPECT_NEAR(s[0], 0.5f, 1e-5f);
  f.flight.state_at(lead_in + 40.0f, s);  // mid-dwell: at vertex 3
  EXPECT_NEAR(s[0], 3.0f, 1e-5f);
  f.flight.state_at(-5.0f, s);
  EXPECT_EQ(s[0], -1.0f);
  f.flight.state_at(1e6f, s);
  EXPECT_EQ(s[0], 0.0f);
  // Path length ahead: 1 m lead-in + 10 m of walk.
  EXPECT_NEAR(f.flight.remaining_m(0.0f), 11.0f, 1e-4f);
  EXPECT_NEAR(f.flight.remaining_m(f.flight.end_env_steps()), 0.0f, 1e-4f);
}

TEST(InspectionFlight, WindowsFollowTheTourUntilTheLastOneAndAllocateNothing) {
  const LineGraph g(40);
  Groups groups;
  groups.add({20});
  const Walk w(40);  // 78 m of walk: 780 env steps + lead-in + one dwell
  Flight f;
  ASSERT_EQ(f.configure(128, 4), Status::kOk);
  f.arena.seal();
  const float start[3] = {0.0f, 1.0f, 2.0f};
  ASSERT_EQ(f.flight.schedule(g.view, groups.view(), w.tour, start, params()), Status::kOk);
  const float end = f.flight.end_env_steps();
  EXPECT_FLOAT_EQ(end, 800.0f);
  const uint32_t horizon = InspectionFlight::horizon_env_steps(3);
  EXPECT_EQ(horizon, 364u);  // 2 x 104 + 160 - 4
  float here[6] = {0.0f, 1.1f, 2.0f, 0.3f, 0.0f, 0.0f};
  PlanRequest request;
  FlightWindow window;
  uint32_t windows = 0;
  test::AllocCounter counter;
  for (float t0 = 0.0f; !f.flight.done(t0); t0 += 104.0f) {
    ASSERT_EQ(f.flight.window(t0, here, &request, &window), Status::kOk);
    ++windows;
    const Span<const Waypoint> wp = window.waypoints;
    ASSERT_GE(wp.size(), 2u);
    EXPECT_EQ(wp[0].time_env_steps, 0.0f);
    for (int d = 0; d < 6; ++d) EXPECT_EQ(wp[0].state[d], here[d]);
    for (size_t i = 1; i + 1 < wp.size(); ++i) EXPECT_FLOAT_EQ(wp[i].time_env_steps, 8.0f * i);
    EXPECT_FLOAT_EQ(wp[wp.size() - 1].time_env_steps, window.end_env_steps - t0);
    for (int d = 0; d < 6; ++d) EXPECT_EQ(request.start[d], here[d]);
    for (int d = 0; d < 6; ++d) EXPECT_EQ(request.goal[d], wp[wp.size() - 1].state[d]);
    if (window.last) {
      EXPECT_EQ(request.segments, 0u) << "the planner sizes the last window";
      EXPECT_FLOAT_EQ(window.end_env_steps, end);
      EXPECT_GE(t0 + static_cast<float>(horizon), end);
    } else {
      EXPECT_EQ(request.segments, 3u);
      EXPECT_FLOAT_EQ(window.end_env_steps, t0 + static_cast<float>(horizon));
      EXPECT_EQ(wp.size(), 2u + (horizon - 1) / 8);
    }
    f.flight.state_at(t0 + 104.0f, here);  // as if the drone flew the tour exactly
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(windows, 8u);  // t0 = 0, 104, ..., 728
  EXPECT_TRUE(window.last);
}

float speed_of(const float* state) {
  return sqrtf(state[3] * state[3] + state[4] * state[4] + state[5] * state[5]);
}

// Samples the profiled tour every env step: the reference never accelerates harder than the
// profile allows (along the path; a corner's turn within corner_speed_change_mps), stays on
// the polyline's segments, its velocity matches its own motion, and it ends at rest.
void expect_flyable(const InspectionFlight& flight, const FlightParams& p) {
  const float dt = p.env_step_s;
  float before[6], now[6];
  flight.state_at(0.0f, before);
  EXPECT_EQ(speed_of(before), 0.0f) << "starts at rest";
  float max_speed = 0.0f;
  for (float t = 1.0f; t <= flight.end_env_steps() + 1.0f; t += 1.0f) {
    flight.state_at(t, now);
    float dv_sq = 0.0f;
    for (int d = 0; d < 3; ++d) dv_sq += (now[3 + d] - before[3 + d]) * (now[3 + d] - before[3 + d]);
    EXPECT_LE(sqrtf(dv_sq), p.max_accel_mps2 * dt + p.corner_speed_change_mps + 1e-4f) << "t " << t;
    const float speed = speed_of(now);
    max_speed = fmaxf(max_speed, speed);
    EXPECT_LE(speed, p.max_speed_mps + 1e-4f) << "t " << t;
    // The reference's step is its mean velocity over the step (within the accel's curvature).
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR((now[d] - before[d]) / dt, 0.5f * (now[3 + d] + before[3 + d]),
                  0.5f * p.corner_speed_change_mps + 1e-3f)
          << "t " << t << " dim " << d;
    }
    memcpy(before, now, sizeof before);
  }
  EXPECT_EQ(speed_of(now), 0.0f) << "ends at rest";
  EXPECT_GT(max_speed, 0.5f * p.max_speed_mps) << "and flies in between";
}

TEST(InspectionFlight, TheSpeedProfileIsFlyableAndRestsAtEveryDwell) {
  const LineGraph g(12);
  Groups groups;
  groups.add({4});
  groups.add({9});
  const Walk w(12);  // out along x and back: a U-turn at vertex 11
  Flight f;
  ASSERT_EQ(f.configure(64, 4), Status::kOk);
  f.arena.seal();
  const float start[3] = {-1.0f, 1.0f, 2.0f};
  const FlightParams p = profiled();
  test::AllocCounter counter;
  ASSERT_EQ(f.flight.schedule(g.view, groups.view(), w.tour, start, p), Status::kOk);
  EXPECT_EQ(counter.allocations(), 0u);
  const Span<const Waypoint> t = f.flight.timed();
  ASSERT_EQ(t.size(), 1u + 23u + 2u);
  for (size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i].time_env_steps, t[i - 1].time_env_steps);
  // Slower than the nominal schedule: it starts and stops at rest and caps the cruise.
  FlightParams nominal = p;
  nominal.max_accel_mps2 = 0.0f;
  FlightLimits limits;
  limits.max_walk_vertices = 64;
  limits.max_groups = 4;
  std::vector<uint8_t> nominal_buffer(InspectionFlight::arena_bytes(limits));
  Arena nominal_arena(nominal_buffer.data(), nominal_buffer.size());
  InspectionFlight nominal_flight;
  ASSERT_EQ(nominal_flight.configure(limits, nominal_arena), Status::kOk);
  ASSERT_EQ(nominal_flight.schedule(g.view, groups.view(), w.tour, start, nominal), Status::kOk);
  EXPECT_GT(f.flight.end_env_steps(), nominal_flight.end_env_steps());
  // Every point is passed at its time, on its position; each dwell is held at rest.
  float s[6];
  uint32_t holds = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    f.flight.state_at(t[i].time_env_steps, s);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(s[d], t[i].state[d], 1e-4f) << "point " << i;
    if (t[i].state[0] == t[i - 1].state[0]) {  // a dwell: the same vertex repeated
      ++holds;
      EXPECT_FLOAT_EQ(t[i].time_env_steps - t[i - 1].time_env_steps, 20.0f);
      f.flight.state_at(t[i - 1].time_env_steps + 10.0f, s);
      EXPECT_EQ(speed_of(s), 0.0f);
      EXPECT_EQ(speed_of(t[i - 1].state), 0.0f) << "arrives at rest";
      EXPECT_FLOAT_EQ(s[0], t[i].state[0]);
    }
    EXPECT_EQ(s[1], 1.0f);  // on the line
    EXPECT_EQ(s[2], 2.0f);
  }
  EXPECT_EQ(holds, 2u);
  // The U-turn at vertex 11 (point 14: the start, vertices 0-11 and the two dwells): reversing
  // the velocity (|dir change| 2) allows half the corner's change.
  EXPECT_EQ(t[14].state[0], 11.0f);
  EXPECT_GT(speed_of(t[14].state), 0.0f);
  EXPECT_LE(speed_of(t[14].state), 0.5f * p.corner_speed_change_mps + 1e-5f);
  expect_flyable(f.flight, p);
  EXPECT_NEAR(f.flight.remaining_m(0.0f), 1.0f + 22.0f, 1e-3f);
  EXPECT_NEAR(f.flight.remaining_m(f.flight.end_env_steps()), 0.0f, 1e-4f);
}

TEST(InspectionFlight, TheSpeedProfileSlowsThroughACornerOnly) {
  // An L: 6 m along x, a right angle, 6 m along y, vertices 1 m apart.
  std::vector<std::array<float, 3>> points;
  for (int i = 0; i <= 6; ++i) points.push_back({static_cast<float>(i), 0.0f, 2.0f});
  for (int j = 1; j <= 6; ++j) points.push_back({6.0f, static_cast<float>(j), 2.0f});
  const PathGraph g(points);
  std::vector<uint32_t> walk;
  std::vector<float> cost;
  for (uint32_t v = 0; v < points.size(); ++v) {
    walk.push_back(v);
    cost.push_back(static_cast<float>(v));
  }
  TourResult tour;
  tour.walk = Span<const uint32_t>(walk.data(), walk.size());
  tour.cumulative_cost = Span<const float>(cost.data(), cost.size());
  Groups groups;
  groups.add({12});  // covered at the end only
  Flight f;
  ASSERT_EQ(f.configure(32, 2), Status::kOk);
  const float start[3] = {0.0f, 0.0f, 2.0f};
  FlightParams p = profiled();
  p.dwell_env_steps = 0;
  ASSERT_EQ(f.flight.schedule(g.view, groups.view(), tour, start, p), Status::kOk);
  const Span<const Waypoint> t = f.flight.timed();
  ASSERT_EQ(t.size(), 13u);  // the start coincides with vertex 0: skipped as a zero-time repeat
  const float corner = p.corner_speed_change_mps / sqrtf(2.0f);
  EXPECT_EQ(t[6].state[0], 6.0f);
  EXPECT_EQ(t[6].state[1], 0.0f);
  EXPECT_NEAR(speed_of(t[6].state), corner, 1e-5f);
  EXPECT_NEAR(speed_of(t[3].state), p.max_speed_mps, 1e-5f) << "cruise on the straight between";
  expect_flyable(f.flight, p);
}

uint64_t flight_hash(uint32_t dwell, FlightParams p) {
  const LineGraph g(30);
  Groups groups;
  groups.add({7});
  groups.add({12, 13});
  groups.add({29});
  const Walk w(30);
  Flight f;
  EXPECT_EQ(f.configure(64, 4), Status::kOk);
  p.dwell_env_steps = dwell;
  const float start[3] = {0.5f, 0.25f, 2.5f};
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), w.tour, start, p), Status::kOk);
  const Span<const Waypoint> t = f.flight.timed();
  uint64_t h = fnv1a64(t.data(), t.size() * sizeof(Waypoint));
  const float here[6] = {1.0f, 1.0f, 2.0f, 0.0f, 0.0f, 0.0f};
  PlanRequest request;
  FlightWindow window;
  for (float t0 = 0.0f; !f.flight.done(t0); t0 += 104.0f) {
    EXPECT_EQ(f.flight.window(t0, here, &request, &window), Status::kOk);
    h = fnv1a64(window.waypoints.data(), window.waypoints.size() * sizeof(Waypoint), h);
    h = fnv1a64(&request.segments, sizeof(request.segments), h);
  }
  return h;
}

TEST(InspectionFlight, DeterministicByHash) {
  const uint64_t a = flight_hash(20, params());
  EXPECT_EQ(a, flight_hash(20, params()));
  EXPECT_NE(a, flight_hash(10, params())) << "the hash sees the schedule";
  const uint64_t b = flight_hash(20, profiled());
  EXPECT_EQ(b, flight_hash(20, profiled()));
  EXPECT_NE(a, b) << "the hash sees the speed profile";
}

TEST(InspectionFlight, RefusesBadInput) {
  LineGraph g(6);
  Groups groups;
  groups.add({2});
  const Walk w(6);
  Flight f;
  const float start[3] = {0.0f, 1.0f, 2.0f};
  const float here[6] = {};
  PlanRequest request;
  FlightWindow window;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), w.tour, start, params()), Status::kNotConfigured);
  EXPECT_EQ(f.flight.configure(FlightLimits{}, f.arena), Status::kInvalidArgument);
  ASSERT_EQ(f.configure(8, 1), Status::kOk);
  EXPECT_EQ(f.flight.window(0.0f, here, &request, &window), Status::kNotConfigured) << "no schedule yet";
  EXPECT_TRUE(f.flight.done(0.0f));
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), w.tour, start, params()), Status::kCapacityExceeded)
      << "11 walk vertices above the limit of 8";
  Walk short_walk(4);
  ASSERT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, params()), Status::kOk);
  const float nan_start[3] = {NAN, 0.0f, 0.0f};
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, nan_start, params()),
            Status::kInvalidArgument);
  EXPECT_TRUE(f.flight.done(0.0f)) << "a refused schedule leaves none";
  FlightParams bad = params();
  bad.pace_env_steps_per_tdr = 0.0f;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  bad = profiled();
  bad.max_accel_mps2 = NAN;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  bad.max_accel_mps2 = -1.0f;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  bad = profiled();
  bad.corner_speed_change_mps = 0.0f;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  bad = profiled();
  bad.max_speed_mps = INFINITY;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  bad = params();
  bad.window_segments = 4;  // above the limits' 3
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  bad = params();
  bad.waypoint_interval_env_steps = 4;  // below the limits' 8: windows would not fit
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, bad), Status::kInvalidArgument);
  short_walk.walk[1] = 99;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, params()),
            Status::kInvalidArgument);
  short_walk.walk[1] = 1;
  for (float bad_cost : {NAN, INFINITY, -1.0f, 0.5f}) {  // 0.5: before cost[1] = 1, a step back
    short_walk.cost[2] = bad_cost;
    EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, profiled()),
              Status::kInvalidArgument)
        << "cumulative cost " << bad_cost;
  }
  short_walk.cost[2] = 2.0f;
  g.view.state_dim = 4;
  EXPECT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, params()),
            Status::kInvalidArgument);
  g.view.state_dim = 6;
  ASSERT_EQ(f.flight.schedule(g.view, groups.view(), short_walk.tour, start, params()), Status::kOk);
  const float nan_here[6] = {0.0f, NAN, 0.0f, 0.0f, 0.0f, 0.0f};
  EXPECT_EQ(f.flight.window(0.0f, nan_here, &request, &window), Status::kInvalidArgument);
  EXPECT_EQ(f.flight.window(NAN, here, &request, &window), Status::kInvalidArgument);
}

TEST(SetpointVelocity, TheTrapezoidalMeanRampsAVelocityStepAndKeepsARampAsItIs) {
  int calls = 0;
  // A velocity step at k = 0 along x (0 before, 1 m/s from step 0 on); y a ramp (k m/s); z constant.
  const auto step = [&calls](int64_t k, float* v) {
    ++calls;
    v[0] = k >= 0 ? 1.0f : 0.0f;
    v[1] = static_cast<float>(k);
    v[2] = -2.0f;
  };
  float v[3];
  averaged_step_velocity(step, int64_t{0}, 4, v);  // k - 2 .. k + 2, the ends at half weight
  EXPECT_FLOAT_EQ(v[0], (0.5f * 0 + 0 + 1 + 1 + 0.5f * 1) / 4);
  EXPECT_FLOAT_EQ(v[1], 0.0f) << "a linear velocity is its own centred mean";
  EXPECT_FLOAT_EQ(v[2], -2.0f);
  EXPECT_EQ(calls, 5);
  averaged_step_velocity(step, int64_t{-3}, 4, v);
  EXPECT_FLOAT_EQ(v[0], 0.0f) << "the window ends before the step";
  EXPECT_FLOAT_EQ(v[1], -3.0f);
  calls = 0;
  for (uint32_t window : {0u, 1u}) {
    averaged_step_velocity(step, int64_t{-1}, window, v);
    EXPECT_FLOAT_EQ(v[0], 0.0f) << "window " << window << ": the step's own velocity";
    EXPECT_FLOAT_EQ(v[1], -1.0f);
  }
  EXPECT_EQ(calls, 2);
  calls = 0;
  averaged_step_velocity(step, int64_t{100}, 1000000, v);
  EXPECT_EQ(calls, static_cast<int>(kMaxVelocityWindowEnvSteps) + 1) << "the window is capped";
  EXPECT_FLOAT_EQ(v[1], 100.0f);
  // A float index reads the reference between steps: the same rule.
  const auto smooth = [](float t, float* out) { out[0] = t, out[1] = 0.0f, out[2] = 0.0f; };
  averaged_step_velocity(smooth, 2.5f, 6, v);
  EXPECT_FLOAT_EQ(v[0], 2.5f);
}

TEST(ViewpointCoverage, APoiCountsOnceTheDroneComesWithinTheRadiusOfOneOfItsViewpoints) {
  const LineGraph g(10);
  Groups groups;
  groups.add({2, 8});
  groups.add({5});
  groups.add({});  // no viewpoint: never covered
  alignas(16) static uint8_t buffer[256];
  Arena arena(buffer, sizeof buffer);
  ViewpointCoverage coverage;
  ASSERT_EQ(coverage.configure(3, arena), Status::kOk);
  arena.seal();
  EXPECT_EQ(coverage.reset(g.view, groups.view(), 0.0f), Status::kInvalidArgument);
  ASSERT_EQ(coverage.reset(g.view, groups.view(), 0.5f), Status::kOk);
  test::AllocCounter counter;
  const float far[3] = {8.0f, 1.6f, 2.0f};  // 0.6 m from vertex 8
  EXPECT_EQ(coverage.observe(far), 0u);
  const float near8[3] = {8.0f, 1.4f, 2.0f};
  EXPECT_EQ(coverage.observe(near8), 1u);
  EXPECT_EQ(coverage.observe(near8), 0u) << "counted once";
  const float at5[3] = {5.2f, 1.0f, 2.1f};
  EXPECT_EQ(coverage.observe(at5), 1u);
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(coverage.covered(), 2u);
  EXPECT_EQ(coverage.total(), 3u);
  EXPECT_TRUE(coverage.is_covered(0));
  EXPECT_FALSE(coverage.is_covered(2));
  ASSERT_EQ(coverage.reset(g.view, groups.view(), 0.5f), Status::kOk);
  EXPECT_EQ(coverage.covered(), 0u);
  Groups many;
  for (int i = 0; i < 4; ++i) many.add({1});
  EXPECT_EQ(coverage.reset(g.view, many.view(), 0.5f), Status::kCapacityExceeded);
}

}  // namespace
}  // namespace xd::planners
