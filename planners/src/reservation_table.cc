#include "xd/planners/reservation_table.h"

#include "numeric.h"

namespace xd::planners {

float closest_approach_sq(float a0x, float a0y, float a1x, float a1y, float b0x, float b0y, float b1x, float b1y) {
  // Relative position r(s) = r0 + s (r1 - r0); minimise |r(s)|^2 over s in [0, 1].
  const float r0x = a0x - b0x, r0y = a0y - b0y;
  const float dx = (a1x - b1x) - r0x, dy = (a1y - b1y) - r0y;
  const float dd = dx * dx + dy * dy;
  float s = dd > 0.0f ? -(r0x * dx + r0y * dy) / dd : 0.0f;
  s = s < 0.0f ? 0.0f : (s > 1.0f ? 1.0f : s);
  const float cx = r0x + s * dx, cy = r0y + s * dy;
  return cx * cx + cy * cy;
}

size_t ReservationTable::arena_bytes(uint32_t max_agents, uint32_t max_horizon_quanta) {
  return size_t{max_agents} * (size_t{max_horizon_quanta} + 1) * sizeof(ReservedSample) + 16;
}

Status ReservationTable::configure(Arena& arena, uint32_t max_agents, uint32_t max_horizon_quanta) {
  if (max_agents == 0 || max_horizon_quanta == 0 || max_horizon_quanta >= UINT32_MAX / 2) {
    return Status::kInvalidArgument;
  }
  XD_RETURN_IF_ERROR(arena.persistent_array(size_t{max_agents} * (size_t{max_horizon_quanta} + 1), &samples_));
  max_agents_ = max_agents;
  stride_ = max_horizon_quanta + 1;
  agents_ = 0;
  horizon_ = max_horizon_quanta;
  delta_m_ = 1.0f;
  delta_sq_ = 1.0f;
  return Status::kOk;
}

Status ReservationTable::reset(uint32_t horizon_quanta, float delta_m) {
  agents_ = 0;
  if (horizon_quanta == 0 || horizon_quanta + 1 > stride_ || !(delta_m > 0.0f) || !detail::is_finite(delta_m)) {
    return Status::kInvalidArgument;
  }
  horizon_ = horizon_quanta;
  delta_m_ = delta_m;
  delta_sq_ = delta_m * delta_m;
  return Status::kOk;
}

Status ReservationTable::reserve(Span<const ReservedSample> samples) {
  if (samples.empty() || samples.size() > size_t{horizon_} + 1) return Status::kInvalidArgument;
  for (const ReservedSample& s : samples) {
    if (!detail::is_finite(s.x) || !detail::is_finite(s.y)) return Status::kInvalidArgument;
  }
  if (agents_ >= max_agents_) return Status::kCapacityExceeded;
  ReservedSample* row = samples_.data() + size_t{agents_} * stride_;
  for (size_t t = 0; t < samples.size(); ++t) row[t] = samples[t];
  ReservedSample parked = samples[samples.size() - 1];
  parked.from = parked.to;  // parked: no more motion
  row[samples.size() - 1] = parked;
  for (size_t t = samples.size(); t <= horizon_; ++t) row[t] = parked;
  ++agents_;
  return Status::kOk;
}

bool ReservationTable::segment_free(float ax, float ay, float bx, float by, uint32_t t) const {
  if (t + 1 > horizon_) return false;
  for (uint32_t a = 0; a < agents_; ++a) {
    const ReservedSample& p = sample(a, t);
    const ReservedSample& q = sample(a, t + 1);
    if (closest_approach_sq(ax, ay, bx, by, p.x, p.y, q.x, q.y) < delta_sq_) return false;
  }
  return true;
}

bool ReservationTable::swap_conflict(uint32_t from, uint32_t to, uint32_t t_begin, uint32_t t_end) const {
  if (from == to) return false;
  if (t_end > horizon_) t_end = horizon_;
  for (uint32_t a = 0; a < agents_; ++a) {
    for (uint32_t t = t_begin; t < t_end; ++t) {
      const ReservedSample& s = sample(a, t);
      if (s.from == to && s.to == from) return true;
    }
  }
  return false;
}

int32_t ReservationTable::last_time_near(float x, float y) const {
  // Per quantum, the closest approach of the reserved motion to the point: a pass between two
  // samples counts, not only the samples themselves.
  int32_t last = -1;
  for (uint32_t a = 0; a < agents_; ++a) {
    for (uint32_t t = horizon_; t-- > 0;) {
      if (static_cast<int32_t>(t + 1) <= last) break;
      const ReservedSample& p = sample(a, t);
      const ReservedSample& q = sample(a, t + 1);
      if (closest_approach_sq(x, y, x, y, p.x, p.y, q.x, q.y) < delta_sq_) {
        last = static_cast<int32_t>(t + 1);
        break;
      }
    }
  }
  return last;
}

}  // namespace xd::planners
