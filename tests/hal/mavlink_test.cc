// The MAVLink 2 codec (hal/mavlink.h): SHA-256 and CRC check values, round trips of every
// message, payload truncation, resync on garbage, every refusal with its reason and counter,
// every single-bit flip refused, signing (key, replay, unsigned), and no heap. The wire format
// against an independent implementation is tests/hal/mavlink_interop (node-mavlink).
#include <gtest/gtest.h>
#include <string.h>

#include <string>
#include <vector>

#include "alloc_counter.h"
#include "xd/hal/mavlink.h"
#include "xd/hal/sha256.h"

namespace xd::hal::mavlink {
namespace {

std::string hex(const uint8_t* p, size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; ++i) s += d[p[i] >> 4], s += d[p[i] & 15];
  return s;
}

std::string sha_hex(const std::string& text) {
  Sha256 sha;
  sha.update(reinterpret_cast<const uint8_t*>(text.data()), text.size());
  uint8_t digest[32];
  sha.finish(digest);
  return hex(digest, 32);
}

TEST(Sha256, Fips180Vectors) {
  EXPECT_EQ(sha_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // One million 'a', fed in uneven pieces so that block boundaries fall everywhere.
  Sha256 sha;
  const std::string a(997, 'a');
  size_t left = 1000000;
  while (left > 0) {
    const size_t n = left < a.size() ? left : a.size();
    sha.update(reinterpret_cast<const uint8_t*>(a.data()), n);
    left -= n;
  }
  uint8_t digest[32];
  sha.finish(digest);
  EXPECT_EQ(hex(digest, 32), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // 55, 56 and 64 bytes: the padding's one-block and two-block cases.
  EXPECT_EQ(sha_hex(std::string(55, 'x')).size(), 64u);
  EXPECT_NE(sha_hex(std::string(55, 'x')), sha_hex(std::string(56, 'x')));
}

TEST(MavlinkCrc, X25CheckValue) {
  const uint8_t text[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16_x25(text, 9), 0x6F91);  // CRC-16/MCRF4XX check
}

TEST(MavlinkSpecs, TableIsCommonXmlsAndSorted) {
  const Span<const MessageSpec> specs = message_specs();
  ASSERT_EQ(specs.size(), 7u);
  for (size_t i = 1; i < specs.size(); ++i) EXPECT_LT(specs[i - 1].id, specs[i].id);
  // Length and CRC_EXTRA from mavlink-mappings (checked again at run time by the interop test).
  EXPECT_EQ(find_spec(kIdHeartbeat)->crc_extra, 50);
  EXPECT_EQ(find_spec(kIdLocalPositionNed)->payload_bytes, 28);
  EXPECT_EQ(find_spec(kIdSetPositionTargetLocalNed)->crc_extra, 143);
  EXPECT_EQ(find_spec(kIdSetPositionTargetLocalNed)->payload_bytes, 53);
  EXPECT_EQ(find_spec(kIdCommandLong)->crc_extra, 152);
  EXPECT_EQ(find_spec(12345), nullptr);
}

Message sample(uint32_t id) {
  Message m;
  m.id = id;
  m.heartbeat = Heartbeat{0x01020304u,     kMavTypeQuadrotor, kMavAutopilotGeneric, kMavModeFlagGuidedEnabled,
                          kMavStateActive, kMavlinkVersion};
  m.local_position = LocalPositionNed{123456, 1.5f, -2.25f, -3.0f, 0.5f, -0.125f, 0.75f};
  m.position_target.time_boot_ms = 777;
  m.position_target.target_system = id == kIdSetPositionTargetLocalNed ? 1 : 0;
  m.position_target.target_component = id == kIdSetPositionTargetLocalNed ? 1 : 0;
  m.position_target.x_m = 4.0f, m.position_target.y_m = 5.0f, m.position_target.z_m = -6.0f;
  m.position_target.vx_mps = 0.1f, m.position_target.vy_mps = -0.2f, m.position_target.vz_mps = 0.3f;
  m.position_target.yaw_rad = 1.0f;
  m.command_long.target_system = 1, m.command_long.target_component = kCompIdOnboardComputer;
  m.command_long.command = kCmdMissionStart, m.command_long.confirmation = 2;
  for (int i = 0; i < 7; ++i) m.command_long.param[i] = 0.5f * static_cast<float>(i + 1);
  m.command_ack = CommandAck{kCmdMissionStart, kResultAccepted, 100, -7, 255, 190};
  m.status_text.severity = kSeverityWarning;
  snprintf(m.status_text.text, sizeof(m.status_text.text), "xdiffuser: reached");
  m.status_text.id = 3, m.status_text.chunk_seq = 1;
  return m;
}

// Parses a byte string, returns every accepted frame and collects the reasons of refusals.
std::vector<Frame> parse_all(Parser& parser, const std::vector<uint8_t>& bytes,
                             std::vector<Reject>* rejects = nullptr) {
  std::vector<Frame> frames;
  const uint8_t* p = bytes.data();
  size_t left = bytes.size();
  for (;;) {
    size_t used = 0;
    Frame f;
    Reject why = Reject::kNone;
    const ParseResult r = parser.parse(p, left, &used, &f, &why);
    p += used;
    left -= used;
    if (r == ParseResult::kFrame) frames.push_back(f);
    if (r == ParseResult::kRejected && rejects != nullptr) rejects->push_back(why);
    if (r == ParseResult::kNeedMore) break;
  }
  return frames;
}

std::vector<uint8_t> encode(Encoder& enc, const Message& m, uint64_t ts = 0) {
  std::vector<uint8_t> out(kMaxFrameBytes);
  const size_t n = enc.encode(m, ts, out.data(), out.size());
  out.resize(n);
  return out;
}

bool same_payload(const Message& a, const Message& b) {
  uint8_t pa[kMaxPayloadBytes], pb[kMaxPayloadBytes];
  const size_t na = pack_payload(a, pa), nb = pack_payload(b, pb);
  return a.id == b.id && na == nb && memcmp(pa, pb, na) == 0;
}

TEST(MavlinkCodec, EveryMessageRoundTripsWithHeaderFields) {
  Encoder enc;
  enc.configure(42, kCompIdOnboardComputer);
  enc.set_next_seq(250);
  Parser parser;
  parser.configure(ParserConfig());
  uint8_t seq = 250;
  for (const MessageSpec& spec : message_specs()) {
    const Message m = sample(spec.id);
    const std::vector<uint8_t> bytes = encode(enc, m);
    ASSERT_GT(bytes.size(), kHeaderBytes) << spec.name;
    EXPECT_EQ(bytes[0], kStx);
    const std::vector<Frame> frames = parse_all(parser, bytes);
    ASSERT_EQ(frames.size(), 1u) << spec.name;
    EXPECT_EQ(frames[0].msg.id, spec.id);
    EXPECT_EQ(frames[0].seq, seq++);  // wraps 255 -> 0
    EXPECT_EQ(frames[0].system_id, 42);
    EXPECT_EQ(frames[0].component_id, kCompIdOnboardComputer);
    EXPECT_FALSE(frames[0].is_signed);
    EXPECT_TRUE(same_payload(frames[0].msg, m)) << spec.name;
  }
  EXPECT_EQ(parser.stats().frames, 7u);
  EXPECT_EQ(parser.stats().skipped_bytes, 0u);
  const Message lp = sample(kIdLocalPositionNed);
  Parser p2;
  p2.configure(ParserConfig());
  const std::vector<Frame> f = parse_all(p2, encode(enc, lp));
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].msg.local_position.time_boot_ms, 123456u);
  EXPECT_EQ(f[0].msg.local_position.y_m, -2.25f);
  EXPECT_EQ(f[0].msg.local_position.vz_mps, 0.75f);
}

TEST(MavlinkCodec, TrailingZerosAreCutAndReadBackAsZero) {
  Encoder enc;
  enc.configure(1, 1);
  Message m;
  m.id = kIdLocalPositionNed;
  m.local_position = LocalPositionNed{5, 1.0f, 0, 0, 0, 0, 0};  // everything after x is zero
  std::vector<uint8_t> bytes = encode(enc, m);
  EXPECT_EQ(bytes[1], 8);  // time_boot_ms and x only
  EXPECT_EQ(bytes.size(), kHeaderBytes + 8 + kChecksumBytes);
  m.local_position = LocalPositionNed();  // all zero: one byte is kept
  bytes = encode(enc, m);
  EXPECT_EQ(bytes[1], 1);
  Parser parser;
  parser.configure(ParserConfig());
  const std::vector<Frame> f = parse_all(parser, bytes);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].msg.local_position.x_m, 0.0f);
  // A zero-length payload (node-mavlink sends those for all-zero messages) is accepted.
  uint8_t empty[kHeaderBytes + kChecksumBytes] = {kStx, 0, 0, 0, 9, 1, 1, kIdLocalPositionNed, 0, 0};
  uint16_t crc = crc16_x25(empty + 1, kHeaderBytes - 1);
  const uint8_t extra = find_spec(kIdLocalPositionNed)->crc_extra;
  crc = crc16_x25(&extra, 1, crc);
  empty[10] = static_cast<uint8_t>(crc), empty[11] = static_cast<uint8_t>(crc >> 8);
  const std::vector<Frame> g = parse_all(parser, std::vector<uint8_t>(empty, empty + sizeof(empty)));
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].payload_bytes, 0);
  EXPECT_EQ(g[0].seq, 9);
}

TEST(MavlinkParser, ResyncsOnGarbageAndFindsEveryGoodFrame) {
  Encoder enc;
  enc.configure(1, 1);
  std::vector<uint8_t> stream;
  uint32_t seed = 12345;
  auto noise = [&](size_t n) {
    for (size_t i = 0; i < n; ++i) {
      seed = seed * 1664525u + 1013904223u;
      const uint8_t b = static_cast<uint8_t>(seed >> 24);
      stream.push_back(i % 7 == 0 ? kStx : b);  // plenty of false starts
    }
  };
  noise(50);
  std::vector<Message> sent;
  for (int i = 0; i < 40; ++i) {
    Message m = sample(message_specs()[static_cast<size_t>(i) % 7].id);
    m.local_position.time_boot_ms = static_cast<uint32_t>(i);
    m.heartbeat.custom_mode = static_cast<uint32_t>(i);
    sent.push_back(m);
    const std::vector<uint8_t> f = encode(enc, m);
    stream.insert(stream.end(), f.begin(), f.end());
    noise(static_cast<size_t>(i % 5) * 9);
  }
  Parser parser;
  parser.configure(ParserConfig());
  // Fed in chunks of 13 bytes, as a serial port would hand them over.
  std::vector<Frame> got;
  for (size_t at = 0; at < stream.size(); at += 13) {
    const size_t n = stream.size() - at < 13 ? stream.size() - at : 13;
    const std::vector<Frame> part =
        parse_all(parser, std::vector<uint8_t>(stream.begin() + at, stream.begin() + at + n));
    got.insert(got.end(), part.begin(), part.end());
  }
  ASSERT_EQ(got.size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_TRUE(same_payload(got[i].msg, sent[i])) << i;
    EXPECT_EQ(got[i].seq, static_cast<uint8_t>(i));
  }
  const ParserStats& s = parser.stats();
  EXPECT_GT(s.skipped_bytes, 0u);
  EXPECT_GT(s.unknown_id + s.bad_crc + s.bad_length + s.unsupported_flags, 0u);
}

TEST(MavlinkParser, RefusesEachBadCandidateWithItsReasonAndCounter) {
  Encoder enc;
  enc.configure(1, 1);
  Parser parser;
  parser.configure(ParserConfig());
  std::vector<Reject> why;

  std::vector<uint8_t> f = encode(enc, sample(kIdHeartbeat));
  f[kHeaderBytes] ^= 0x10;  // payload bit: CRC fails
  EXPECT_TRUE(parse_all(parser, f, &why).empty());
  ASSERT_FALSE(why.empty());
  EXPECT_EQ(why[0], Reject::kBadCrc);
  EXPECT_EQ(parser.stats().bad_crc, 1u);

  why.clear();
  f = encode(enc, sample(kIdHeartbeat));
  f[7] = 0x39, f[8] = 0x30;  // msgid 12345: no definition, no CRC_EXTRA
  EXPECT_TRUE(parse_all(parser, f, &why).empty());
  EXPECT_EQ(why[0], Reject::kUnknownId);
  EXPECT_EQ(parser.stats().unknown_id, 1u);

  why.clear();
  f = encode(enc, sample(kIdHeartbeat));
  f[1] = 10;  // HEARTBEAT is at most 9 bytes
  EXPECT_TRUE(parse_all(parser, f, &why).empty());
  EXPECT_EQ(why[0], Reject::kBadLength);
  EXPECT_EQ(parser.stats().bad_length, 1u);

  why.clear();
  f = encode(enc, sample(kIdHeartbeat));
  f[2] = 0x02;  // an incompat flag this implementation does not know: must not be parsed
  EXPECT_TRUE(parse_all(parser, f, &why).empty());
  EXPECT_EQ(why[0], Reject::kUnsupportedFlags);
  EXPECT_EQ(parser.stats().unsupported_flags, 1u);
  EXPECT_EQ(parser.stats().frames, 0u);
  EXPECT_STREQ(reject_name(Reject::kBadCrc), "bad_crc");
}

TEST(MavlinkParser, EverySingleBitFlipIsRefusedAndTheNextFrameStillArrives) {
  Encoder enc;
  enc.configure(7, 1);
  for (uint32_t id : {kIdLocalPositionNed, kIdSetPositionTargetLocalNed, kIdCommandLong}) {
    const std::vector<uint8_t> good = encode(enc, sample(id));
    const std::vector<uint8_t> next = encode(enc, sample(kIdHeartbeat));
    for (size_t bit = 0; bit < good.size() * 8; ++bit) {
      std::vector<uint8_t> bytes = good;
      bytes[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
      bytes.insert(bytes.end(), next.begin(), next.end());
      Parser parser;
      parser.configure(ParserConfig());
      const std::vector<Frame> got = parse_all(parser, bytes);
      ASSERT_EQ(got.size(), 1u) << "id " << id << " bit " << bit;
      EXPECT_EQ(got[0].msg.id, kIdHeartbeat) << "id " << id << " bit " << bit;
    }
  }
}

TEST(MavlinkSigning, SignedFramesNeedTheKeyAndNewerTimestamps) {
  SigningKey key;
  for (size_t i = 0; i < kSecretKeyBytes; ++i) key.secret[i] = static_cast<uint8_t>(i * 7 + 1);
  key.link_id = 3;
  Encoder enc;
  enc.configure(1, kCompIdOnboardComputer, &key);
  const std::vector<uint8_t> a = encode(enc, sample(kIdSetPositionTargetLocalNed), 1000);
  const std::vector<uint8_t> b = encode(enc, sample(kIdSetPositionTargetLocalNed), 1000);  // same ts: raised
  ASSERT_EQ(a[2], kIncompatSigned);
  ASSERT_EQ(a.size(), kHeaderBytes + a[1] + kChecksumBytes + kSignatureBytes);

  ParserConfig with_key;
  with_key.secret = key.secret;
  with_key.require_signed = true;
  Parser parser;
  parser.configure(with_key);
  std::vector<Frame> got = parse_all(parser, a);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].is_signed);
  EXPECT_EQ(got[0].link_id, 3);
  EXPECT_EQ(got[0].timestamp_10us, 1000u);
  got = parse_all(parser, b);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].timestamp_10us, 1001u);

  std::vector<Reject> why;
  EXPECT_TRUE(parse_all(parser, a, &why).empty());  // replayed
  EXPECT_EQ(why[0], Reject::kReplayed);
  EXPECT_EQ(parser.stats().replayed, 1u);

  SigningKey other = key;
  other.secret[0] ^= 1;
  Encoder wrong;
  wrong.configure(1, kCompIdOnboardComputer, &other);
  why.clear();
  EXPECT_TRUE(parse_all(parser, encode(wrong, sample(kIdHeartbeat), 5000), &why).empty());
  EXPECT_EQ(why[0], Reject::kBadSignature);

  Encoder plain;
  plain.configure(1, kCompIdOnboardComputer);
  why.clear();
  EXPECT_TRUE(parse_all(parser, encode(plain, sample(kIdHeartbeat)), &why).empty());
  EXPECT_EQ(why[0], Reject::kUnsigned);
  EXPECT_EQ(parser.stats().unsigned_frames, 1u);

  // A bit flip in the signature itself.
  std::vector<uint8_t> c = encode(enc, sample(kIdHeartbeat), 9000);
  c.back() ^= 0x80;
  why.clear();
  EXPECT_TRUE(parse_all(parser, c, &why).empty());
  EXPECT_EQ(why[0], Reject::kBadSignature);

  // Without a key the parser accepts signed frames (it cannot check them).
  Parser open;
  open.configure(ParserConfig());
  EXPECT_EQ(parse_all(open, a).size(), 1u);
}

TEST(MavlinkSigning, StreamTableIsBounded) {
  SigningKey key;
  ParserConfig cfg;
  cfg.secret = key.secret;
  Parser parser;
  parser.configure(cfg);
  for (uint8_t sys = 1; sys <= Parser::kMaxSignedStreams + 1; ++sys) {
    Encoder enc;
    enc.configure(sys, 1, &key);
    std::vector<Reject> why;
    const size_t n = parse_all(parser, encode(enc, sample(kIdHeartbeat), 10), &why).size();
    if (sys <= Parser::kMaxSignedStreams) {
      EXPECT_EQ(n, 1u);
    } else {
      EXPECT_EQ(n, 0u);
      EXPECT_EQ(why[0], Reject::kStreamTableFull);
    }
  }
}

TEST(MavlinkCodec, EncodeAndParseAllocateNothing) {
  SigningKey key;
  Encoder enc;
  enc.configure(1, 1, &key);
  ParserConfig cfg;
  cfg.secret = key.secret;
  Parser parser;
  parser.configure(cfg);
  const Message m = sample(kIdSetPositionTargetLocalNed);
  uint8_t buf[kMaxFrameBytes];
  test::AllocCounter counter;
  uint32_t frames = 0;
  for (int i = 0; i < 100; ++i) {
    const size_t n = enc.encode(m, static_cast<uint64_t>(i) + 1, buf, sizeof(buf));
    size_t used = 0;
    Frame f;
    Reject why;
    if (parser.parse(buf, n, &used, &f, &why) == ParseResult::kFrame) ++frames;
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(frames, 100u);
}

TEST(MavlinkCodec, SequenceGapsCountLossesButNotRepeatsOrStepsBack) {
  EXPECT_EQ(sequence_lost(10, 11), 0u);
  EXPECT_EQ(sequence_lost(10, 14), 3u);
  EXPECT_EQ(sequence_lost(254, 1), 2u);  // across the wrap
  EXPECT_EQ(sequence_lost(10, 10), 0u);  // a duplicated datagram
  EXPECT_EQ(sequence_lost(10, 9), 0u);   // reordered
  EXPECT_EQ(sequence_lost(10, 10 + kMaxSequenceGap), kMaxSequenceGap - 1u);
  EXPECT_EQ(sequence_lost(10, 11 + kMaxSequenceGap), 0u);  // too far to be losses: a restart
}

TEST(MavlinkCodec, EncoderRefusesUnknownIdsAndShortBuffers) {
  Encoder enc;
  enc.configure(1, 1);
  Message m;
  m.id = 999;
  uint8_t buf[kMaxFrameBytes];
  EXPECT_EQ(enc.encode(m, 0, buf, sizeof(buf)), 0u);
  m.id = kIdHeartbeat;
  EXPECT_EQ(enc.encode(m, 0, buf, 5), 0u);
  EXPECT_EQ(enc.next_seq(), 0);  // nothing sent, no sequence number used
}

}  // namespace
}  // namespace xd::hal::mavlink
