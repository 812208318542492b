// Frames for the DBC check against candied (dbc_interop.js): one encoded frame of every message
// kind, for vehicles 0 and 5 (heartbeats: nodes 1, 2 and 8), as JSON lines
//   {"id": .., "len": .., "fd": 0|1, "payload": [..], "inputs": {signal: physical, ..}}
// where "inputs" are the values the encoder was given (counter and CRC excluded), so the check
// is the encoder's input -> our wire bytes -> an independent DBC parser's decoding of them.
#include <stdio.h>

#include <string>
#include <utility>
#include <vector>

#include "xd/hal/can_protocol.h"

using namespace xd::hal::can;

namespace {

using Inputs = std::vector<std::pair<const char*, double>>;

void print(const Message& m, uint8_t counter, const Inputs& inputs) {
  xd::hal::CanFrame f;
  if (encode(m, counter, &f) != xd::Status::kOk) {
    fprintf(stderr, "can_vectors: encode refused kind %d\n", static_cast<int>(m.kind));
    return;
  }
  printf("{\"id\": %u, \"len\": %u, \"fd\": %d, \"payload\": [", f.id, f.len, f.is_fd() ? 1 : 0);
  for (uint8_t i = 0; i < f.len; ++i) printf("%s%u", i == 0 ? "" : ", ", f.data[i]);
  printf("], \"inputs\": {");
  for (size_t i = 0; i < inputs.size(); ++i)
    printf("%s\"%s\": %.17g", i == 0 ? "" : ", ", inputs[i].first, inputs[i].second);
  printf("}}\n");
}

}  // namespace

int main() {
  for (const uint8_t v : {uint8_t{0}, uint8_t{5}}) {
    const float s = v == 0 ? 1.0f : -0.5f;  // different values per vehicle
    Message m;
    m = Message(MissionCommand{MissionCommandCode::kSetGoal, 7, 28.0f * s, 8.5f});
    m.vehicle = v;
    print(m, 1, {{"command", 1}, {"mission_id", 7}, {"goal_x_m", 28.0 * s}, {"goal_y_m", 8.5}});
    m = Message(VehicleState{12.5f * s, -3.25f, 1.5f * s, -0.74f});
    m.vehicle = v;
    print(m, 2, {{"x_m", 12.5 * s}, {"y_m", -3.25}, {"vx_mps", 1.5 * s}, {"vy_mps", -0.74}});
    m = Message(Setpoint{-7.5f, 40.0f * s, 0.2f, -2.5f * s});
    m.vehicle = v;
    print(m, 3, {{"sp_x_m", -7.5}, {"sp_y_m", 40.0 * s}, {"sp_vx_mps", 0.2}, {"sp_vy_mps", -2.5 * s}});
    TrajectoryChunk chunk;
    chunk.plan_id = 9;
    chunk.start_index = 28;
    chunk.point_count = 2;
    chunk.point_dt_ms = 100;
    chunk.x_m[0] = 1.0f * s, chunk.y_m[0] = 2.0f, chunk.x_m[1] = -3.5f, chunk.y_m[1] = 4.25f * s;
    m = Message(chunk);
    m.vehicle = v;
    Inputs chunk_inputs = {{"plan_id", 9},  {"start_index", 28}, {"point_count", 2},   {"p0_x_m", 1.0 * s},
                           {"p0_y_m", 2.0}, {"p1_x_m", -3.5},    {"p1_y_m", 4.25 * s}, {"point_dt_ms", 100}};
    static const char* const kUnused[] = {"p2_x_m",  "p2_y_m",  "p3_x_m",  "p3_y_m",  "p4_x_m",  "p4_y_m",
                                          "p5_x_m",  "p5_y_m",  "p6_x_m",  "p6_y_m",  "p7_x_m",  "p7_y_m",
                                          "p8_x_m",  "p8_y_m",  "p9_x_m",  "p9_y_m",  "p10_x_m", "p10_y_m",
                                          "p11_x_m", "p11_y_m", "p12_x_m", "p12_y_m", "p13_x_m", "p13_y_m"};
    for (const char* name : kUnused) chunk_inputs.push_back({name, 0.0});  // slots past point_count: zero
    print(m, 4, chunk_inputs);
    m = Message(PlanStatus{PlanState::kSafeStop, 7, PlanReason::kStateStale, 42, 123.45f});
    m.vehicle = v;
    print(m, 5,
          {{"state", 5},
           {"mission_id", 7},
           {"reason", 2},
           {"progress_pct", 42},
           {"distance_to_goal_m", 123.45}});
    m = Message(
        DroneState{1.234f * s, -0.5f, 9.999f, 4.5f, -5.0f * s, 0.001f, 0xA1B2C3D4u, kDroneFlagContact});
    m.vehicle = v;
    print(m, 6,
          {{"x_m", 1.234 * s},
           {"y_m", -0.5},
           {"z_m", 9.999},
           {"vx_mps", 4.5},
           {"vy_mps", -5.0 * s},
           {"vz_mps", 0.001},
           {"sample_us", 2712847316.0},
           {"flags", 2}});
    m = Message(DroneSetpoint{5.0f, 5.0f * s, 2.0f, -1.0f, 0.0f, 0.25f * s});
    m.vehicle = v;
    print(m, 7,
          {{"sp_x_m", 5.0},
           {"sp_y_m", 5.0 * s},
           {"sp_z_m", 2.0},
           {"sp_vx_mps", -1.0},
           {"sp_vy_mps", 0.0},
           {"sp_vz_mps", 0.25 * s},
           {"reserved", 0}});
    m = Message(CarState{12.5f * s, -0.25f, -3.1416f * s, -0.8f, 0.4636f * s, 4660, kCarFlagContact});
    m.vehicle = v;
    print(m, 8,
          {{"x_m", 12.5 * s},
           {"y_m", -0.25},
           {"heading_rad", -3.1416 * s},
           {"speed_mps", -0.8},
           {"steer_rad", 0.4636 * s},
           {"contact_steps", 4660},
           {"flags", 2}});
    m = Message(CarSetpoint{1.5f * s, -0.25f, kCarSetpointFlagStop});
    m.vehicle = v;
    print(m, 9, {{"sp_speed_mps", 1.5 * s}, {"sp_steer_rad", -0.25}, {"flags", 1}, {"reserved", 0}});
  }
  for (const uint8_t node : {kNodePlanner, kNodeVehicle, vehicle_node_id(5)}) {
    Heartbeat hb;
    hb.node_id = node;
    hb.node_state = NodeState::kOperational;
    hb.health_flags = 0x21;
    hb.uptime_ms = 123456789u;
    print(Message(hb), 10, {{"node_state", 1}, {"health_flags", 33}, {"uptime_ms", 123456789}});
  }
  return 0;
}
