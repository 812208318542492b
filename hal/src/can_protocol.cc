#include "xd/hal/can_protocol.h"

#include <string.h>

#include "xd/rtcore/finite.h"

namespace xd::hal::can {
namespace {

// ---- the signal table -----------------------------------------------------------------------
// Each table ends with the two integrity signals (counter, crc): the codec relies on that.
constexpr int64_t kU8Max = 255;
constexpr int64_t kU16Max = 65535;

#define XD_POS(name, bit) {name, bit, 16, true, kPositionScale_m, -kPositionRawLimit, kPositionRawLimit, "m"}
#define XD_VEL(name, bit) {name, bit, 8, true, kVelocityScale_mps, -kVelocityRawLimit, kVelocityRawLimit, "m/s"}
#define XD_U8(name, bit, lo, hi, unit) {name, bit, 8, false, 1.0f, lo, hi, unit}
#define XD_CLASSIC_TRAILER {"counter", 48, 8, false, 1.0f, 0, kU8Max, ""}, {"crc8", 56, 8, false, 1.0f, 0, kU8Max, ""}

const SignalSpec kMissionSignals[] = {
    XD_U8("command", 0, 1, 3, ""),
    XD_U8("mission_id", 8, 0, kU8Max, ""),
    XD_POS("goal_x_m", 16),
    XD_POS("goal_y_m", 32),
    XD_CLASSIC_TRAILER,
};

const SignalSpec kVehicleStateSignals[] = {
    XD_POS("x_m", 0), XD_POS("y_m", 16), XD_VEL("vx_mps", 32), XD_VEL("vy_mps", 40),
    XD_CLASSIC_TRAILER,
};

const SignalSpec kSetpointSignals[] = {
    XD_POS("sp_x_m", 0), XD_POS("sp_y_m", 16), XD_VEL("sp_vx_mps", 32), XD_VEL("sp_vy_mps", 40),
    XD_CLASSIC_TRAILER,
};

#define XD_POINT(i) XD_POS("p" #i "_x_m", 32 + 32 * (i)), XD_POS("p" #i "_y_m", 48 + 32 * (i))
const SignalSpec kChunkSignals[] = {
    XD_U8("plan_id", 0, 0, kU8Max, ""),
    {"start_index", 8, 16, false, 1.0f, 0, kU16Max, ""},
    XD_U8("point_count", 24, 1, kTrajectoryPointsPerChunk, ""),
    XD_POINT(0), XD_POINT(1), XD_POINT(2), XD_POINT(3), XD_POINT(4), XD_POINT(5), XD_POINT(6),
    XD_POINT(7), XD_POINT(8), XD_POINT(9), XD_POINT(10), XD_POINT(11), XD_POINT(12), XD_POINT(13),
    XD_U8("point_dt_ms", 480, 1, kU8Max, "ms"),
    {"counter", 488, 8, false, 1.0f, 0, kU8Max, ""},
    {"crc16", 496, 16, false, 1.0f, 0, kU16Max, ""},
};
#undef XD_POINT

const SignalSpec kPlanStatusSignals[] = {
    XD_U8("state", 0, 0, 5, ""),
    XD_U8("mission_id", 8, 0, kU8Max, ""),
    XD_U8("reason", 16, 0, 5, ""),
    XD_U8("progress_pct", 24, 0, 100, "%"),
    {"distance_to_goal_m", 32, 16, false, kDistanceScale_m, 0, kDistanceRawMax, "m"},
    XD_CLASSIC_TRAILER,
};

const SignalSpec kHeartbeatSignals[] = {
    XD_U8("node_state", 0, 0, 3, ""),
    XD_U8("health_flags", 8, 0, kU8Max, ""),
    {"uptime_ms", 16, 32, false, 1.0f, 0, 4294967295ll, "ms"},
    XD_CLASSIC_TRAILER,
};

// The drone pair: 16-bit fields at 1 mm and 1 mm/s, then the FD trailer (counter, CRC-16).
#define XD_DPOS(name, bit) \
  { name, bit, 16, true, kDronePositionScale_m, -kDronePositionRawLimit, kDronePositionRawLimit, "m" }
#define XD_DVEL(name, bit) \
  { name, bit, 16, true, kDroneVelocityScale_mps, -kDroneVelocityRawLimit, kDroneVelocityRawLimit, "m/s" }
#define XD_FD_TRAILER(bit) \
  {"counter", (bit), 8, false, 1.0f, 0, kU8Max, ""}, { "crc16", (bit) + 8, 16, false, 1.0f, 0, kU16Max, "" }

const SignalSpec kDroneStateSignals[] = {
    XD_DPOS("x_m", 0),
    XD_DPOS("y_m", 16),
    XD_DPOS("z_m", 32),
    XD_DVEL("vx_mps", 48),
    XD_DVEL("vy_mps", 64),
    XD_DVEL("vz_mps", 80),
    {"sample_us", 96, 32, false, 1.0f, 0, 4294967295ll, "us"},
    XD_U8("flags", 128, 0, kDroneFlagsMask, ""),
    XD_FD_TRAILER(136),
};

const SignalSpec kDroneSetpointSignals[] = {
    XD_DPOS("sp_x_m", 0),
    XD_DPOS("sp_y_m", 16),
    XD_DPOS("sp_z_m", 32),
    XD_DVEL("sp_vx_mps", 48),
    XD_DVEL("sp_vy_mps", 64),
    XD_DVEL("sp_vz_mps", 80),
    XD_U8("reserved", 96, 0, 0, ""),  // must be 0: a nonzero byte is out of range, not ignored
    XD_FD_TRAILER(104),
};

// The car pair: the planar position scale, angles at 0.1 mrad, speed at 1 mm/s.
#define XD_ANGLE(name, bit, limit) \
  { name, bit, 16, true, kCarAngleScale_rad, -(limit), (limit), "rad" }
#define XD_CSPEED(name, bit) \
  { name, bit, 16, true, kCarSpeedScale_mps, -kCarSpeedRawLimit, kCarSpeedRawLimit, "m/s" }

const SignalSpec kCarStateSignals[] = {
    XD_POS("x_m", 0),
    XD_POS("y_m", 16),
    XD_ANGLE("heading_rad", 32, kCarHeadingRawLimit),
    XD_CSPEED("speed_mps", 48),
    XD_ANGLE("steer_rad", 64, kCarSteerRawLimit),
    {"contact_steps", 80, 16, false, 1.0f, 0, kU16Max, ""},
    XD_U8("flags", 96, 0, kCarFlagsMask, ""),
    XD_FD_TRAILER(104),
};

const SignalSpec kCarSetpointSignals[] = {
    XD_CSPEED("sp_speed_mps", 0),
    XD_ANGLE("sp_steer_rad", 16, kCarSteerRawLimit),
    XD_U8("flags", 32, 0, kCarSetpointFlagsMask, ""),
    XD_U8("reserved", 40, 0, 0, ""),  // must be 0, as DroneSetpoint's
    XD_CLASSIC_TRAILER,
};

#undef XD_ANGLE
#undef XD_CSPEED
#undef XD_DPOS
#undef XD_DVEL
#undef XD_FD_TRAILER
#undef XD_POS
#undef XD_VEL
#undef XD_U8
#undef XD_CLASSIC_TRAILER

template <size_t N>
constexpr Span<const SignalSpec> table(const SignalSpec (&signals)[N]) {
  return Span<const SignalSpec>(signals, N);
}

// Order = MessageKind order.
const MessageSpec kMessageSpecs[] = {
    {"MissionCommand", kIdMissionCommand, true, kClassicFrameBytes, false, "Operator",
     table(kMissionSignals)},
    {"VehicleState", kIdVehicleState, true, kClassicFrameBytes, false, "Vehicle",
     table(kVehicleStateSignals)},
    {"Setpoint", kIdSetpoint, true, kClassicFrameBytes, false, "Planner", table(kSetpointSignals)},
    {"TrajectoryChunk", kIdTrajectoryChunk, true, kFdFrameBytes, true, "Planner", table(kChunkSignals)},
    {"PlanStatus", kIdPlanStatus, true, kClassicFrameBytes, false, "Planner", table(kPlanStatusSignals)},
    {"Heartbeat", kIdHeartbeatBase, false, kClassicFrameBytes, false, "", table(kHeartbeatSignals)},
    {"DroneState", kIdDroneState, true, kDroneStateBytes, true, "Vehicle", table(kDroneStateSignals)},
    {"DroneSetpoint", kIdDroneSetpoint, true, kDroneSetpointBytes, true, "Planner",
     table(kDroneSetpointSignals)},
    {"CarState", kIdCarState, true, kCarStateBytes, true, "Vehicle", table(kCarStateSignals)},
    {"CarSetpoint", kIdCarSetpoint, true, kClassicFrameBytes, false, "Planner", table(kCarSetpointSignals)},
};
constexpr size_t kKindCount = sizeof(kMessageSpecs) / sizeof(kMessageSpecs[0]);
constexpr size_t kMaxSignals = 3 + 2 * kTrajectoryPointsPerChunk + 3;

// ---- packing --------------------------------------------------------------------------------
void put_raw(uint8_t* data, const SignalSpec& s, int64_t raw) {
  const uint64_t bits = static_cast<uint64_t>(raw);
  for (int i = 0; i < s.bit_length / 8; ++i) data[s.start_bit / 8 + i] = static_cast<uint8_t>(bits >> (8 * i));
}

int64_t get_raw(const uint8_t* data, const SignalSpec& s) {
  uint64_t bits = 0;
  const int bytes = s.bit_length / 8;
  for (int i = 0; i < bytes; ++i) bits |= static_cast<uint64_t>(data[s.start_bit / 8 + i]) << (8 * i);
  if (s.is_signed && bytes < 8 && (bits >> (s.bit_length - 1)) != 0) {
    bits |= ~0ull << s.bit_length;  // sign-extend
  }
  return static_cast<int64_t>(bits);
}

bool in_range(const SignalSpec& s, int64_t raw) { return raw >= s.raw_min && raw <= s.raw_max; }

// Round-to-nearest without libm. NaN and values beyond the range are refused.
Status to_raw(float value, const SignalSpec& s, int64_t* raw) {
  if (is_nan(value)) return Status::kInvalidArgument;
  const float q = value / s.scale;
  if (q < static_cast<float>(s.raw_min) - 0.5f || q > static_cast<float>(s.raw_max) + 0.5f) {
    return Status::kOutOfRange;
  }
  int64_t r = static_cast<int64_t>(q >= 0.0f ? q + 0.5f : q - 0.5f);
  if (r < s.raw_min) r = s.raw_min;
  if (r > s.raw_max) r = s.raw_max;
  *raw = r;
  return Status::kOk;
}

float to_physical(const SignalSpec& s, int64_t raw) { return static_cast<float>(raw) * s.scale; }

// Per-vehicle kinds first (kind x vehicle, the heartbeat's slot skipped), then one stream per
// heartbeat node.
size_t stream_of(MessageKind kind, uint8_t vehicle, uint8_t node_id) {
  const size_t k = static_cast<size_t>(kind);
  const size_t heartbeat = static_cast<size_t>(MessageKind::kHeartbeat);
  if (k == heartbeat) return kPerVehicleKindCount * kMaxVehicles + node_id;
  return (k < heartbeat ? k : k - 1) * kMaxVehicles + vehicle;
}

// Which message (and vehicle index, or heartbeat node) an id belongs to; false for ids outside
// the protocol. Table-driven: a per-vehicle message owns ids base .. base + kMaxVehicles - 1.
bool kind_of_id(uint32_t id, MessageKind* kind, uint8_t* vehicle, uint8_t* node_id) {
  *vehicle = 0;
  *node_id = 0;
  for (size_t k = 0; k < kKindCount; ++k) {
    const MessageSpec& spec = kMessageSpecs[k];
    if (spec.per_vehicle && id >= spec.id && id < spec.id + kMaxVehicles) {
      *kind = static_cast<MessageKind>(k);
      *vehicle = static_cast<uint8_t>(id - spec.id);
      return true;
    }
  }
  if (id > kIdHeartbeatBase && id <= kIdHeartbeatBase + kMaxNodeId) {
    *kind = MessageKind::kHeartbeat;
    *node_id = static_cast<uint8_t>(id - kIdHeartbeatBase);
    return true;
  }
  return false;
}

// Message fields -> raw values in table order (integrity signals excluded).
Status fill_raw(const Message& msg, int64_t* raw) {
  const Span<const SignalSpec> sig = message_spec(msg.kind).signals;
  switch (msg.kind) {
    case MessageKind::kMissionCommand:
      raw[0] = static_cast<uint8_t>(msg.mission.command);
      raw[1] = msg.mission.mission_id;
      XD_RETURN_IF_ERROR(to_raw(msg.mission.goal_x_m, sig[2], &raw[2]));
      return to_raw(msg.mission.goal_y_m, sig[3], &raw[3]);
    case MessageKind::kVehicleState:
    case MessageKind::kSetpoint: {
      // VehicleState and Setpoint share one layout (and the same four floats).
      const VehicleState v = msg.kind == MessageKind::kVehicleState
                                 ? msg.state
                                 : VehicleState{msg.setpoint.x_m, msg.setpoint.y_m,
                                                msg.setpoint.vx_mps, msg.setpoint.vy_mps};
      XD_RETURN_IF_ERROR(to_raw(v.x_m, sig[0], &raw[0]));
      XD_RETURN_IF_ERROR(to_raw(v.y_m, sig[1], &raw[1]));
      XD_RETURN_IF_ERROR(to_raw(v.vx_mps, sig[2], &raw[2]));
      return to_raw(v.vy_mps, sig[3], &raw[3]);
    }
    case MessageKind::kTrajectoryChunk: {
      const TrajectoryChunk& c = msg.chunk;
      raw[0] = c.plan_id;
      raw[1] = c.start_index;
      raw[2] = c.point_count;
      for (uint8_t i = 0; i < kTrajectoryPointsPerChunk; ++i) {
        const bool used = i < c.point_count;
        XD_RETURN_IF_ERROR(to_raw(used ? c.x_m[i] : 0.0f, sig[3 + 2 * i], &raw[3 + 2 * i]));
        XD_RETURN_IF_ERROR(to_raw(used ? c.y_m[i] : 0.0f, sig[4 + 2 * i], &raw[4 + 2 * i]));
      }
      raw[3 + 2 * kTrajectoryPointsPerChunk] = c.point_dt_ms;
      return Status::kOk;
    }
    case MessageKind::kPlanStatus:
      raw[0] = static_cast<uint8_t>(msg.status.state);
      raw[1] = msg.status.mission_id;
      raw[2] = static_cast<uint8_t>(msg.status.reason);
      raw[3] = msg.status.progress_pct;
      return to_raw(msg.status.distance_to_goal_m, sig[4], &raw[4]);
    case MessageKind::kHeartbeat:
      raw[0] = static_cast<uint8_t>(msg.heartbeat.node_state);
      raw[1] = msg.heartbeat.health_flags;
      raw[2] = msg.heartbeat.uptime_ms;
      return Status::kOk;
    case MessageKind::kDroneState:
    case MessageKind::kDroneSetpoint: {
      // Both start with the same six values; the state adds its sample time and flags.
      const DroneState& d = msg.drone_state;
      const DroneSetpoint& p = msg.drone_setpoint;
      const bool state = msg.kind == MessageKind::kDroneState;
      const float values[6] = {state ? d.x_m : p.x_m,       state ? d.y_m : p.y_m,
                               state ? d.z_m : p.z_m,       state ? d.vx_mps : p.vx_mps,
                               state ? d.vy_mps : p.vy_mps, state ? d.vz_mps : p.vz_mps};
      for (int i = 0; i < 6; ++i) XD_RETURN_IF_ERROR(to_raw(values[i], sig[i], &raw[i]));
      raw[6] = state ? d.sample_us : 0;
      if (state) raw[7] = d.flags;
      return Status::kOk;
    }
    case MessageKind::kCarState: {
      const CarState& c = msg.car_state;
      XD_RETURN_IF_ERROR(to_raw(c.x_m, sig[0], &raw[0]));
      XD_RETURN_IF_ERROR(to_raw(c.y_m, sig[1], &raw[1]));
      XD_RETURN_IF_ERROR(to_raw(c.heading_rad, sig[2], &raw[2]));
      XD_RETURN_IF_ERROR(to_raw(c.speed_mps, sig[3], &raw[3]));
      XD_RETURN_IF_ERROR(to_raw(c.steer_rad, sig[4], &raw[4]));
      raw[5] = c.contact_steps;
      raw[6] = c.flags;
      return Status::kOk;
    }
    case MessageKind::kCarSetpoint:
      XD_RETURN_IF_ERROR(to_raw(msg.car_setpoint.speed_mps, sig[0], &raw[0]));
      XD_RETURN_IF_ERROR(to_raw(msg.car_setpoint.steer_rad, sig[1], &raw[1]));
      raw[2] = msg.car_setpoint.flags;
      raw[3] = 0;
      return Status::kOk;
  }
  return Status::kInvalidArgument;
}

// Raw values (already range-checked) -> message fields.
void read_raw(MessageKind kind, const int64_t* raw, Message* out) {
  const Span<const SignalSpec> sig = message_spec(kind).signals;
  switch (kind) {
    case MessageKind::kMissionCommand:
      out->mission = MissionCommand();
      out->mission.command = static_cast<MissionCommandCode>(raw[0]);
      out->mission.mission_id = static_cast<uint8_t>(raw[1]);
      out->mission.goal_x_m = to_physical(sig[2], raw[2]);
      out->mission.goal_y_m = to_physical(sig[3], raw[3]);
      return;
    case MessageKind::kVehicleState:
      out->state = VehicleState{to_physical(sig[0], raw[0]), to_physical(sig[1], raw[1]),
                                to_physical(sig[2], raw[2]), to_physical(sig[3], raw[3])};
      return;
    case MessageKind::kSetpoint:
      out->setpoint = Setpoint{to_physical(sig[0], raw[0]), to_physical(sig[1], raw[1]),
                               to_physical(sig[2], raw[2]), to_physical(sig[3], raw[3])};
      return;
    case MessageKind::kTrajectoryChunk:
      out->chunk = TrajectoryChunk();
      out->chunk.plan_id = static_cast<uint8_t>(raw[0]);
      out->chunk.start_index = static_cast<uint16_t>(raw[1]);
      out->chunk.point_count = static_cast<uint8_t>(raw[2]);
      for (uint8_t i = 0; i < kTrajectoryPointsPerChunk; ++i) {
        out->chunk.x_m[i] = to_physical(sig[3 + 2 * i], raw[3 + 2 * i]);
        out->chunk.y_m[i] = to_physical(sig[4 + 2 * i], raw[4 + 2 * i]);
      }
      out->chunk.point_dt_ms = static_cast<uint8_t>(raw[3 + 2 * kTrajectoryPointsPerChunk]);
      return;
    case MessageKind::kPlanStatus:
      out->status = PlanStatus();
      out->status.state = static_cast<PlanState>(raw[0]);
      out->status.mission_id = static_cast<uint8_t>(raw[1]);
      out->status.reason = static_cast<PlanReason>(raw[2]);
      out->status.progress_pct = static_cast<uint8_t>(raw[3]);
      out->status.distance_to_goal_m = to_physical(sig[4], raw[4]);
      return;
    case MessageKind::kHeartbeat: {
      const uint8_t node = out->heartbeat.node_id;  // set by the caller from the id
      out->heartbeat = Heartbeat();
      out->heartbeat.node_id = node;
      out->heartbeat.node_state = static_cast<NodeState>(raw[0]);
      out->heartbeat.health_flags = static_cast<uint8_t>(raw[1]);
      out->heartbeat.uptime_ms = static_cast<uint32_t>(raw[2]);
      return;
    }
    case MessageKind::kDroneState:
      out->drone_state =
          DroneState{to_physical(sig[0], raw[0]),   to_physical(sig[1], raw[1]), to_physical(sig[2], raw[2]),
                     to_physical(sig[3], raw[3]),   to_physical(sig[4], raw[4]), to_physical(sig[5], raw[5]),
                     static_cast<uint32_t>(raw[6]), static_cast<uint8_t>(raw[7])};
      return;
    case MessageKind::kDroneSetpoint:
      out->drone_setpoint = DroneSetpoint{to_physical(sig[0], raw[0]), to_physical(sig[1], raw[1]),
                                          to_physical(sig[2], raw[2]), to_physical(sig[3], raw[3]),
                                          to_physical(sig[4], raw[4]), to_physical(sig[5], raw[5])};
      return;
    case MessageKind::kCarState:
      out->car_state =
          CarState{to_physical(sig[0], raw[0]), to_physical(sig[1], raw[1]), to_physical(sig[2], raw[2]),
                   to_physical(sig[3], raw[3]), to_physical(sig[4], raw[4]), static_cast<uint16_t>(raw[5]),
                   static_cast<uint8_t>(raw[6])};
      return;
    case MessageKind::kCarSetpoint:
      out->car_setpoint =
          CarSetpoint{to_physical(sig[0], raw[0]), to_physical(sig[1], raw[1]), static_cast<uint8_t>(raw[2])};
      return;
  }
}

uint8_t id_low(uint32_t id) { return static_cast<uint8_t>(id); }
uint8_t id_high(uint32_t id) { return static_cast<uint8_t>(id >> 8); }

}  // namespace

// ---- integrity ------------------------------------------------------------------------------
uint8_t crc8_sae_j1850(const uint8_t* data, size_t size, uint8_t crc) {
  for (size_t i = 0; i < size; ++i) {
    crc = static_cast<uint8_t>(crc ^ data[i]);
    for (int b = 0; b < 8; ++b) {
      crc = static_cast<uint8_t>((crc & 0x80) != 0 ? (crc << 1) ^ 0x1D : crc << 1);
    }
  }
  return crc;
}

uint8_t frame_crc8(uint32_t id, const uint8_t* payload, size_t size) {
  const uint8_t id_bytes[2] = {id_low(id), id_high(id)};
  return static_cast<uint8_t>(crc8_sae_j1850(payload, size, crc8_sae_j1850(id_bytes, 2)) ^ 0xFF);
}

uint16_t crc16_ccitt_false(const uint8_t* data, size_t size, uint16_t crc) {
  for (size_t i = 0; i < size; ++i) {
    crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(data[i]) << 8));
    for (int b = 0; b < 8; ++b) {
      crc = static_cast<uint16_t>((crc & 0x8000) != 0 ? (crc << 1) ^ 0x1021 : crc << 1);
    }
  }
  return crc;
}

uint16_t frame_crc16(uint32_t id, const uint8_t* payload, size_t size) {
  const uint8_t id_bytes[2] = {id_low(id), id_high(id)};
  return crc16_ccitt_false(payload, size, crc16_ccitt_false(id_bytes, 2));
}

// ---- tables ---------------------------------------------------------------------------------
Span<const MessageSpec> message_specs() { return Span<const MessageSpec>(kMessageSpecs, kKindCount); }

const MessageSpec& message_spec(MessageKind kind) {
  const size_t i = static_cast<size_t>(kind);
  return kMessageSpecs[i < kKindCount ? i : kKindCount - 1];
}

// ---- encode ---------------------------------------------------------------------------------
Status encode(const Message& msg, uint8_t counter, CanFrame* out) {
  if (out == nullptr || static_cast<size_t>(msg.kind) >= kKindCount) return Status::kInvalidArgument;
  const MessageSpec& spec = message_spec(msg.kind);
  if (msg.vehicle >= kMaxVehicles || (!spec.per_vehicle && msg.vehicle != 0)) return Status::kInvalidArgument;
  uint32_t id = vehicle_id(spec.id, msg.vehicle);
  if (msg.kind == MessageKind::kHeartbeat) {
    if (msg.heartbeat.node_id == 0 || msg.heartbeat.node_id > kMaxNodeId) return Status::kInvalidArgument;
    id = kIdHeartbeatBase + msg.heartbeat.node_id;
  }
  int64_t raw[kMaxSignals] = {};
  XD_RETURN_IF_ERROR(fill_raw(msg, raw));
  const size_t value_count = spec.signals.size() - 2;
  for (size_t i = 0; i < value_count; ++i) {
    if (!in_range(spec.signals[i], raw[i])) return Status::kInvalidArgument;  // enums, counts
  }
  CanFrame f;
  f.id = id;
  f.len = spec.length;
  f.flags = spec.fd ? static_cast<uint8_t>(kCanFlagFd | kCanFlagBrs) : 0;
  for (size_t i = 0; i < value_count; ++i) put_raw(f.data, spec.signals[i], raw[i]);
  put_raw(f.data, spec.signals[value_count], counter);
  const SignalSpec& crc = spec.signals[value_count + 1];
  const size_t covered = crc.start_bit / 8;
  put_raw(f.data, crc, spec.fd ? frame_crc16(id, f.data, covered) : frame_crc8(id, f.data, covered));
  *out = f;
  return Status::kOk;
}

Status Encoder::encode(const Message& msg, CanFrame* out) {
  const uint8_t node = msg.kind == MessageKind::kHeartbeat ? msg.heartbeat.node_id : 0;
  if (node > kMaxNodeId || msg.vehicle >= kMaxVehicles) return Status::kInvalidArgument;
  const size_t stream = stream_of(msg.kind, msg.vehicle, node);
  if (stream >= sizeof(next_counter_)) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(can::encode(msg, next_counter_[stream], out));
  ++next_counter_[stream];
  return Status::kOk;
}

// ---- decode ---------------------------------------------------------------------------------
const char* plan_state_name(PlanState state) {
  switch (state) {
    case PlanState::kIdle: return "idle";
    case PlanState::kPlanning: return "planning";
    case PlanState::kExecuting: return "executing";
    case PlanState::kReached: return "reached";
    case PlanState::kFailed: return "failed";
    case PlanState::kSafeStop: return "safe_stop";
  }
  return "unknown";
}

const char* plan_reason_name(PlanReason reason) {
  switch (reason) {
    case PlanReason::kNone: return "none";
    case PlanReason::kLinkLost: return "link_lost";
    case PlanReason::kStateStale: return "state_stale";
    case PlanReason::kAborted: return "aborted";
    case PlanReason::kNoPath: return "no_path";
    case PlanReason::kBudget: return "budget";
  }
  return "unknown";
}

const char* decode_result_name(DecodeResult result) {
  switch (result) {
    case DecodeResult::kAccepted: return "accepted";
    case DecodeResult::kUnknownId: return "unknown_id";
    case DecodeResult::kBadLength: return "bad_length";
    case DecodeResult::kBadCrc: return "bad_crc";
    case DecodeResult::kRepeated: return "repeated";
    case DecodeResult::kStale: return "stale";
    case DecodeResult::kOutOfRange: return "out_of_range";
  }
  return "unknown";
}

void Decoder::reset_streams() {
  for (StreamState& s : streams_) s = StreamState();
}

DecodeResult Decoder::reject(DecodeResult result) {
  switch (result) {
    case DecodeResult::kAccepted: ++stats_.accepted; break;
    case DecodeResult::kUnknownId: ++stats_.unknown_id; break;
    case DecodeResult::kBadLength: ++stats_.bad_length; break;
    case DecodeResult::kBadCrc: ++stats_.bad_crc; break;
    case DecodeResult::kRepeated: ++stats_.repeated; break;
    case DecodeResult::kStale: ++stats_.stale; break;
    case DecodeResult::kOutOfRange: ++stats_.out_of_range; break;
  }
  return result;
}

DecodeResult Decoder::check_counter(size_t stream, uint8_t counter) {
  StreamState& s = streams_[stream];
  if (!s.seen) {
    s.seen = true;
    s.last_counter = counter;
    return DecodeResult::kAccepted;
  }
  const uint8_t gap = static_cast<uint8_t>(counter - s.last_counter);
  const bool behind = gap == 0 || gap > 256 - static_cast<unsigned>(config_.reorder_window);
  if (behind) {
    // A few duplicates in a row are a fault; a long run means the sender restarted its count.
    if (++s.consecutive_rejects < config_.resync_after_rejects || config_.resync_after_rejects == 0) {
      return DecodeResult::kRepeated;
    }
    ++stats_.resyncs;
  } else if (gap <= config_.max_gap) {
    stats_.lost += gap - 1u;
  } else {
    ++stats_.resyncs;
  }
  s.consecutive_rejects = 0;
  s.last_counter = counter;
  return DecodeResult::kAccepted;
}

DecodeResult Decoder::decode(const CanFrame& frame, uint64_t now_us, Message* out) {
  MessageKind kind;
  uint8_t vehicle = 0, node = 0;
  if (out == nullptr) return DecodeResult::kUnknownId;
  if (frame.is_extended() || !kind_of_id(frame.id, &kind, &vehicle, &node))
    return reject(DecodeResult::kUnknownId);
  const MessageSpec& spec = message_spec(kind);
  if (frame.len != spec.length || frame.is_fd() != spec.fd) return reject(DecodeResult::kBadLength);

  const size_t n = spec.signals.size();
  const SignalSpec& counter_sig = spec.signals[n - 2];
  const SignalSpec& crc_sig = spec.signals[n - 1];
  const size_t covered = crc_sig.start_bit / 8;
  const int64_t crc_wire = get_raw(frame.data, crc_sig);
  const int64_t crc_calc = spec.fd ? frame_crc16(frame.id, frame.data, covered)
                                   : frame_crc8(frame.id, frame.data, covered);
  if (crc_wire != crc_calc) return reject(DecodeResult::kBadCrc);

  const uint8_t counter = static_cast<uint8_t>(get_raw(frame.data, counter_sig));
  const DecodeResult counter_result = check_counter(stream_of(kind, vehicle, node), counter);
  if (counter_result != DecodeResult::kAccepted) return reject(counter_result);

  const uint64_t stamp_us = frame.timestamp_us == 0 ? now_us : frame.timestamp_us;
  if (stamp_us > now_us ? stamp_us - now_us > config_.max_future_us
                        : now_us - stamp_us > config_.max_age_us) {
    return reject(DecodeResult::kStale);
  }

  int64_t raw[kMaxSignals] = {};
  for (size_t i = 0; i + 2 < n; ++i) {
    raw[i] = get_raw(frame.data, spec.signals[i]);
    if (!in_range(spec.signals[i], raw[i])) return reject(DecodeResult::kOutOfRange);
  }
  out->kind = kind;
  out->vehicle = vehicle;
  out->counter = counter;
  out->timestamp_us = stamp_us;
  out->heartbeat.node_id = node;  // read_raw keeps it for heartbeats
  read_raw(kind, raw, out);
  return reject(DecodeResult::kAccepted);
}

}  // namespace xd::hal::can
