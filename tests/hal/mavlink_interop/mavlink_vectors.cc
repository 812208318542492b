// xd_mavlink_vectors: our side of the MAVLink wire check against node-mavlink (interop.js).
//   specs        prints the codec's message table (id, name, payload length, CRC_EXTRA) as JSON
//   emit         prints frames encoded by our codec, unsigned and signed, with the field values
//                they carry (common.xml field names), as JSON
//   check FILE   parses every frame of FILE (JSON written by node-mavlink) with our parser and
//                compares the header, signature data and every field; exit 1 on any difference
// The signing key is SHA-256("xdiffuser interop key"), as node-mavlink's
// MavLinkPacketSignature.key() derives one from a passphrase.
#include <stdio.h>
#include <string.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "xd/hal/mavlink.h"
#include "xd/hal/sha256.h"

namespace {

using namespace xd::hal::mavlink;
using nlohmann::json;

void interop_key(uint8_t* secret) {
  const char* pass = "xdiffuser interop key";
  xd::hal::Sha256 sha;
  sha.update(reinterpret_cast<const uint8_t*>(pass), strlen(pass));
  sha.finish(secret);
}

std::string hex(const uint8_t* p, size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; ++i) s += d[p[i] >> 4], s += d[p[i] & 15];
  return s;
}

std::vector<uint8_t> unhex(const std::string& s) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < s.size(); i += 2)
    out.push_back(static_cast<uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
  return out;
}

// A float as JSON: its exact value as a double (node-mavlink reads float32 into a double too).
double f(float v) { return static_cast<double>(v); }

json fields_of(const Message& m) {
  switch (m.id) {
    case kIdHeartbeat: {
      const Heartbeat& h = m.heartbeat;
      return {{"custom_mode", h.custom_mode},     {"type", h.type},
              {"autopilot", h.autopilot},         {"base_mode", h.base_mode},
              {"system_status", h.system_status}, {"mavlink_version", h.mavlink_version}};
    }
    case kIdLocalPositionNed: {
      const LocalPositionNed& l = m.local_position;
      return {{"time_boot_ms", l.time_boot_ms},
              {"x", f(l.x_m)},
              {"y", f(l.y_m)},
              {"z", f(l.z_m)},
              {"vx", f(l.vx_mps)},
              {"vy", f(l.vy_mps)},
              {"vz", f(l.vz_mps)}};
    }
    case kIdCommandLong: {
      const CommandLong& c = m.command_long;
      json j = {{"command", c.command},
                {"target_system", c.target_system},
                {"target_component", c.target_component},
                {"confirmation", c.confirmation}};
      for (int i = 0; i < 7; ++i) j["param" + std::to_string(i + 1)] = f(c.param[i]);
      return j;
    }
    case kIdCommandAck: {
      const CommandAck& a = m.command_ack;
      return {{"command", a.command},
              {"result", a.result},
              {"progress", a.progress},
              {"result_param2", a.result_param2},
              {"target_system", a.target_system},
              {"target_component", a.target_component}};
    }
    case kIdSetPositionTargetLocalNed:
    case kIdPositionTargetLocalNed: {
      const PositionTargetLocalNed& t = m.position_target;
      json j = {{"time_boot_ms", t.time_boot_ms},
                {"x", f(t.x_m)},
                {"y", f(t.y_m)},
                {"z", f(t.z_m)},
                {"vx", f(t.vx_mps)},
                {"vy", f(t.vy_mps)},
                {"vz", f(t.vz_mps)},
                {"afx", f(t.afx_mps2)},
                {"afy", f(t.afy_mps2)},
                {"afz", f(t.afz_mps2)},
                {"yaw", f(t.yaw_rad)},
                {"yaw_rate", f(t.yaw_rate_radps)},
                {"type_mask", t.type_mask},
                {"coordinate_frame", t.coordinate_frame}};
      if (m.id == kIdSetPositionTargetLocalNed) {
        j["target_system"] = t.target_system;
        j["target_component"] = t.target_component;
      }
      return j;
    }
    case kIdStatusText: {
      const StatusText& s = m.status_text;
      return {{"severity", s.severity},
              {"text", std::string(s.text, strnlen(s.text, sizeof(s.text)))},
              {"id", s.id},
              {"chunk_seq", s.chunk_seq}};
    }
    default: return json::object();
  }
}

struct Vector {
  const char* name;
  Message msg;
  bool sign;
};

std::vector<Vector> vectors() {
  std::vector<Vector> v;
  Message m;
  m.id = kIdHeartbeat;
  m.heartbeat = Heartbeat{0x00050302u, kMavTypeOnboardController, kMavAutopilotInvalid,
                          0,           kMavStateActive,           kMavlinkVersion};
  v.push_back({"heartbeat_companion", m, false});
  v.push_back({"heartbeat_companion_signed", m, true});
  m.heartbeat = Heartbeat{0xFFFFFFFFu,
                          kMavTypeQuadrotor,
                          kMavAutopilotGeneric,
                          kMavModeFlagCustomModeEnabled | kMavModeFlagGuidedEnabled | kMavModeFlagSafetyArmed,
                          kMavStateCritical,
                          kMavlinkVersion};
  v.push_back({"heartbeat_vehicle", m, false});

  m = Message();
  m.id = kIdLocalPositionNed;
  m.local_position = LocalPositionNed{4294967295u, 1.0f / 3.0f, -9.875f, -1.0e-7f, 4.99f, -5.0f, 1.5e30f};
  v.push_back({"local_position", m, false});
  m.local_position = LocalPositionNed{1234, 2.5f, 0, 0, 0, 0, 0};  // truncated to 8 bytes
  v.push_back({"local_position_truncated", m, false});
  m.local_position = LocalPositionNed();  // all zero: 1 byte kept
  v.push_back({"local_position_zero", m, false});

  m = Message();
  m.id = kIdSetPositionTargetLocalNed;
  PositionTargetLocalNed& t = m.position_target;
  t.time_boot_ms = 987654;
  t.target_system = 1, t.target_component = kCompIdAutopilot;
  t.x_m = 3.25f, t.y_m = 1.75f, t.z_m = -2.5f, t.vx_mps = 0.4f, t.vy_mps = -0.3f, t.vz_mps = 0.05f;
  v.push_back({"set_position_target", m, false});
  v.push_back({"set_position_target_signed", m, true});
  t.afx_mps2 = -1.0f, t.afy_mps2 = 2.0f, t.afz_mps2 = 9.81f, t.yaw_rad = 3.14159f, t.yaw_rate_radps = -0.5f;
  t.type_mask = 0x0FFF, t.coordinate_frame = 7;
  v.push_back({"set_position_target_all_fields", m, false});

  m = Message();
  m.id = kIdPositionTargetLocalNed;
  m.position_target.time_boot_ms = 55, m.position_target.x_m = -4.0f, m.position_target.vz_mps = 1.0f;
  v.push_back({"position_target", m, false});

  m = Message();
  m.id = kIdCommandLong;
  m.command_long.target_system = 1, m.command_long.target_component = kCompIdOnboardComputer;
  m.command_long.command = kCmdMissionStart;
  v.push_back({"command_mission_start", m, false});
  m.command_long.command = kCmdUser1, m.command_long.confirmation = 3;
  m.command_long.param[0] = 3, m.command_long.param[1] = 5, m.command_long.param[6] = -0.25f;
  v.push_back({"command_user1_abort_signed", m, true});

  m = Message();
  m.id = kIdCommandAck;
  m.command_ack = CommandAck{kCmdMissionStart, kResultAccepted, 0, 0, 0, 0};  // extensions cut
  v.push_back({"command_ack", m, false});
  m.command_ack = CommandAck{kCmdUser1, kResultDenied, 200, -123456, 255, kCompIdMissionPlanner};
  v.push_back({"command_ack_extensions", m, true});

  m = Message();
  m.id = kIdStatusText;
  m.status_text.severity = kSeverityInfo;
  snprintf(m.status_text.text, sizeof(m.status_text.text), "xdiffuser: state=reached mission=5");
  v.push_back({"statustext", m, false});
  memset(m.status_text.text, 'Z', sizeof(m.status_text.text));  // all 50 used: no terminator
  m.status_text.id = 513, m.status_text.chunk_seq = 2;
  v.push_back({"statustext_full", m, false});
  return v;
}

int emit() {
  SigningKey key;
  interop_key(key.secret);
  key.link_id = 7;
  json out = json::array();
  uint64_t timestamp_10us = 3000000000000ull;  // 2024-ish in 10 us units since 2015
  uint8_t seq = 250;
  for (const Vector& vec : vectors()) {
    Encoder enc;
    enc.configure(vec.sign ? 42 : 1, vec.sign ? kCompIdOnboardComputer : kCompIdAutopilot,
                  vec.sign ? &key : nullptr);
    enc.set_next_seq(seq);
    uint8_t frame[kMaxFrameBytes];
    const size_t n = enc.encode(vec.msg, timestamp_10us, frame, sizeof(frame));
    if (n == 0) {
      fprintf(stderr, "xd_mavlink_vectors: cannot encode %s\n", vec.name);
      return 1;
    }
    json j = {{"name", vec.name},
              {"id", vec.msg.id},
              {"signed", vec.sign},
              {"sysid", vec.sign ? 42 : 1},
              {"compid", vec.sign ? kCompIdOnboardComputer : kCompIdAutopilot},
              {"seq", seq},
              {"hex", hex(frame, n)},
              {"fields", fields_of(vec.msg)}};
    if (vec.sign) {
      j["link_id"] = key.link_id;
      j["timestamp"] = timestamp_10us;
    }
    out.push_back(j);
    ++seq;
    timestamp_10us += 12345;
  }
  printf("%s\n", out.dump(1).c_str());
  return 0;
}

int specs() {
  json out = json::array();
  for (const MessageSpec& s : message_specs())
    out.push_back({{"id", s.id}, {"name", s.name}, {"length", s.payload_bytes}, {"crc_extra", s.crc_extra}});
  printf("%s\n", out.dump(1).c_str());
  return 0;
}

int check(const char* path) {
  std::ifstream in(path);
  json vectors_in;
  try {
    in >> vectors_in;
  } catch (const std::exception& e) {
    fprintf(stderr, "xd_mavlink_vectors: %s: %s\n", path, e.what());
    return 2;
  }
  uint8_t secret[kSecretKeyBytes];
  interop_key(secret);
  int failures = 0;
  for (const json& v : vectors_in) {
    const std::string name = v.value("name", "?");
    const std::vector<uint8_t> bytes = unhex(v.at("hex").get<std::string>());
    const bool is_signed = v.at("signed").get<bool>();
    ParserConfig config;
    config.secret = secret;
    config.require_signed = is_signed;
    Parser parser;
    parser.configure(config);
    size_t used = 0;
    Frame frame;
    Reject why = Reject::kNone;
    const ParseResult r = parser.parse(bytes.data(), bytes.size(), &used, &frame, &why);
    std::string problem;
    if (r != ParseResult::kFrame) {
      problem = std::string("refused: ") + (r == ParseResult::kRejected ? reject_name(why) : "incomplete");
    } else if (used != bytes.size()) {
      problem = "frame shorter than the bytes";
    } else if (frame.msg.id != v.at("id").get<uint32_t>() || frame.system_id != v.at("sysid").get<int>() ||
               frame.component_id != v.at("compid").get<int>() || frame.seq != v.at("seq").get<int>() ||
               frame.is_signed != is_signed) {
      problem = "header differs";
    } else if (is_signed && (frame.link_id != v.at("link_id").get<int>() ||
                             frame.timestamp_10us != v.at("timestamp").get<uint64_t>())) {
      problem = "signature link id or timestamp differs";
    } else {
      const json ours = fields_of(frame.msg);
      for (const auto& [field, value] : v.at("fields").items()) {
        if (!ours.contains(field)) {
          problem += " no field " + field;
        } else if (ours[field] != value) {
          problem += " " + field + ": node " + value.dump() + " ours " + ours[field].dump();
        }
      }
      if (ours.size() != v.at("fields").size()) problem += " field count differs";
    }
    printf("%s %s (%zu bytes, len %u%s)%s%s\n", problem.empty() ? "ok  " : "FAIL", name.c_str(), bytes.size(),
           bytes.size() > 1 ? bytes[1] : 0, is_signed ? ", signed" : "", problem.empty() ? "" : ": ",
           problem.c_str());
    if (!problem.empty()) ++failures;
  }
  printf("xd_mavlink_vectors: %zu node-mavlink frames checked, %d failure(s)\n", vectors_in.size(), failures);
  return failures == 0 && !vectors_in.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && strcmp(argv[1], "emit") == 0) return emit();
  if (argc >= 2 && strcmp(argv[1], "specs") == 0) return specs();
  if (argc >= 3 && strcmp(argv[1], "check") == 0) return check(argv[2]);
  fprintf(stderr, "usage: xd_mavlink_vectors emit | specs | check FILE.json\n");
  return 2;
}
