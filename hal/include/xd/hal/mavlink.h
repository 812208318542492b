// MAVLink 2: the frame codec and the validating stream parser of the planner's second link
// backend (docs/mavlink.md), next to the CAN protocol (can_protocol.h).
//
// Frame (all multi-byte fields little-endian):
//   0 STX 0xFD | 1 payload length | 2 incompat_flags | 3 compat_flags | 4 seq | 5 sysid |
//   6 compid | 7..9 msgid (24 bit) | payload | CRC-16 (2) | signature (13, if incompat bit 0)
// - The payload is the message's fields sorted by type size (largest first, extension fields
//   last, in declaration order), with trailing zero bytes cut off (at least 1 byte is kept when
//   encoding, as the reference C library does; any length 0..max is accepted on decoding and the
//   cut bytes read as zero).
// - CRC-16/MCRF4XX ("X.25": poly 0x1021 reflected, init 0xFFFF, no xorout) over bytes 1..9, the
//   payload, then the message's CRC_EXTRA byte (a hash of its definition, so a sender and a
//   receiver with different definitions of a message never agree).
// - Signature: link id (1) | timestamp (6, 10 us units since 2015-01-01 00:00 UTC) | the first
//   6 bytes of SHA-256(secret key (32) | header (10) | payload | CRC (2) | link id | timestamp).
// The message table (ids, lengths, CRC_EXTRA, field offsets) is common.xml's, as read from the
// npm package mavlink-mappings; tests/hal/mavlink_interop checks every byte against node-mavlink.
//
// Cost: encode and parse are O(frame bytes) (signing: + 5 SHA-256 blocks), no heap, no
// exceptions, no libm: part of xd_mavlink, a real-time library that also builds for a
// microcontroller. Not thread-safe: one Encoder / Parser per owner thread.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::hal::mavlink {

constexpr uint8_t kStx = 0xFD;
constexpr size_t kHeaderBytes = 10;
constexpr size_t kChecksumBytes = 2;
constexpr size_t kSignatureBytes = 13;
constexpr size_t kMaxPayloadBytes = 255;
constexpr size_t kMaxFrameBytes = kHeaderBytes + kMaxPayloadBytes + kChecksumBytes + kSignatureBytes;
constexpr uint8_t kIncompatSigned = 0x01;  // the only incompat flag MAVLink 2 defines
constexpr size_t kSecretKeyBytes = 32;
constexpr uint8_t kMavlinkVersion = 3;  // HEARTBEAT.mavlink_version of MAVLink 2

// Frames missing between two sequence numbers of one sender: seq - last - 1 (mod 256) for a gap
// of up to kMaxSequenceGap; 0 for a repeat or a step back (a duplicated or reordered datagram,
// or a restarted sender), which are not losses.
constexpr uint8_t kMaxSequenceGap = 64;
constexpr uint32_t sequence_lost(uint8_t last, uint8_t seq) {
  return static_cast<uint8_t>(seq - last - 1) < kMaxSequenceGap ? static_cast<uint8_t>(seq - last - 1) : 0u;
}

// ---- message ids and the values this project uses (common.xml / minimal.xml) ---------------
constexpr uint32_t kIdHeartbeat = 0;
constexpr uint32_t kIdLocalPositionNed = 32;
constexpr uint32_t kIdCommandLong = 76;
constexpr uint32_t kIdCommandAck = 77;
constexpr uint32_t kIdSetPositionTargetLocalNed = 84;
constexpr uint32_t kIdPositionTargetLocalNed = 85;
constexpr uint32_t kIdStatusText = 253;

constexpr uint8_t kMavTypeQuadrotor = 2;           // MAV_TYPE_QUADROTOR
constexpr uint8_t kMavTypeOnboardController = 18;  // MAV_TYPE_ONBOARD_CONTROLLER (a companion)
constexpr uint8_t kMavTypeGcs = 6;                 // MAV_TYPE_GCS
constexpr uint8_t kMavAutopilotGeneric = 0;        // MAV_AUTOPILOT_GENERIC
constexpr uint8_t kMavAutopilotInvalid = 8;        // MAV_AUTOPILOT_INVALID: not a flight controller
constexpr uint8_t kMavModeFlagCustomModeEnabled = 1;
constexpr uint8_t kMavModeFlagGuidedEnabled = 8;
constexpr uint8_t kMavModeFlagSafetyArmed = 128;
constexpr uint8_t kMavStateBoot = 1, kMavStateStandby = 3, kMavStateActive = 4, kMavStateCritical = 5,
                  kMavStateEmergency = 6;
constexpr uint8_t kCompIdAutopilot = 1;          // MAV_COMP_ID_AUTOPILOT1
constexpr uint8_t kCompIdOnboardComputer = 191;  // MAV_COMP_ID_ONBOARD_COMPUTER
constexpr uint8_t kCompIdMissionPlanner = 190;   // MAV_COMP_ID_MISSIONPLANNER (a GCS)
constexpr uint8_t kMavFrameLocalNed = 1;         // MAV_FRAME_LOCAL_NED
constexpr uint16_t kCmdMissionStart = 300;       // MAV_CMD_MISSION_START
constexpr uint16_t kCmdUser1 = 31010;            // MAV_CMD_USER_1
constexpr uint8_t kResultAccepted = 0, kResultTemporarilyRejected = 1, kResultDenied = 2,
                  kResultUnsupported = 3, kResultFailed = 4;
constexpr uint8_t kSeverityInfo = 6, kSeverityWarning = 4;
// POSITION_TARGET_TYPEMASK: a set bit means "ignore this field".
constexpr uint16_t kTypeMaskIgnoreAcceleration = 64 | 128 | 256;
constexpr uint16_t kTypeMaskIgnoreYaw = 1024;
constexpr uint16_t kTypeMaskIgnoreYawRate = 2048;
// Position and velocity setpoint: accelerations, yaw and yaw rate ignored (0x0DC0).
constexpr uint16_t kTypeMaskPositionVelocity =
    kTypeMaskIgnoreAcceleration | kTypeMaskIgnoreYaw | kTypeMaskIgnoreYawRate;

// ---- messages (field names and units as in common.xml) -------------------------------------
struct Heartbeat {
  uint32_t custom_mode = 0;
  uint8_t type = 0, autopilot = 0, base_mode = 0, system_status = 0;
  uint8_t mavlink_version = kMavlinkVersion;
};
struct LocalPositionNed {
  uint32_t time_boot_ms = 0;
  float x_m = 0, y_m = 0, z_m = 0;  // north, east, down
  float vx_mps = 0, vy_mps = 0, vz_mps = 0;
};
// SET_POSITION_TARGET_LOCAL_NED (84) and POSITION_TARGET_LOCAL_NED (85, no target fields).
struct PositionTargetLocalNed {
  uint32_t time_boot_ms = 0;
  uint8_t target_system = 0, target_component = 0;  // 84 only
  uint8_t coordinate_frame = kMavFrameLocalNed;
  uint16_t type_mask = kTypeMaskPositionVelocity;
  float x_m = 0, y_m = 0, z_m = 0;
  float vx_mps = 0, vy_mps = 0, vz_mps = 0;
  float afx_mps2 = 0, afy_mps2 = 0, afz_mps2 = 0;
  float yaw_rad = 0, yaw_rate_radps = 0;
};
struct CommandLong {
  uint8_t target_system = 0, target_component = 0;
  uint16_t command = 0;
  uint8_t confirmation = 0;
  float param[7] = {};
};
struct CommandAck {
  uint16_t command = 0;
  uint8_t result = 0;
  uint8_t progress = 0;  // extensions from here on
  int32_t result_param2 = 0;
  uint8_t target_system = 0, target_component = 0;
};
struct StatusText {
  uint8_t severity = kSeverityInfo;
  char text[50] = {};  // not NUL-terminated when all 50 are used
  uint16_t id = 0;     // extensions
  uint8_t chunk_seq = 0;
};

// One decoded (or to-be-encoded) message: `id` says which member holds it.
struct Message {
  uint32_t id = kIdHeartbeat;
  Heartbeat heartbeat;
  LocalPositionNed local_position;
  PositionTargetLocalNed position_target;  // id 84 or 85
  CommandLong command_long;
  CommandAck command_ack;
  StatusText status_text;
};

struct MessageSpec {
  uint32_t id;
  uint8_t payload_bytes;  // full length, extensions included
  uint8_t crc_extra;
  const char* name;
};
// The messages this codec knows, ordered by id.
Span<const MessageSpec> message_specs();
// Null for an id this codec does not know.
const MessageSpec* find_spec(uint32_t id);

// CRC-16/MCRF4XX: crc_accumulate of the MAVLink C library. check("123456789") = 0x6F91.
uint16_t crc16_x25(const uint8_t* data, size_t bytes, uint16_t crc = 0xFFFF);

// Serialises msg's payload (full length, before truncation) into payload[kMaxPayloadBytes].
// Returns the length, or 0 for an unknown id.
size_t pack_payload(const Message& msg, uint8_t* payload);
// Reads a payload of `bytes` (<= the spec's length; missing bytes read as zero) into *msg.
// kNotFound for an unknown id, kInvalidArgument for bytes > the spec's length.
Status unpack_payload(uint32_t id, const uint8_t* payload, size_t bytes, Message* msg);

struct SigningKey {
  uint8_t secret[kSecretKeyBytes] = {};
  uint8_t link_id = 0;
};
// The 6-byte signature of frame[0 .. bytes) (header .. CRC, then link id and timestamp, i.e.
// everything but the last 6 bytes of a signed frame of `bytes` + 6 bytes).
void signature48(const uint8_t* secret, const uint8_t* frame, size_t bytes, uint8_t out[6]);

// ---- encoder ------------------------------------------------------------------------------
class Encoder {
 public:
  // sysid/compid of this sender. signing: null = unsigned frames.
  void configure(uint8_t system_id, uint8_t component_id, const SigningKey* signing = nullptr);
  // Writes one frame of msg into out (>= kMaxFrameBytes) with the next sequence number; returns
  // its length, or 0 for an unknown id or out_bytes too small. timestamp_10us is used when
  // signing (10 us units since 2015-01-01); it is raised to last + 1 if not newer than the
  // previous frame's, as the protocol requires strictly increasing timestamps per link.
  size_t encode(const Message& msg, uint64_t timestamp_10us, uint8_t* out, size_t out_bytes);
  uint8_t next_seq() const { return seq_; }
  void set_next_seq(uint8_t seq) { seq_ = seq; }

 private:
  uint8_t system_id_ = 0, component_id_ = 0, seq_ = 0;
  bool signing_ = false;
  SigningKey key_;
  uint64_t last_timestamp_10us_ = 0;
};

// ---- parser -------------------------------------------------------------------------------
// Why a candidate frame was refused. Every refusal drops only the candidate's first byte and
// scans on for the next STX, so a good frame inside or after garbage is still found.
enum class Reject : uint8_t {
  kNone = 0,
  kUnsupportedFlags,  // incompat_flags has a bit other than "signed"
  kUnknownId,         // a message id this codec has no definition (CRC_EXTRA) for
  kBadLength,         // payload longer than the message's definition
  kBadCrc,
  kUnsigned,         // signing required and the frame is not signed
  kBadSignature,     // signed with another key (or corrupted)
  kReplayed,         // signature timestamp not newer than the last one of its stream
  kStreamTableFull,  // a signed stream beyond the parser's kMaxSignedStreams
};
const char* reject_name(Reject reject);

struct ParserStats {
  uint32_t frames = 0;         // accepted
  uint32_t skipped_bytes = 0;  // bytes that were not the start of an accepted frame
  uint32_t unsupported_flags = 0, unknown_id = 0, bad_length = 0, bad_crc = 0;
  uint32_t unsigned_frames = 0, bad_signature = 0, replayed = 0, stream_table_full = 0;
};

struct ParserConfig {
  const uint8_t* secret = nullptr;  // kSecretKeyBytes; null: signatures are not checked
  bool require_signed = false;      // with a secret: refuse unsigned frames
};

struct Frame {
  uint8_t payload_bytes = 0;  // as on the wire (after truncation)
  uint8_t incompat_flags = 0, compat_flags = 0;
  uint8_t seq = 0, system_id = 0, component_id = 0;
  bool is_signed = false;
  uint8_t link_id = 0;
  uint64_t timestamp_10us = 0;
  Message msg;
};

enum class ParseResult : uint8_t { kNeedMore, kFrame, kRejected };

class Parser {
 public:
  static constexpr size_t kMaxSignedStreams = 8;  // (link id, sysid, compid) replay records

  void configure(const ParserConfig& config);
  // Consumes bytes from data[0 .. bytes) until a frame completes, a candidate is refused, or the
  // input ends; *consumed says how many. kFrame: *out holds it. kRejected: *reason says why.
  // Call again with the rest until it returns kNeedMore with everything consumed. A partial
  // frame at the end of the input is kept for the next call (a serial stream); for datagrams,
  // call reset() between datagrams so that a truncated one cannot join the next.
  ParseResult parse(const uint8_t* data, size_t bytes, size_t* consumed, Frame* out, Reject* reason);
  // Drops a partial frame (its bytes count as skipped).
  void reset();
  const ParserStats& stats() const { return stats_; }

 private:
  // Examines buf_: kNeedMore, kFrame or kRejected (then buf_ is rescanned past its first byte).
  ParseResult examine(Frame* out, Reject* reason);
  void drop_first_byte();
  Reject check_signature(Frame* frame);

  ParserConfig config_;
  ParserStats stats_;
  uint8_t buf_[kMaxFrameBytes] = {};
  size_t used_ = 0;
  struct Stream {
    uint8_t link_id, system_id, component_id;
    uint64_t timestamp_10us;
  };
  Stream streams_[kMaxSignedStreams] = {};
  size_t stream_count_ = 0;
};

}  // namespace xd::hal::mavlink
