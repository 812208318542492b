// The xdiffuser CAN protocol: message structs, the frame codec and the validating decoder.
// docs/can-protocol.md is the prose spec and hal/can/xdiffuser.dbc the machine-readable one;
// both are checked against kMessageSpecs below by tests/hal/dbc_test.cc, so they cannot drift.
//
// Wire rules (all messages): 11-bit ids, little-endian (Intel) byte-aligned signals, scaled
// fixed point with the unit in the name. The last bytes of every frame are integrity data:
//   classic 8-byte frames: byte 6 = rolling counter (u8, +1 per frame of that id), byte 7 = CRC-8
//     (SAE J1850: poly 0x1D, init 0xFF, xorout 0xFF) over the id (2 bytes LE) and bytes 0..6;
//   CAN FD frames (64-byte chunk, 20-byte DroneState, 16-byte DroneSetpoint and CarState): byte len - 3 =
//     rolling counter, bytes len - 2 .. len - 1 = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF)
//     LE over the id (2 bytes LE) and bytes 0 .. len - 3.
//
// Cost: encode and decode are O(frame length), no heap, no exceptions, no libm: the codec is
// part of xd_can_protocol, a real-time library that also builds for a microcontroller.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "xd/hal/can_frame.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::hal::can {

// ---- identifiers (lower id = higher bus priority) --------------------------------------------
// The per-vehicle messages (all but the heartbeat) are the base id + the vehicle index
// 0 .. kMaxVehicles - 1, so vehicle 0 keeps the single-vehicle ids and one planner can serve a
// fleet on one bus (docs/can-protocol.md, "Fleets").
constexpr uint32_t kIdMissionCommand = 0x010;  // operator -> planner, on demand
constexpr uint32_t kIdVehicleState = 0x100;    // vehicle  -> planner, 50 Hz
constexpr uint32_t kIdSetpoint = 0x180;        // planner  -> vehicle, 50 Hz
constexpr uint32_t kIdTrajectoryChunk = 0x190; // planner  -> vehicle, CAN FD, per replan
constexpr uint32_t kIdPlanStatus = 0x200;      // planner  -> all, 10 Hz and on change
constexpr uint32_t kIdHeartbeatBase = 0x700;   // any node -> all, 10 Hz: id = 0x700 + node id
// The 3-D drone's pair (CAN FD: 8 bytes cannot hold 6 values with integrity data). Their ids sit
// next to the planar ones so every state still outranks every setpoint, and both outrank chunks.
constexpr uint32_t kIdDroneState = 0x110;      // vehicle  -> planner, CAN FD 20 bytes, 50 Hz
constexpr uint32_t kIdDroneSetpoint = 0x188;   // planner  -> vehicle, CAN FD 16 bytes, 50 Hz
// The car's pair: its state (pose, speed, steering) in a CAN FD frame, its setpoint (speed and
// steering angle, what a drive-by-wire ECU takes) in a classic one. The state sits after the
// drone's and the setpoint before the point vehicle's, so every state still outranks every
// setpoint and every setpoint outranks every trajectory chunk.
constexpr uint32_t kIdCarState = 0x120;        // vehicle  -> planner, CAN FD 16 bytes, 50 Hz
constexpr uint32_t kIdCarSetpoint = 0x170;     // planner  -> vehicle, classic 8 bytes, 50 Hz
constexpr uint8_t kMaxNodeId = 15;             // heartbeat ids 0x701..0x70F

constexpr uint8_t kMaxVehicles = 8;          // vehicle index 0..7: id offset, heartbeat flag bit
constexpr uint32_t kVehicleIdMask = 0x7F8u;  // acceptance mask covering every vehicle of a base id

constexpr uint8_t kNodePlanner = 1;
constexpr uint8_t kNodeVehicle = 2;  // vehicle 0
constexpr uint8_t kNodeOperator = 3;
// Heartbeat node id of vehicle `vehicle` (0 .. kMaxVehicles - 1): 2 for vehicle 0 (the
// single-vehicle node), 3 + vehicle for the others (4 .. 10); 0 for an index out of range.
constexpr uint8_t vehicle_node_id(uint8_t vehicle) {
  return vehicle == 0 ? kNodeVehicle : vehicle < kMaxVehicles ? static_cast<uint8_t>(3 + vehicle) : 0;
}
// The frame id of a per-vehicle base id for `vehicle` (no range check: see kMaxVehicles).
constexpr uint32_t vehicle_id(uint32_t base_id, uint8_t vehicle) { return base_id + vehicle; }

constexpr uint8_t kClassicFrameBytes = 8;
constexpr uint8_t kFdFrameBytes = 64;
constexpr uint8_t kTrajectoryPointsPerChunk = 14;
constexpr uint8_t kDroneStateBytes = 20;     // CAN FD length code 20
constexpr uint8_t kDroneSetpointBytes = 16;  // CAN FD length code 16
constexpr uint8_t kCarStateBytes = 16;       // CAN FD length code 16

// ---- scales and documented ranges -----------------------------------------------------------
constexpr float kPositionScale_m = 0.002f;        // i16, raw +-30000 -> +-60 m
constexpr int32_t kPositionRawLimit = 30000;
constexpr float kVelocityScale_mps = 0.02f;       // i8, raw +-125 -> +-2.5 m/s
constexpr int32_t kVelocityRawLimit = 125;
constexpr float kDistanceScale_m = 0.01f;         // u16, raw 0..60000 -> 0..600 m
constexpr int32_t kDistanceRawMax = 60000;
// The drone's 10 m world ([0, 10]^3) with room around it, and |v| <= 5 m/s with overshoot room.
constexpr float kDronePositionScale_m = 0.001f;  // i16, raw +-20000 -> +-20 m, 1 mm
constexpr int32_t kDronePositionRawLimit = 20000;
constexpr float kDroneVelocityScale_mps = 0.001f;  // i16, raw +-8000 -> +-8 m/s, 1 mm/s
constexpr int32_t kDroneVelocityRawLimit = 8000;
// The car: heading in (-pi, pi], steering within +-pi/2 (any real lock), speed with room
// beyond the model's [-1, 2] m/s so an overshoot is reported instead of refused.
constexpr float kCarAngleScale_rad = 0.0001f;   // i16
constexpr int32_t kCarHeadingRawLimit = 31416;  // +-3.1416 rad
constexpr int32_t kCarSteerRawLimit = 15708;    // +-1.5708 rad
constexpr float kCarSpeedScale_mps = 0.001f;    // i16, raw +-4000 -> +-4 m/s, 1 mm/s
constexpr int32_t kCarSpeedRawLimit = 4000;

// ---- messages (physical units; the codec scales them) ---------------------------------------
enum class MissionCommandCode : uint8_t { kSetGoal = 1, kStart = 2, kAbort = 3 };

struct MissionCommand {
  MissionCommandCode command = MissionCommandCode::kAbort;
  uint8_t mission_id = 0;
  float goal_x_m = 0.0f;  // used by kSetGoal, [-60, 60]
  float goal_y_m = 0.0f;
};

struct VehicleState {
  float x_m = 0.0f;  // [-60, 60], resolution 2 mm
  float y_m = 0.0f;
  float vx_mps = 0.0f;  // [-2.5, 2.5], resolution 0.02 m/s
  float vy_mps = 0.0f;
};

// Where the vehicle should be now and how fast it should move. A stop is a setpoint at the
// current position with zero velocity.
struct Setpoint {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float vx_mps = 0.0f;
  float vy_mps = 0.0f;
};

// DroneState.flags bits (other bits must be 0).
constexpr uint8_t kDroneFlagHolding = 0x01;  // no fresh setpoint: the drone holds its position
constexpr uint8_t kDroneFlagContact = 0x02;  // the drone touched the structure in its last step
constexpr uint8_t kDroneFlagsMask = 0x03;

// The 3-D drone's state (docs/can-protocol.md, "0x110 DroneState"). Unlike the 8-byte
// VehicleState it carries the sender's sample time, so a receiver can see sender-side latency.
struct DroneState {
  float x_m = 0.0f;  // [-20, 20], resolution 1 mm
  float y_m = 0.0f;
  float z_m = 0.0f;
  float vx_mps = 0.0f;  // [-8, 8], resolution 1 mm/s
  float vy_mps = 0.0f;
  float vz_mps = 0.0f;
  uint32_t sample_us = 0;  // sender's monotonic clock at the sample, modulo 2^32 (wraps ~71 min)
  uint8_t flags = 0;       // kDroneFlag* bits
};

// CarState.flags bits (other bits must be 0).
constexpr uint8_t kCarFlagHolding = 0x01;  // no fresh setpoint: the car brakes to rest by itself
constexpr uint8_t kCarFlagContact = 0x02;  // its last step ended against a wall (or another car)
constexpr uint8_t kCarFlagsMask = 0x03;

// The car's state (docs/can-protocol.md, "0x120 CarState"): the rear axle's position in the
// maze frame, its heading, signed speed (negative: reversing) and the steering angle it holds.
struct CarState {
  float x_m = 0.0f;  // [-60, 60], resolution 2 mm
  float y_m = 0.0f;
  float heading_rad = 0.0f;    // [-3.1416, 3.1416], resolution 0.1 mrad
  float speed_mps = 0.0f;      // [-4, 4], resolution 1 mm/s
  float steer_rad = 0.0f;      // [-1.5708, 1.5708], positive: turning left
  uint16_t contact_steps = 0;  // steps that ended in contact since the car started (saturates)
  uint8_t flags = 0;           // kCarFlag* bits
};

// CarSetpoint.flags bits (other bits must be 0).
constexpr uint8_t kCarSetpointFlagStop = 0x01;  // a stop: speed 0, steering held (not a plan's own 0)
constexpr uint8_t kCarSetpointFlagsMask = 0x01;

// What the car should do now: a signed speed target (the ECU's own speed loop reaches it at its
// own acceleration limit) and a steering angle. A stop is speed 0 with the steering held.
struct CarSetpoint {
  float speed_mps = 0.0f;  // [-4, 4]
  float steer_rad = 0.0f;  // [-1.5708, 1.5708]
  uint8_t flags = 0;       // kCarSetpointFlag* bits
};

// Where the drone should be now (position and velocity reference). A hold is a setpoint at
// the current position with zero velocity.
struct DroneSetpoint {
  float x_m = 0.0f;  // [-20, 20]
  float y_m = 0.0f;
  float z_m = 0.0f;
  float vx_mps = 0.0f;  // [-8, 8]
  float vy_mps = 0.0f;
  float vz_mps = 0.0f;
};

struct TrajectoryChunk {
  uint8_t plan_id = 0;
  uint16_t start_index = 0;  // index of points[0] in the whole plan
  uint8_t point_count = 0;   // 1..14
  uint8_t point_dt_ms = 100; // time between points, 1..255 ms
  float x_m[kTrajectoryPointsPerChunk] = {};
  float y_m[kTrajectoryPointsPerChunk] = {};
};

enum class PlanState : uint8_t {
  kIdle = 0, kPlanning = 1, kExecuting = 2, kReached = 3, kFailed = 4, kSafeStop = 5
};
enum class PlanReason : uint8_t {
  kNone = 0, kLinkLost = 1, kStateStale = 2, kAborted = 3, kNoPath = 4, kBudget = 5
};
// The DBC's value names ("safe_stop", "state_stale", ...); "unknown" outside the enums.
const char* plan_state_name(PlanState state);
const char* plan_reason_name(PlanReason reason);

struct PlanStatus {
  PlanState state = PlanState::kIdle;
  uint8_t mission_id = 0;
  PlanReason reason = PlanReason::kNone;
  uint8_t progress_pct = 0;       // 0..100
  float distance_to_goal_m = 0.0f; // 0..600
};

enum class NodeState : uint8_t { kBoot = 0, kOperational = 1, kSafeStop = 2, kFault = 3 };

struct Heartbeat {
  uint8_t node_id = 0;  // 1..15, from the frame id
  NodeState node_state = NodeState::kBoot;
  uint8_t health_flags = 0;  // node-defined bits, see docs/can-protocol.md
  uint32_t uptime_ms = 0;
};

// The drone and car kinds come last so the planar kinds keep their values.
enum class MessageKind : uint8_t {
  kMissionCommand,
  kVehicleState,
  kSetpoint,
  kTrajectoryChunk,
  kPlanStatus,
  kHeartbeat,
  kDroneState,
  kDroneSetpoint,
  kCarState,
  kCarSetpoint
};
constexpr size_t kPerVehicleKindCount = 9;  // every kind but the heartbeat

// One decoded message. `counter` is the rolling counter it carried, `timestamp_us` the frame's
// receive time (monotonic). `vehicle` is the vehicle index of a per-vehicle message (the id
// offset, 0 .. kMaxVehicles - 1); always 0 for heartbeats, which carry a node id instead.
struct Message {
  MessageKind kind = MessageKind::kHeartbeat;
  uint8_t vehicle = 0;
  uint8_t counter = 0;
  uint64_t timestamp_us = 0;
  union {
    MissionCommand mission;
    VehicleState state;
    Setpoint setpoint;
    TrajectoryChunk chunk;
    PlanStatus status;
    Heartbeat heartbeat;
    DroneState drone_state;
    DroneSetpoint drone_setpoint;
    CarState car_state;
    CarSetpoint car_setpoint;
  };
  // All fields zero (enum value 0), then the given message.
  Message() { memset(static_cast<void*>(&chunk), 0, sizeof(chunk)); }
  explicit Message(const MissionCommand& m) : Message() { kind = MessageKind::kMissionCommand; mission = m; }
  explicit Message(const VehicleState& m) : Message() { kind = MessageKind::kVehicleState; state = m; }
  explicit Message(const Setpoint& m) : Message() { kind = MessageKind::kSetpoint; setpoint = m; }
  explicit Message(const TrajectoryChunk& m) : Message() { kind = MessageKind::kTrajectoryChunk; chunk = m; }
  explicit Message(const PlanStatus& m) : Message() { kind = MessageKind::kPlanStatus; status = m; }
  explicit Message(const Heartbeat& m) : Message() { kind = MessageKind::kHeartbeat; heartbeat = m; }
  explicit Message(const DroneState& m) : Message() {
    kind = MessageKind::kDroneState;
    drone_state = m;
  }
  explicit Message(const DroneSetpoint& m) : Message() {
    kind = MessageKind::kDroneSetpoint;
    drone_setpoint = m;
  }
  explicit Message(const CarState& m) : Message() {
    kind = MessageKind::kCarState;
    car_state = m;
  }
  explicit Message(const CarSetpoint& m) : Message() {
    kind = MessageKind::kCarSetpoint;
    car_setpoint = m;
  }
};

// ---- encoding -------------------------------------------------------------------------------
// Writes one frame (id, len, flags, payload, counter, CRC). Errors: kInvalidArgument for NaN or
// bad enums/counts or a vehicle index >= kMaxVehicles, kOutOfRange for a value outside its
// documented range. `out` is untouched on error. For heartbeats the frame id comes from
// msg.heartbeat.node_id (1..15) and msg.vehicle must be 0; otherwise it is the base + msg.vehicle.
Status encode(const Message& msg, uint8_t counter, CanFrame* out);

// One rolling counter per identifier: 9 per-vehicle kinds x kMaxVehicles, then the heartbeats.
constexpr size_t kStreamCount = kPerVehicleKindCount * kMaxVehicles + kMaxNodeId + 1;

// Keeps one rolling counter per stream so callers only say what to send.
class Encoder {
 public:
  Status encode(const Message& msg, CanFrame* out);

 private:
  uint8_t next_counter_[kStreamCount] = {};
};

// ---- decoding -------------------------------------------------------------------------------
// Why a frame was refused. kAccepted is 0; every other kind has its own counter in DecodeStats.
enum class DecodeResult : uint8_t {
  kAccepted = 0,
  kUnknownId,    // not an id of this protocol (also extended ids)
  kBadLength,    // length or classic/FD format differs from the message definition
  kBadCrc,       // integrity check failed
  kRepeated,     // counter equal to (or just behind) the last accepted: duplicate or reordered
  kStale,        // older than max_age_us at decode time, or stamped in the future
  kOutOfRange,   // a field outside its documented range, an unknown enum value
};
const char* decode_result_name(DecodeResult result);

struct DecodeStats {
  uint32_t accepted = 0;
  uint32_t unknown_id = 0;
  uint32_t bad_length = 0;
  uint32_t bad_crc = 0;
  uint32_t repeated = 0;
  uint32_t stale = 0;
  uint32_t out_of_range = 0;
  uint32_t lost = 0;     // frames missing between accepted counters (gap - 1, gaps <= max_gap)
  uint32_t resyncs = 0;  // counter jumps too large to be losses (sender restart, long outage)
  uint32_t rejected() const {
    return unknown_id + bad_length + bad_crc + repeated + stale + out_of_range;
  }
};

struct DecoderConfig {
  uint64_t max_age_us = 100000;     // a frame older than this is stale (100 ms)
  uint64_t max_future_us = 5000;    // clock skew tolerated for timestamps ahead of now
  uint8_t max_gap = 32;             // counter gaps up to this are counted as lost frames
  uint8_t reorder_window = 16;      // counters up to this far behind the last are duplicates
  uint8_t resync_after_rejects = 3; // consecutive kRepeated on a stream -> accept (restart)
};

// Validates and decodes frames of all streams, in this order: id, length/format, CRC, counter,
// age, range. The counter state advances for every frame that passes the CRC (it was really
// sent), so a later stale/out-of-range rejection does not show up as a loss.
// Never crashes on any input (fuzzed by tests/fuzz/can_decoder_fuzz.cc). O(len), no heap.
class Decoder {
 public:
  explicit Decoder(const DecoderConfig& config = DecoderConfig()) : config_(config) {}

  // now_us: the caller's monotonic time. A frame with timestamp_us == 0 counts as received now.
  // On kAccepted *out holds the message; otherwise *out is unspecified.
  DecodeResult decode(const CanFrame& frame, uint64_t now_us, Message* out);

  const DecodeStats& stats() const { return stats_; }
  void reset_stats() { stats_ = DecodeStats(); }
  // Forgets all counter history (e.g. after the link was re-configured).
  void reset_streams();

 private:
  struct StreamState {
    bool seen = false;
    uint8_t last_counter = 0;
    uint8_t consecutive_rejects = 0;
  };
  DecodeResult check_counter(size_t stream, uint8_t counter);
  DecodeResult reject(DecodeResult result);

  DecoderConfig config_;
  DecodeStats stats_;
  StreamState streams_[kStreamCount];
};

// ---- integrity primitives (exposed for tests and tools) -------------------------------------
uint8_t crc8_sae_j1850(const uint8_t* data, size_t size, uint8_t crc = 0xFF);  // pre-xorout
uint8_t frame_crc8(uint32_t id, const uint8_t* payload, size_t size);
uint16_t crc16_ccitt_false(const uint8_t* data, size_t size, uint16_t crc = 0xFFFF);
uint16_t frame_crc16(uint32_t id, const uint8_t* payload, size_t size);

// ---- the signal table: the single source of truth for layouts --------------------------------
// The codec packs and unpacks through this table; the DBC test compares the DBC file with it.
struct SignalSpec {
  const char* name;
  uint16_t start_bit;  // DBC start bit, little-endian: byte offset * 8
  uint8_t bit_length;  // 8, 16 or 32
  bool is_signed;
  float scale;         // physical = raw * scale
  int64_t raw_min;     // documented range, inclusive
  int64_t raw_max;
  const char* unit;
};

struct MessageSpec {
  const char* name;   // vehicle 0's name; the DBC lists vehicle v > 0 as name + "_v" + v
  uint32_t id;        // vehicle 0's id (base); for Heartbeat: the base 0x700 (the DBC lists 0x701.. per node)
  bool per_vehicle;   // ids id .. id + kMaxVehicles - 1, one per vehicle index
  uint8_t length;     // bytes
  bool fd;
  const char* sender; // DBC node name
  Span<const SignalSpec> signals;
};

Span<const MessageSpec> message_specs();
// The spec of a message kind. Never null.
const MessageSpec& message_spec(MessageKind kind);

}  // namespace xd::hal::can
