// The xdiffuser CAN protocol: message structs, the frame codec and the validating decoder.
// docs/can-protocol.md is the prose spec and hal/can/xdiffuser.dbc the machine-readable one;
// both are checked against kMessageSpecs below by tests/hal/dbc_test.cc, so they cannot drift.
//
// Wire rules (all messages): 11-bit ids, little-endian (Intel) byte-aligned signals, scaled
// fixed point with the unit in the name. The last bytes of every frame are integrity data:
//   classic 8-byte frames: byte 6 = rolling counter (u8, +1 per frame of that id), byte 7 = CRC-8
//     (SAE J1850: poly 0x1D, init 0xFF, xorout 0xFF) over the id (2 bytes LE) and bytes 0..6;
//   CAN FD 64-byte frames: byte 61 = rolling counter, bytes 62..63 = CRC-16/CCITT-FALSE (poly
//     0x1021, init 0xFFFF) LE over the id (2 bytes LE) and bytes 0..61.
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

// ---- scales and documented ranges -----------------------------------------------------------
constexpr float kPositionScale_m = 0.002f;        // i16, raw +-30000 -> +-60 m
constexpr int32_t kPositionRawLimit = 30000;
constexpr float kVelocityScale_mps = 0.02f;       // i8, raw +-125 -> +-2.5 m/s
constexpr int32_t kVelocityRawLimit = 125;
constexpr float kDistanceScale_m = 0.01f;         // u16, raw 0..60000 -> 0..600 m
constexpr int32_t kDistanceRawMax = 60000;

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

enum class MessageKind : uint8_t {
  kMissionCommand, kVehicleState, kSetpoint, kTrajectoryChunk, kPlanStatus, kHeartbeat
};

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
  };
  // All fields zero (enum value 0), then the given message.
  Message() { memset(static_cast<void*>(&chunk), 0, sizeof(chunk)); }
  explicit Message(const MissionCommand& m) : Message() { kind = MessageKind::kMissionCommand; mission = m; }
  explicit Message(const VehicleState& m) : Message() { kind = MessageKind::kVehicleState; state = m; }
  explicit Message(const Setpoint& m) : Message() { kind = MessageKind::kSetpoint; setpoint = m; }
  explicit Message(const TrajectoryChunk& m) : Message() { kind = MessageKind::kTrajectoryChunk; chunk = m; }
  explicit Message(const PlanStatus& m) : Message() { kind = MessageKind::kPlanStatus; status = m; }
  explicit Message(const Heartbeat& m) : Message() { kind = MessageKind::kHeartbeat; heartbeat = m; }
};

// ---- encoding -------------------------------------------------------------------------------
// Writes one frame (id, len, flags, payload, counter, CRC). Errors: kInvalidArgument for NaN or
// bad enums/counts or a vehicle index >= kMaxVehicles, kOutOfRange for a value outside its
// documented range. `out` is untouched on error. For heartbeats the frame id comes from
// msg.heartbeat.node_id (1..15) and msg.vehicle must be 0; otherwise it is the base + msg.vehicle.
Status encode(const Message& msg, uint8_t counter, CanFrame* out);

// One rolling counter per identifier: 5 per-vehicle kinds x kMaxVehicles, then the heartbeats.
constexpr size_t kStreamCount = 5 * kMaxVehicles + kMaxNodeId + 1;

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
