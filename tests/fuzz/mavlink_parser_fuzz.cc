// Fuzzes the MAVLink 2 stream parser. Byte 0 picks the mode (bit 0: reseal every candidate's
// CRC so that the decode and the signature checks behind it are reached; bit 1: a parser that
// checks signatures with a fixed key and requires them), byte 1 the chunk size the rest is fed
// in (1..32 bytes, as a serial port hands them over). Whatever is accepted must be a known
// message within its length, and must survive a re-encode and a second parse unchanged.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <vector>

#include "xd/hal/mavlink.h"

namespace {

using namespace xd::hal::mavlink;

constexpr uint8_t kKey[kSecretKeyBytes] = {1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16,
                                           17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32};

void check_accepted(const Frame& f) {
  const MessageSpec* spec = find_spec(f.msg.id);
  if (spec == nullptr || f.payload_bytes > spec->payload_bytes) __builtin_trap();
  uint8_t payload[kMaxPayloadBytes];
  if (pack_payload(f.msg, payload) != spec->payload_bytes) __builtin_trap();
  Encoder enc;
  enc.configure(f.system_id, f.component_id);
  enc.set_next_seq(f.seq);
  uint8_t frame[kMaxFrameBytes];
  const size_t n = enc.encode(f.msg, 0, frame, sizeof(frame));
  if (n == 0) __builtin_trap();
  Parser again;
  again.configure(ParserConfig());
  size_t used = 0;
  Frame g;
  Reject why;
  if (again.parse(frame, n, &used, &g, &why) != ParseResult::kFrame || used != n) __builtin_trap();
  uint8_t payload2[kMaxPayloadBytes];
  (void)pack_payload(g.msg, payload2);
  if (memcmp(payload, payload2, spec->payload_bytes) != 0 || g.seq != f.seq) __builtin_trap();
}

// Writes a valid CRC into every place a frame could start, when its header names a known id.
void reseal(std::vector<uint8_t>& b) {
  for (size_t i = 0; i + kHeaderBytes <= b.size(); ++i) {
    if (b[i] != kStx) continue;
    const MessageSpec* spec =
        find_spec(uint32_t{b[i + 7]} | (uint32_t{b[i + 8]} << 8) | (uint32_t{b[i + 9]} << 16));
    const size_t len = b[i + 1];
    if (spec == nullptr || i + kHeaderBytes + len + kChecksumBytes > b.size()) continue;
    uint16_t crc = crc16_x25(&b[i + 1], kHeaderBytes - 1 + len);
    crc = crc16_x25(&spec->crc_extra, 1, crc);
    b[i + kHeaderBytes + len] = static_cast<uint8_t>(crc);
    b[i + kHeaderBytes + len + 1] = static_cast<uint8_t>(crc >> 8);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint8_t mode = data[0];
  const size_t chunk = data[1] % 32 + 1;
  std::vector<uint8_t> bytes(data + 2, data + size);
  if ((mode & 1) != 0) reseal(bytes);
  ParserConfig config;
  if ((mode & 2) != 0) {
    config.secret = kKey;
    config.require_signed = true;
  }
  Parser parser;
  parser.configure(config);
  uint32_t accepted = 0, rejected = 0;
  for (size_t at = 0; at <= bytes.size(); at += chunk) {
    const uint8_t* p = bytes.data() + at;
    size_t left = at + chunk <= bytes.size() ? chunk : bytes.size() - at;
    for (;;) {
      size_t used = 0;
      Frame f;
      Reject why = Reject::kNone;
      const ParseResult r = parser.parse(p, left, &used, &f, &why);
      if (used > left) __builtin_trap();
      p += used;
      left -= used;
      if (r == ParseResult::kFrame) {
        check_accepted(f);
        ++accepted;
      } else if (r == ParseResult::kRejected) {
        if (why == Reject::kNone || reject_name(why)[0] == '?') __builtin_trap();
        ++rejected;
      } else {
        if (left != 0) __builtin_trap();
        break;
      }
    }
  }
  const ParserStats& s = parser.stats();
  const uint32_t counted = s.unsupported_flags + s.unknown_id + s.bad_length + s.bad_crc + s.unsigned_frames +
                           s.bad_signature + s.replayed + s.stream_table_full;
  if (s.frames != accepted || counted != rejected) __builtin_trap();
  return 0;
}
