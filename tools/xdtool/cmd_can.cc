// xdtool can encode | decode: the operator's side of the CAN protocol (docs/can-protocol.md).
//   encode  a mission command (set_goal, start, abort) -> one frame with its counter and CRC,
//           printed as a `cansend` line, or sent on an interface (SocketCAN).
//   decode  a candump log (`candump -L`) -> one readable line per frame with the DBC's message
//           and signal names (hal/can/xdiffuser.dbc), after the protocol decoder's integrity
//           checks (CRC, counter, length, ranges); rejected frames are shown with the reason.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "commands.h"
#include "xd/hal/can_protocol.h"
#include "xd/hal/candump_format.h"
#include "xd/host/file_reader.h"
#include "xd/host/cli.h"
#if defined(__linux__)
#include "xd/hal/socketcan.h"
#endif

namespace xd::tool {
namespace {

namespace can = hal::can;

std::string frame_hex(const hal::CanFrame& f) {
  char buf[8];
  std::string out;
  for (uint8_t i = 0; i < f.len; ++i) {
    std::snprintf(buf, sizeof(buf), "%02X", f.data[i]);
    out += buf;
  }
  return out;
}

const char* node_state_name(can::NodeState s) {
  switch (s) {
    case can::NodeState::kBoot: return "boot";
    case can::NodeState::kOperational: return "operational";
    case can::NodeState::kSafeStop: return "safe_stop";
    case can::NodeState::kFault: return "fault";
  }
  return "unknown";
}

const char* command_name(can::MissionCommandCode c) {
  switch (c) {
    case can::MissionCommandCode::kSetGoal: return "set_goal";
    case can::MissionCommandCode::kStart: return "start";
    case can::MissionCommandCode::kAbort: return "abort";
  }
  return "unknown";
}

// The DBC's heartbeat names: one per node, the fleet's vehicles as Heartbeat_Vehicle<v>.
std::string heartbeat_message_name(uint8_t node) {
  if (node == can::kNodePlanner) return "Heartbeat_Planner";
  if (node == can::kNodeOperator) return "Heartbeat_Operator";
  for (uint8_t v = 0; v < can::kMaxVehicles; ++v) {
    if (node == can::vehicle_node_id(v))
      return v == 0 ? "Heartbeat_Vehicle" : "Heartbeat_Vehicle" + std::to_string(v);
  }
  return "Heartbeat_Node" + std::to_string(node);
}

// The message with the DBC's names: "MissionCommand command=set_goal mission_id=7 ...".
std::string describe(const can::Message& m) {
  char buf[1024];
  switch (m.kind) {
    case can::MessageKind::kMissionCommand:
      std::snprintf(buf, sizeof(buf), "MissionCommand command=%s mission_id=%u goal_x_m=%.3f goal_y_m=%.3f",
                    command_name(m.mission.command), m.mission.mission_id, static_cast<double>(m.mission.goal_x_m),
                    static_cast<double>(m.mission.goal_y_m));
      break;
    case can::MessageKind::kVehicleState:
      std::snprintf(buf, sizeof(buf), "VehicleState x_m=%.3f y_m=%.3f vx_mps=%.2f vy_mps=%.2f",
                    static_cast<double>(m.state.x_m), static_cast<double>(m.state.y_m),
                    static_cast<double>(m.state.vx_mps), static_cast<double>(m.state.vy_mps));
      break;
    case can::MessageKind::kSetpoint:
      std::snprintf(buf, sizeof(buf), "Setpoint sp_x_m=%.3f sp_y_m=%.3f sp_vx_mps=%.2f sp_vy_mps=%.2f",
                    static_cast<double>(m.setpoint.x_m), static_cast<double>(m.setpoint.y_m),
                    static_cast<double>(m.setpoint.vx_mps), static_cast<double>(m.setpoint.vy_mps));
      break;
    case can::MessageKind::kTrajectoryChunk: {
      int n = std::snprintf(buf, sizeof(buf), "TrajectoryChunk plan_id=%u start_index=%u point_count=%u point_dt_ms=%u",
                            m.chunk.plan_id, m.chunk.start_index, m.chunk.point_count, m.chunk.point_dt_ms);
      for (uint8_t i = 0; i < m.chunk.point_count && n > 0 && static_cast<size_t>(n) < sizeof(buf); ++i) {
        n += std::snprintf(buf + n, sizeof(buf) - n, " p%u_x_m=%.3f p%u_y_m=%.3f", i,
                           static_cast<double>(m.chunk.x_m[i]), i, static_cast<double>(m.chunk.y_m[i]));
      }
      break;
    }
    case can::MessageKind::kPlanStatus:
      std::snprintf(buf, sizeof(buf), "PlanStatus state=%s mission_id=%u reason=%s progress_pct=%u distance_to_goal_m=%.2f",
                    can::plan_state_name(m.status.state), m.status.mission_id, can::plan_reason_name(m.status.reason),
                    m.status.progress_pct, static_cast<double>(m.status.distance_to_goal_m));
      break;
    case can::MessageKind::kHeartbeat:
      std::snprintf(buf, sizeof(buf), "%s node_state=%s health_flags=0x%02X uptime_ms=%u",
                    heartbeat_message_name(m.heartbeat.node_id).c_str(),
                    node_state_name(m.heartbeat.node_state), m.heartbeat.health_flags, m.heartbeat.uptime_ms);
      break;
    case can::MessageKind::kDroneState: {
      const can::DroneState& d = m.drone_state;
      std::snprintf(buf, sizeof(buf),
                    "DroneState x_m=%.3f y_m=%.3f z_m=%.3f vx_mps=%.3f vy_mps=%.3f vz_mps=%.3f sample_us=%u "
                    "flags=0x%02X",
                    static_cast<double>(d.x_m), static_cast<double>(d.y_m), static_cast<double>(d.z_m),
                    static_cast<double>(d.vx_mps), static_cast<double>(d.vy_mps),
                    static_cast<double>(d.vz_mps), d.sample_us, d.flags);
      break;
    }
    case can::MessageKind::kDroneSetpoint: {
      const can::DroneSetpoint& d = m.drone_setpoint;
      std::snprintf(
          buf, sizeof(buf),
          "DroneSetpoint sp_x_m=%.3f sp_y_m=%.3f sp_z_m=%.3f sp_vx_mps=%.3f sp_vy_mps=%.3f sp_vz_mps=%.3f",
          static_cast<double>(d.x_m), static_cast<double>(d.y_m), static_cast<double>(d.z_m),
          static_cast<double>(d.vx_mps), static_cast<double>(d.vy_mps), static_cast<double>(d.vz_mps));
      break;
    }
    case can::MessageKind::kCarState: {
      const can::CarState& c = m.car_state;
      std::snprintf(
          buf, sizeof(buf),
          "CarState x_m=%.3f y_m=%.3f heading_rad=%.4f speed_mps=%.3f steer_rad=%.4f contact_steps=%u "
          "flags=0x%02X",
          static_cast<double>(c.x_m), static_cast<double>(c.y_m), static_cast<double>(c.heading_rad),
          static_cast<double>(c.speed_mps), static_cast<double>(c.steer_rad), c.contact_steps, c.flags);
      break;
    }
    case can::MessageKind::kCarSetpoint:
      std::snprintf(buf, sizeof(buf), "CarSetpoint sp_speed_mps=%.3f sp_steer_rad=%.4f flags=0x%02X",
                    static_cast<double>(m.car_setpoint.speed_mps),
                    static_cast<double>(m.car_setpoint.steer_rad), m.car_setpoint.flags);
      break;
  }
  std::string text = buf;
  // A fleet's vehicle v > 0: the DBC's per-vehicle name, e.g. "VehicleState_v1".
  if (m.kind != can::MessageKind::kHeartbeat && m.vehicle > 0)
    text.insert(text.find(' '), "_v" + std::to_string(m.vehicle));
  return text;
}

int run_encode(const std::string& command, unsigned mission, const std::string& goal, unsigned counter,
               const std::string& ifname, const std::string& send_on) {
  can::MissionCommand m;
  m.mission_id = static_cast<uint8_t>(mission);
  if (command == "set_goal") {
    m.command = can::MissionCommandCode::kSetGoal;
    double x = 0, y = 0;
    char tail = 0;
    if (goal.empty() || std::sscanf(goal.c_str(), "%lf,%lf%c", &x, &y, &tail) != 2 || !std::isfinite(x) ||
        !std::isfinite(y)) {
      std::fprintf(stderr, "can encode: set_goal needs --goal X,Y in metres (each in -60..60)\n");
      return 2;
    }
    m.goal_x_m = static_cast<float>(x);
    m.goal_y_m = static_cast<float>(y);
  } else {
    m.command = command == "start" ? can::MissionCommandCode::kStart : can::MissionCommandCode::kAbort;
  }
  hal::CanFrame frame;
  const Status s = can::encode(can::Message(m), static_cast<uint8_t>(counter), &frame);
  if (s != Status::kOk) {
    std::fprintf(stderr, "can encode: %s (goal coordinates must be in -60..60 m)\n", status_name(s));
    return 2;
  }
  char id[16];
  std::snprintf(id, sizeof(id), "%03X", frame.id);
  if (send_on.empty()) {
    std::printf("cansend %s %s#%s\n", ifname.c_str(), id, frame_hex(frame).c_str());
    return 0;
  }
#if defined(__linux__)
  hal::SocketCanTransport bus;
  const Status opened = bus.open(send_on.c_str());
  if (opened != Status::kOk) {
    char why[128];
    bus.describe_open_error(opened, why, sizeof(why));
    std::fprintf(stderr, "can encode: cannot open %s: %s\n", send_on.c_str(), why);
    return 1;
  }
  if (bus.send(frame, 0) != 1) {
    std::fprintf(stderr, "can encode: sending on %s failed\n", send_on.c_str());
    return 1;
  }
  std::printf("sent on %s: %s#%s (counter %u)\n", send_on.c_str(), id, frame_hex(frame).c_str(), counter);
  return 0;
#else
  std::fprintf(stderr, "can encode: --send needs SocketCAN (Linux)\n");
  return 1;
#endif
}

int run_decode(const std::string& path) {
  std::vector<uint8_t> text;
  const std::string err = host::read_whole_file(path, host::kMaxLogFileBytes, &text);
  if (!err.empty()) {
    std::fprintf(stderr, "can decode: %s\n", err.c_str());
    return 1;
  }
  // A log is replayed at its own pace: every frame is judged at its own timestamp, so the age
  // check does not reject old logs; counters and CRCs are checked per stream as in the planner.
  // One decoder per interface: a frame forwarded from one bus to another is not a repeat.
  // Listed in the order the log names them; found by a hash index (a log may name many).
  std::vector<std::pair<std::string, can::Decoder>> decoders;
  std::unordered_map<std::string, size_t> decoder_index;
  auto decoder_for = [&](const char* ifname) -> can::Decoder& {
    const auto [at, added] = decoder_index.emplace(ifname, decoders.size());
    if (added) decoders.emplace_back(ifname, can::Decoder());
    return decoders[at->second].second;
  };
  size_t line_no = 0, malformed = 0;
  const char* p = reinterpret_cast<const char*>(text.data());
  const char* end = p + text.size();
  while (p < end) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
    const size_t len = nl == nullptr ? static_cast<size_t>(end - p) : static_cast<size_t>(nl - p);
    ++line_no;
    if (len > 0) {
      hal::CanFrame frame;
      char ifname[16];
      if (hal::parse_candump_line(p, len, &frame, ifname, sizeof(ifname)) != Status::kOk) {
        std::printf("line %zu: not a candump -L line\n", line_no);
        ++malformed;
      } else {
        can::Message m;
        const can::DecodeResult r = decoder_for(ifname).decode(frame, frame.timestamp_us, &m);
        std::printf("(%llu.%06llu) %s %03X ", static_cast<unsigned long long>(frame.timestamp_us / 1000000),
                    static_cast<unsigned long long>(frame.timestamp_us % 1000000), ifname, frame.id);
        if (r == can::DecodeResult::kAccepted) {
          std::printf("%s counter=%u ok\n", describe(m).c_str(), m.counter);
        } else {
          std::printf("REJECTED %s #%s\n", can::decode_result_name(r), frame_hex(frame).c_str());
        }
      }
    }
    p = nl == nullptr ? end : nl + 1;
  }
  for (const auto& [ifname, decoder] : decoders) {
    const can::DecodeStats& st = decoder.stats();
    std::printf("%s: accepted=%u bad_crc=%u repeated=%u bad_length=%u unknown_id=%u out_of_range=%u stale=%u "
                "lost=%u resyncs=%u\n",
                ifname.c_str(), st.accepted, st.bad_crc, st.repeated, st.bad_length, st.unknown_id, st.out_of_range,
                st.stale, st.lost, st.resyncs);
  }
  std::printf("malformed_lines=%zu\n", malformed);
  return malformed > 0 ? 1 : 0;
}

// A network interface name as the printed shell line may carry it: 1 to 15 characters (Linux
// IFNAMSIZ - 1) of letters, digits and ._-@ ; anything else (a space, ';', '$', a quote) would be
// shell syntax in the cansend line.
CLI::Validator interface_name() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const bool ok =
            !text.empty() && text.size() <= 15 &&
            text.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-@") ==
                std::string::npos;
        return ok ? std::string()
                  : "Value " + text + " is not an interface name (1 to 15 of A-Z a-z 0-9 . _ - @)";
      },
      "IFNAME");
}

}  // namespace

int run_can(int argc, char** argv) {
  CLI::App app("The operator's side of the CAN protocol (docs/can-protocol.md).", "can");
  app.require_subcommand(1);
  CLI::App* enc = app.add_subcommand("encode", "a mission command -> one frame with its counter and CRC");
  std::string command, goal, ifname = "can0", send_on;
  unsigned mission = 0, counter = 0;
  enc->add_option("--command", command, "set_goal | start | abort")->required()
      ->check(CLI::IsMember({"set_goal", "start", "abort"}));
  enc->add_option("--mission", mission, "mission id")->required()->transform(xd::cli::integer(0, 255));
  enc->add_option("--goal", goal, "X,Y in metres, each in -60..60 (set_goal)");
  enc->add_option("--counter", counter,
                  "the stream's rolling counter: one more than the last command sent (the planner "
                  "drops a repeated counter as a duplicate)")
      ->transform(xd::cli::integer(0, 255))
      ->capture_default_str();
  enc->add_option("--interface", ifname, "interface named in the printed cansend line")
      ->check(interface_name())
      ->capture_default_str();
  enc->add_option("--send", send_on, "send the frame on this SocketCAN interface instead of printing it")
      ->check(interface_name());
  CLI::App* dec = app.add_subcommand("decode", "a candump -L log -> readable lines with the DBC's names");
  std::string log_path;
  dec->add_option("LOG", log_path, "candump -L log file")->required();
  int exit_code = 0;
  if (!cli::parse(app, argc, argv, &exit_code)) return exit_code;
  if (enc->parsed()) return run_encode(command, mission, goal, counter, ifname, send_on);
  return run_decode(log_path);
}

}  // namespace xd::tool
