#include "core_output.h"

#include <stdio.h>

namespace xd::targets {

using hal::can::kTrajectoryPointsPerChunk;

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

bool moving(hal::can::PlanState s) {
  return s == hal::can::PlanState::kPlanning || s == hal::can::PlanState::kExecuting;
}

hal::can::PlanReason stop_reason_of(hal::LinkHealth health) {
  return health == hal::LinkHealth::kStateStale ? hal::can::PlanReason::kStateStale
                                                : hal::can::PlanReason::kLinkLost;
}

hal::can::NodeState node_state_of(hal::can::PlanState state) {
  return state == hal::can::PlanState::kSafeStop ? hal::can::NodeState::kSafeStop
                                                 : hal::can::NodeState::kOperational;
}

Status read_links(hal::VehicleLink* link, hal::Vehicle* vehicle, uint64_t now_us) {
  Status status = link->read(now_us);
  if (vehicle != link) {
    const Status vehicle_status = vehicle->read(now_us);
    if (status == Status::kOk) status = vehicle_status;
  }
  return status;
}

void health_change_detail(hal::LinkHealth now, hal::LinkHealth before, char* out, size_t out_bytes) {
  snprintf(out, out_bytes, "health=%s from=%s", hal::link_health_name(now), hal::link_health_name(before));
}

hal::can::Setpoint follow_setpoint(const planners::FollowSetpoint& due) {
  hal::can::Setpoint sp;
  sp.x_m = clampf(due.position[0], -60.0f, 60.0f);
  sp.y_m = clampf(due.position[1], -60.0f, 60.0f);
  sp.vx_mps = due.velocity_per_s[0];
  sp.vy_mps = due.velocity_per_s[1];
  return sp;
}

hal::can::Setpoint hold_setpoint(const float* xy) {
  hal::can::Setpoint sp;
  sp.x_m = clampf(xy[0], -60.0f, 60.0f);
  sp.y_m = clampf(xy[1], -60.0f, 60.0f);
  return sp;
}

uint32_t chunk_count(uint32_t steps) {
  const uint32_t chunks = (steps + kTrajectoryPointsPerChunk - 1) / kTrajectoryPointsPerChunk;
  return chunks > 65535u / kTrajectoryPointsPerChunk ? 65535u / kTrajectoryPointsPerChunk : chunks;
}

hal::can::TrajectoryChunk plan_chunk(const planners::Plan& plan, uint8_t plan_id, uint32_t index) {
  hal::can::TrajectoryChunk chunk;
  chunk.plan_id = plan_id;
  const uint32_t first = index * kTrajectoryPointsPerChunk;
  chunk.start_index = static_cast<uint16_t>(first);
  const uint32_t left = plan.steps - first;
  chunk.point_count =
      static_cast<uint8_t>(left < kTrajectoryPointsPerChunk ? left : kTrajectoryPointsPerChunk);
  chunk.point_dt_ms = 100;
  for (uint32_t k = 0; k < chunk.point_count; ++k) {
    chunk.x_m[k] = clampf(plan.state(first + k)[0], -60.0f, 60.0f);
    chunk.y_m[k] = clampf(plan.state(first + k)[1], -60.0f, 60.0f);
  }
  return chunk;
}

}  // namespace xd::targets
