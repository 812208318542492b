#include "xd/hal/mavlink.h"

#include <string.h>

#include "xd/hal/sha256.h"

namespace xd::hal::mavlink {

namespace {

// common.xml / minimal.xml, as in the npm package mavlink-mappings 1.0.21 (PAYLOAD_LENGTH and
// MAGIC_NUMBER of each class); ordered by id.
constexpr MessageSpec kSpecs[] = {
    {kIdHeartbeat, 9, 50, "HEARTBEAT"},
    {kIdLocalPositionNed, 28, 185, "LOCAL_POSITION_NED"},
    {kIdCommandLong, 33, 152, "COMMAND_LONG"},
    {kIdCommandAck, 10, 143, "COMMAND_ACK"},
    {kIdSetPositionTargetLocalNed, 53, 143, "SET_POSITION_TARGET_LOCAL_NED"},
    {kIdPositionTargetLocalNed, 51, 140, "POSITION_TARGET_LOCAL_NED"},
    {kIdStatusText, 54, 83, "STATUSTEXT"},
};

// Little-endian field access, independent of the host's byte order.
void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
void put_f32(uint8_t* p, float v) {
  uint32_t bits;
  memcpy(&bits, &v, 4);
  put_u32(p, bits);
}
uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get_u32(const uint8_t* p) {
  return uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
}
float get_f32(const uint8_t* p) {
  const uint32_t bits = get_u32(p);
  float v;
  memcpy(&v, &bits, 4);
  return v;
}

// The shared layout of 84 and 85: time, 11 floats, type_mask; then 84's targets and frame.
void pack_target(const PositionTargetLocalNed& t, uint8_t* p) {
  put_u32(p, t.time_boot_ms);
  const float f[11] = {t.x_m,      t.y_m,      t.z_m,      t.vx_mps,  t.vy_mps,        t.vz_mps,
                       t.afx_mps2, t.afy_mps2, t.afz_mps2, t.yaw_rad, t.yaw_rate_radps};
  for (int i = 0; i < 11; ++i) put_f32(p + 4 + 4 * i, f[i]);
  put_u16(p + 48, t.type_mask);
}
void unpack_target(const uint8_t* p, PositionTargetLocalNed* t) {
  t->time_boot_ms = get_u32(p);
  float* f[11] = {&t->x_m,      &t->y_m,      &t->z_m,      &t->vx_mps,  &t->vy_mps,        &t->vz_mps,
                  &t->afx_mps2, &t->afy_mps2, &t->afz_mps2, &t->yaw_rad, &t->yaw_rate_radps};
  for (int i = 0; i < 11; ++i) *f[i] = get_f32(p + 4 + 4 * i);
  t->type_mask = get_u16(p + 48);
}

}  // namespace

Span<const MessageSpec> message_specs() {
  return Span<const MessageSpec>(kSpecs, sizeof(kSpecs) / sizeof(kSpecs[0]));
}

const MessageSpec* find_spec(uint32_t id) {
  for (const MessageSpec& s : kSpecs) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

uint16_t crc16_x25(const uint8_t* data, size_t bytes, uint16_t crc) {
  for (size_t i = 0; i < bytes; ++i) {
    uint8_t tmp = static_cast<uint8_t>(data[i] ^ static_cast<uint8_t>(crc & 0xFF));
    tmp = static_cast<uint8_t>(tmp ^ (tmp << 4));
    crc = static_cast<uint16_t>((crc >> 8) ^ (uint16_t{tmp} << 8) ^ (uint16_t{tmp} << 3) ^ (tmp >> 4));
  }
  return crc;
}

size_t pack_payload(const Message& msg, uint8_t* p) {
  const MessageSpec* spec = find_spec(msg.id);
  if (spec == nullptr) return 0;
  memset(p, 0, spec->payload_bytes);
  switch (msg.id) {
    case kIdHeartbeat: {
      const Heartbeat& h = msg.heartbeat;
      put_u32(p, h.custom_mode);
      p[4] = h.type, p[5] = h.autopilot, p[6] = h.base_mode, p[7] = h.system_status;
      p[8] = h.mavlink_version;
      break;
    }
    case kIdLocalPositionNed: {
      const LocalPositionNed& l = msg.local_position;
      put_u32(p, l.time_boot_ms);
      const float f[6] = {l.x_m, l.y_m, l.z_m, l.vx_mps, l.vy_mps, l.vz_mps};
      for (int i = 0; i < 6; ++i) put_f32(p + 4 + 4 * i, f[i]);
      break;
    }
    case kIdCommandLong: {
      const CommandLong& c = msg.command_long;
      for (int i = 0; i < 7; ++i) put_f32(p + 4 * i, c.param[i]);
      put_u16(p + 28, c.command);
      p[30] = c.target_system, p[31] = c.target_component, p[32] = c.confirmation;
      break;
    }
    case kIdCommandAck: {
      const CommandAck& a = msg.command_ack;
      put_u16(p, a.command);
      p[2] = a.result, p[3] = a.progress;
      put_u32(p + 4, static_cast<uint32_t>(a.result_param2));
      p[8] = a.target_system, p[9] = a.target_component;
      break;
    }
    case kIdSetPositionTargetLocalNed:
      pack_target(msg.position_target, p);
      p[50] = msg.position_target.target_system;
      p[51] = msg.position_target.target_component;
      p[52] = msg.position_target.coordinate_frame;
      break;
    case kIdPositionTargetLocalNed:
      pack_target(msg.position_target, p);
      p[50] = msg.position_target.coordinate_frame;
      break;
    case kIdStatusText:
      p[0] = msg.status_text.severity;
      memcpy(p + 1, msg.status_text.text, 50);
      put_u16(p + 51, msg.status_text.id);
      p[53] = msg.status_text.chunk_seq;
      break;
    default: return 0;
  }
  return spec->payload_bytes;
}

Status unpack_payload(uint32_t id, const uint8_t* payload, size_t bytes, Message* msg) {
  const MessageSpec* spec = find_spec(id);
  if (spec == nullptr) return Status::kNotFound;
  if (bytes > spec->payload_bytes) return Status::kInvalidArgument;
  uint8_t p[kMaxPayloadBytes];
  memcpy(p, payload, bytes);
  memset(p + bytes, 0, spec->payload_bytes - bytes);  // the truncated tail reads as zero
  msg->id = id;
  switch (id) {
    case kIdHeartbeat: {
      Heartbeat& h = msg->heartbeat;
      h.custom_mode = get_u32(p);
      h.type = p[4], h.autopilot = p[5], h.base_mode = p[6], h.system_status = p[7];
      h.mavlink_version = p[8];
      break;
    }
    case kIdLocalPositionNed: {
      LocalPositionNed& l = msg->local_position;
      l.time_boot_ms = get_u32(p);
      float* f[6] = {&l.x_m, &l.y_m, &l.z_m, &l.vx_mps, &l.vy_mps, &l.vz_mps};
      for (int i = 0; i < 6; ++i) *f[i] = get_f32(p + 4 + 4 * i);
      break;
    }
    case kIdCommandLong: {
      CommandLong& c = msg->command_long;
      for (int i = 0; i < 7; ++i) c.param[i] = get_f32(p + 4 * i);
      c.command = get_u16(p + 28);
      c.target_system = p[30], c.target_component = p[31], c.confirmation = p[32];
      break;
    }
    case kIdCommandAck: {
      CommandAck& a = msg->command_ack;
      a.command = get_u16(p);
      a.result = p[2], a.progress = p[3];
      a.result_param2 = static_cast<int32_t>(get_u32(p + 4));
      a.target_system = p[8], a.target_component = p[9];
      break;
    }
    case kIdSetPositionTargetLocalNed:
      unpack_target(p, &msg->position_target);
      msg->position_target.target_system = p[50];
      msg->position_target.target_component = p[51];
      msg->position_target.coordinate_frame = p[52];
      break;
    case kIdPositionTargetLocalNed:
      unpack_target(p, &msg->position_target);
      msg->position_target.target_system = msg->position_target.target_component = 0;
      msg->position_target.coordinate_frame = p[50];
      break;
    case kIdStatusText:
      msg->status_text.severity = p[0];
      memcpy(msg->status_text.text, p + 1, 50);
      msg->status_text.id = get_u16(p + 51);
      msg->status_text.chunk_seq = p[53];
      break;
    default: return Status::kNotFound;
  }
  return Status::kOk;
}

void signature48(const uint8_t* secret, const uint8_t* frame, size_t bytes, uint8_t out[6]) {
  Sha256 sha;
  sha.update(secret, kSecretKeyBytes);
  sha.update(frame, bytes);
  uint8_t digest[Sha256::kDigestBytes];
  sha.finish(digest);
  memcpy(out, digest, 6);
}

// ---- encoder ------------------------------------------------------------------------------
void Encoder::configure(uint8_t system_id, uint8_t component_id, const SigningKey* signing) {
  system_id_ = system_id;
  component_id_ = component_id;
  seq_ = 0;
  signing_ = signing != nullptr;
  key_ = signing != nullptr ? *signing : SigningKey();
  last_timestamp_10us_ = 0;
}

size_t Encoder::encode(const Message& msg, uint64_t timestamp_10us, uint8_t* out, size_t out_bytes) {
  const MessageSpec* spec = find_spec(msg.id);
  if (spec == nullptr) return 0;
  uint8_t payload[kMaxPayloadBytes];
  size_t len = pack_payload(msg, payload);
  while (len > 1 && payload[len - 1] == 0) --len;  // trailing zeros cut, the first byte kept
  const size_t total = kHeaderBytes + len + kChecksumBytes + (signing_ ? kSignatureBytes : 0);
  if (out == nullptr || out_bytes < total) return 0;
  out[0] = kStx;
  out[1] = static_cast<uint8_t>(len);
  out[2] = signing_ ? kIncompatSigned : 0;
  out[3] = 0;
  out[4] = seq_;
  out[5] = system_id_;
  out[6] = component_id_;
  out[7] = static_cast<uint8_t>(msg.id);
  out[8] = static_cast<uint8_t>(msg.id >> 8);
  out[9] = static_cast<uint8_t>(msg.id >> 16);
  memcpy(out + kHeaderBytes, payload, len);
  uint16_t crc = crc16_x25(out + 1, kHeaderBytes - 1 + len);
  crc = crc16_x25(&spec->crc_extra, 1, crc);
  put_u16(out + kHeaderBytes + len, crc);
  if (signing_) {
    uint64_t ts = timestamp_10us & 0xFFFFFFFFFFFFull;
    if (ts <= last_timestamp_10us_) ts = last_timestamp_10us_ + 1;
    last_timestamp_10us_ = ts;
    uint8_t* sig = out + kHeaderBytes + len + kChecksumBytes;
    sig[0] = key_.link_id;
    for (int i = 0; i < 6; ++i) sig[1 + i] = static_cast<uint8_t>(ts >> (8 * i));
    signature48(key_.secret, out, total - 6, sig + 7);
  }
  ++seq_;
  return total;
}

// ---- parser -------------------------------------------------------------------------------
const char* reject_name(Reject reject) {
  switch (reject) {
    case Reject::kNone: return "none";
    case Reject::kUnsupportedFlags: return "unsupported_flags";
    case Reject::kUnknownId: return "unknown_id";
    case Reject::kBadLength: return "bad_length";
    case Reject::kBadCrc: return "bad_crc";
    case Reject::kUnsigned: return "unsigned";
    case Reject::kBadSignature: return "bad_signature";
    case Reject::kReplayed: return "replayed";
    case Reject::kStreamTableFull: return "stream_table_full";
  }
  return "?";
}

void Parser::configure(const ParserConfig& config) {
  config_ = config;
  stats_ = ParserStats();
  used_ = 0;
  stream_count_ = 0;
}

void Parser::reset() {
  stats_.skipped_bytes += static_cast<uint32_t>(used_);
  used_ = 0;
}

void Parser::drop_first_byte() {
  memmove(buf_, buf_ + 1, used_ - 1);
  --used_;
  ++stats_.skipped_bytes;
}

Reject Parser::check_signature(Frame* frame) {
  if (!frame->is_signed) {
    return config_.secret != nullptr && config_.require_signed ? Reject::kUnsigned : Reject::kNone;
  }
  if (config_.secret == nullptr) return Reject::kNone;
  const size_t total = kHeaderBytes + frame->payload_bytes + kChecksumBytes + kSignatureBytes;
  uint8_t expect[6];
  signature48(config_.secret, buf_, total - 6, expect);
  if (memcmp(expect, buf_ + total - 6, 6) != 0) return Reject::kBadSignature;
  for (size_t i = 0; i < stream_count_; ++i) {
    Stream& s = streams_[i];
    if (s.link_id == frame->link_id && s.system_id == frame->system_id &&
        s.component_id == frame->component_id) {
      if (frame->timestamp_10us <= s.timestamp_10us) return Reject::kReplayed;
      s.timestamp_10us = frame->timestamp_10us;
      return Reject::kNone;
    }
  }
  if (stream_count_ == kMaxSignedStreams) return Reject::kStreamTableFull;
  streams_[stream_count_++] = {frame->link_id, frame->system_id, frame->component_id, frame->timestamp_10us};
  return Reject::kNone;
}

ParseResult Parser::examine(Frame* out, Reject* reason) {
  for (;;) {
    size_t skip = 0;
    while (skip < used_ && buf_[skip] != kStx) ++skip;
    if (skip > 0) {
      memmove(buf_, buf_ + skip, used_ - skip);
      used_ -= skip;
      stats_.skipped_bytes += static_cast<uint32_t>(skip);
    }
    if (used_ < kHeaderBytes) return ParseResult::kNeedMore;
    Reject why = Reject::kNone;
    const uint8_t len = buf_[1];
    const uint8_t flags = buf_[2];
    const uint32_t id = uint32_t{buf_[7]} | (uint32_t{buf_[8]} << 8) | (uint32_t{buf_[9]} << 16);
    const MessageSpec* spec = find_spec(id);
    const bool is_signed = (flags & kIncompatSigned) != 0;
    const size_t total = kHeaderBytes + len + kChecksumBytes + (is_signed ? kSignatureBytes : 0);
    if ((flags & ~kIncompatSigned) != 0) {
      why = Reject::kUnsupportedFlags;
    } else if (spec == nullptr) {
      why = Reject::kUnknownId;
    } else if (len > spec->payload_bytes) {
      why = Reject::kBadLength;
    } else if (used_ < total) {
      return ParseResult::kNeedMore;
    } else {
      uint16_t crc = crc16_x25(buf_ + 1, kHeaderBytes - 1 + len);
      crc = crc16_x25(&spec->crc_extra, 1, crc);
      if (crc != get_u16(buf_ + kHeaderBytes + len)) {
        why = Reject::kBadCrc;
      } else {
        Frame f;
        f.payload_bytes = len;
        f.incompat_flags = flags;
        f.compat_flags = buf_[3];
        f.seq = buf_[4];
        f.system_id = buf_[5];
        f.component_id = buf_[6];
        f.is_signed = is_signed;
        if (is_signed) {
          const uint8_t* sig = buf_ + kHeaderBytes + len + kChecksumBytes;
          f.link_id = sig[0];
          for (int i = 0; i < 6; ++i) f.timestamp_10us |= uint64_t{sig[1 + i]} << (8 * i);
        }
        why = check_signature(&f);
        if (why == Reject::kNone) {
          (void)unpack_payload(id, buf_ + kHeaderBytes, len, &f.msg);  // id and length checked above
          *out = f;
          memmove(buf_, buf_ + total, used_ - total);
          used_ -= total;
          ++stats_.frames;
          return ParseResult::kFrame;
        }
      }
    }
    switch (why) {
      case Reject::kUnsupportedFlags: ++stats_.unsupported_flags; break;
      case Reject::kUnknownId: ++stats_.unknown_id; break;
      case Reject::kBadLength: ++stats_.bad_length; break;
      case Reject::kBadCrc: ++stats_.bad_crc; break;
      case Reject::kUnsigned: ++stats_.unsigned_frames; break;
      case Reject::kBadSignature: ++stats_.bad_signature; break;
      case Reject::kReplayed: ++stats_.replayed; break;
      case Reject::kStreamTableFull: ++stats_.stream_table_full; break;
      case Reject::kNone: break;
    }
    drop_first_byte();
    *reason = why;
    return ParseResult::kRejected;
  }
}

ParseResult Parser::parse(const uint8_t* data, size_t bytes, size_t* consumed, Frame* out, Reject* reason) {
  *consumed = 0;
  *reason = Reject::kNone;
  for (;;) {
    const ParseResult r = examine(out, reason);
    if (r != ParseResult::kNeedMore) return r;
    if (*consumed == bytes) return ParseResult::kNeedMore;
    // examine() always decides once the buffer holds a whole maximal frame, so there is room.
    size_t take = bytes - *consumed;
    if (take > kMaxFrameBytes - used_) take = kMaxFrameBytes - used_;
    memcpy(buf_ + used_, data + *consumed, take);
    used_ += take;
    *consumed += take;
  }
}

}  // namespace xd::hal::mavlink
