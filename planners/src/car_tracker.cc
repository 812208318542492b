#include "xd/planners/car_tracker.h"

#include "numeric.h"

namespace xd::planners {
namespace {

// A plan state whose step along its heading is shorter (0.01 m/s at 0.1 s per state) is at rest:
// it takes the gear it arrived with.
constexpr float kMovingStep_m = 1e-3f;
constexpr uint32_t kMaxSearchWindow = 1000;

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

// atan by three half-angle reductions, atan(x) = 2 atan(x / (1 + sqrt(1 + x^2))), to
// |x| < tan(pi/16), then the odd series to x^15 (error < 1e-12). IEEE operations only.
double det_atan(double x) {
  for (int k = 0; k < 3; ++k) x = x / (1.0 + det_sqrt(1.0 + x * x));
  const double x2 = x * x;
  double term = x, sum = 0.0;
  for (int n = 1; n <= 15; n += 2) {
    sum += term / n;
    term *= -x2;
  }
  return 8.0 * sum;
}

struct Xy {
  double x = 0.0, y = 0.0;
};

Xy position(const float* s) { return {s[kCarX], s[kCarY]}; }
double dist(Xy a, Xy b) { return det_sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y)); }

// The heading as a unit vector; `fallback` when the state's (cos, sin) is degenerate (a
// learned plan need not keep it unit length).
Xy heading(const float* s, Xy fallback) {
  const double c = s[kCarCos], n = det_sqrt(c * c + static_cast<double>(s[kCarSin]) * s[kCarSin]);
  if (!(n > 1e-6)) return fallback;
  return {c / n, s[kCarSin] / n};
}

}  // namespace

float plan_motion_m(const Plan& plan, uint32_t i) {
  if (plan.steps < 2 || plan.state_dim < kCarStateDim) return 0.0f;
  if (i >= plan.steps) i = plan.steps - 1;
  const uint32_t a = i + 1 < plan.steps ? i : i - 1;  // the last state: the step into it
  const float* s0 = plan.state(a);
  const float* s1 = plan.state(a + 1);
  const Xy h = heading(plan.state(i), Xy{0.0, 0.0});
  return static_cast<float>((s1[kCarX] - s0[kCarX]) * h.x + (s1[kCarY] - s0[kCarY]) * h.y);
}

int8_t plan_gear(const Plan& plan, uint32_t i, uint32_t search_window) {
  if (plan.steps == 0 || plan.state_dim < kCarStateDim) return 1;
  if (i >= plan.steps) i = plan.steps - 1;
  for (uint32_t n = 0; n <= search_window && n <= i; ++n) {
    const float d = plan_motion_m(plan, i - n);
    if (d > kMovingStep_m) return 1;
    if (d < -kMovingStep_m) return -1;
  }
  // At rest since the start: the gear it sets off in.
  for (uint32_t n = 1; n <= search_window && i + n < plan.steps; ++n) {
    const float d = plan_motion_m(plan, i + n);
    if (d > kMovingStep_m) return 1;
    if (d < -kMovingStep_m) return -1;
  }
  return 1;
}

bool check_car_tracker_params(const CarTrackerParams& p) {
  const CarModel& m = p.model;
  auto positive = [](float v) { return detail::is_finite(v) && v > 0.0f; };
  return positive(m.wheelbase_m) && positive(m.max_steer_rad) && m.max_steer_rad < 1.5707963f &&
         positive(m.max_accel_mps2) && positive(m.max_speed_mps) && positive(-m.min_speed_mps) &&
         positive(p.lookahead_min_m) && detail::is_finite(p.lookahead_s) && p.lookahead_s >= 0.0f &&
         detail::is_finite(p.position_gain_per_s) && p.position_gain_per_s >= 0.0f &&
         positive(p.accel_gain_per_s) && positive(p.plan_step_s) && detail::is_finite(p.cusp_tolerance_m) &&
         p.cusp_tolerance_m >= 0.0f && p.search_window >= 1 && p.search_window <= kMaxSearchWindow;
}

CarCommand brake_car(const float* car, const CarTrackerParams& params) {
  CarCommand cmd;
  const float v = car[kCarSpeed];
  cmd.gear = v < 0.0f ? -1 : 1;
  cmd.control.accel_mps2 =
      clampf(-params.accel_gain_per_s * v, -params.model.max_accel_mps2, params.model.max_accel_mps2);
  return cmd;
}

CarCommand track_car(const Plan& plan, uint32_t reference, const float* car, const CarTrackerParams& params,
                     uint32_t* entered) {
  if (plan.steps == 0 || plan.state_dim < kCarStateDim) return brake_car(car, params);
  const uint32_t W = params.search_window;
  const uint32_t last = plan.steps - 1;
  uint32_t r = reference < last ? reference : last;
  int8_t g = plan_gear(plan, r, W);
  const Xy here = position(car);
  const Xy car_heading = heading(car, Xy{1.0, 0.0});

  // The cusp rule. A cusp cannot be told apart by position alone (the car leaves it over the
  // line it came in on), so the caller keeps the first state of the latest segment the car
  // entered: a later segment is entered once the car is within cusp_tolerance_m of its cusp,
  // measured along the previous segment's direction of travel at its end.
  uint32_t start = r;
  for (int back = 0; back < 4; ++back) {
    start = r;
    while (start > 0 && r - start < W && plan_gear(plan, start - 1, W) == g) --start;
    if (start == 0 || r - start >= W || start <= *entered) break;
    const int8_t previous = static_cast<int8_t>(-g);
    const float* end_state = plan.state(start - 1);
    const Xy end_heading = heading(end_state, car_heading);
    const Xy cusp = position(plan.state(start));
    const double ahead = ((cusp.x - here.x) * end_heading.x + (cusp.y - here.y) * end_heading.y) * previous;
    if (ahead <= params.cusp_tolerance_m) {
      *entered = start;
      break;
    }
    r = start - 1;
    g = previous;
  }
  start = r;
  while (start > 0 && r - start < W && plan_gear(plan, start - 1, W) == g) --start;
  uint32_t end = r;
  while (end < last && end - r < W && plan_gear(plan, end + 1, W) == g) ++end;

  // Pure pursuit from the nearest state of the segment near the reference.
  const uint32_t lo = r - start > W ? r - W : start;
  uint32_t nearest = lo;
  double best = dist(here, position(plan.state(lo)));
  for (uint32_t j = lo + 1; j <= end && j <= r + W; ++j) {
    const double d = dist(here, position(plan.state(j)));
    if (d < best) {
      best = d;
      nearest = j;
    }
  }
  const double v_car = car[kCarSpeed];
  const double by_speed = params.lookahead_s * (v_car < 0.0 ? -v_car : v_car);
  const double lookahead = by_speed > params.lookahead_min_m ? by_speed : params.lookahead_min_m;
  uint32_t target = end;
  for (uint32_t j = nearest; j <= end; ++j) {
    if (dist(here, position(plan.state(j))) >= lookahead) {
      target = j;
      break;
    }
  }
  Xy point = position(plan.state(target));
  const double short_by = lookahead - dist(here, point);
  if (short_by > 0.0) {  // the segment ends closer than the lookahead: extend it along its heading
    const Xy h = heading(plan.state(target), car_heading);
    point.x += g * short_by * h.x;
    point.y += g * short_by * h.y;
  }
  const double dx = point.x - here.x, dy = point.y - here.y;
  const double lx = car_heading.x * dx + car_heading.y * dy;
  const double ly = -car_heading.y * dx + car_heading.x * dy;
  const double d2 = lx * lx + ly * ly;
  const double curvature = d2 > 1e-9 ? 2.0 * ly / d2 : 0.0;

  CarCommand cmd;
  cmd.gear = g;
  cmd.reference_index = r;
  cmd.target_index = target;
  cmd.curvature_per_m = static_cast<float>(curvature);
  const CarModel& m = params.model;
  cmd.control.steer_rad =
      clampf(static_cast<float>(det_atan(m.wheelbase_m * curvature)), -m.max_steer_rad, m.max_steer_rad);

  // The speed loop: the reference's speed plus the lag behind it along the direction of travel.
  const float* ref = plan.state(r);
  const Xy h = heading(ref, car_heading);
  const Xy at = position(ref);
  const double lag = ((at.x - here.x) * h.x + (at.y - here.y) * h.y) * g;
  // The reference's speed from the plan's motion, not its v channel (a learned plan's v need not
  // agree with its positions).
  const double step_m = plan_motion_m(plan, r);
  const double v_ref = (step_m < 0.0 ? -step_m : step_m) / params.plan_step_s;
  const float limit = g > 0 ? m.max_speed_mps : -m.min_speed_mps;
  const float speed = clampf(static_cast<float>(v_ref + params.position_gain_per_s * lag), 0.0f, limit);
  cmd.target_speed_mps = g * speed;
  cmd.control.accel_mps2 = clampf(params.accel_gain_per_s * (cmd.target_speed_mps - car[kCarSpeed]),
                                  -m.max_accel_mps2, m.max_accel_mps2);
  return cmd;
}

}  // namespace xd::planners
