// xd_mavlink_scenario: the drone inspection mission on MAVLink 2 over UDP loopback, end to end
// with the real programs (CTest mavlink_drone_loopback):
//   xdiffuserd --link mavlink --udp 127.0.0.1:0 --mission M   (the companion; its ready line says
//                                                               the port it bound)
//   xd_vehicle_sim --world drone --link mavlink --udp 127.0.0.1:PORT   (the autopilot)
//   this program                                              (the ground station, on the same port)
// The ground station sends a refused MAV_CMD_MISSION_START (a part of the mission: denied), then
// the real one until it is acknowledged, and follows the plan state in the companion's
// HEARTBEAT custom_mode. Checks: every ack as documented, the mission reached with 100 %
// progress, the daemon's coverage record 8/8, the mission's viewpoints inserted, zero contact
// steps in the simulator, no frame lost or refused on either side, every setpoint the simulator
// got followed.
// With `signed`, all three sign with one secret (--mavlink-key-file); then an unsigned command
// must be refused (no ack), and no frame may fail its signature.
// usage: xd_mavlink_scenario XDIFFUSERD XD_VEHICLE_SIM PACK MISSION LOG_DIR [signed]
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "xd/hal/can_protocol.h"
#include "xd/hal/mavlink.h"
#include "xd/hal/udp_transport.h"

namespace {

using namespace xd;
using namespace xd::hal;
namespace mv = xd::hal::mavlink;

int g_failures = 0;

uint64_t now_us() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

std::string fmt(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  vsnprintf(buf, sizeof(buf), f, ap);
  va_end(ap);
  return buf;
}

void check(bool ok, const char* what, const std::string& detail = "") {
  printf("%s %s%s%s\n", ok ? "PASS" : "FAIL", what, detail.empty() ? "" : ": ", detail.c_str());
  if (!ok) ++g_failures;
}

pid_t spawn(const std::vector<std::string>& args, const std::string& log_path) {
  fflush(stdout);  // or the child's freopen flushes our buffered lines a second time
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = freopen(log_path.c_str(), "w", stdout);
    if (f == nullptr) _exit(120);
    dup2(fileno(stdout), 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(121);
  }
  return pid;
}

int stop_child(pid_t pid) {
  if (pid <= 0) return -1;
  kill(pid, SIGTERM);
  for (int i = 0; i < 500; ++i) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return status;
    usleep(10000);
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

std::string slurp(const std::string& path) {
  std::string out;
  FILE* f = fopen(path.c_str(), "r");
  if (f == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), f)) > 0) out.append(buf, n);
  fclose(f);
  return out;
}

// The value of key=N on the last line of `log` with " event ".
long stat_of(const std::string& log, const char* event, const char* key) {
  const std::string tag = std::string(" ") + event + " ";
  const size_t line = log.rfind(tag);
  if (line == std::string::npos) return -1;
  const size_t end = log.find('\n', line);
  const std::string l = log.substr(line, end == std::string::npos ? std::string::npos : end - line);
  const std::string k = std::string(" ") + key + "=";
  const size_t at = l.find(k);
  if (at == std::string::npos) return -1;
  return strtol(l.c_str() + at + k.size(), nullptr, 10);
}

// The signature clock: 10 us units since 2015-01-01 UTC.
uint64_t since_2015_10us() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (static_cast<uint64_t>(ts.tv_sec) - 1420070400u) * 100000u +
         static_cast<uint64_t>(ts.tv_nsec) / 10000u;
}

// The ground station: a UDP client of the companion's port.
struct Gcs {
  UdpTransport udp;
  mv::Encoder enc;
  mv::Encoder unsigned_enc;
  mv::Parser parser;
  bool have_hb = false;
  mv::Heartbeat hb;  // the companion's newest
  uint64_t hb_us = 0;
  std::vector<mv::CommandAck> acks;
  std::vector<std::string> texts;
  uint32_t frames = 0;

  bool open(uint16_t port, const uint8_t* secret) {
    mv::SigningKey key;
    if (secret != nullptr) memcpy(key.secret, secret, sizeof(key.secret));
    key.link_id = 2;
    enc.configure(255, mv::kCompIdMissionPlanner, secret != nullptr ? &key : nullptr);
    unsigned_enc.configure(255, mv::kCompIdMissionPlanner);
    mv::ParserConfig pc;
    pc.secret = secret;
    pc.require_signed = secret != nullptr;
    parser.configure(pc);
    return udp.open_client(fmt("127.0.0.1:%u", port).c_str()) == Status::kOk;
  }
  void send(const mv::Message& m, bool unsigned_frame = false) {
    uint8_t buf[mv::kMaxFrameBytes];
    const size_t n = (unsigned_frame ? unsigned_enc : enc).encode(m, since_2015_10us(), buf, sizeof(buf));
    (void)udp.send(buf, n, now_us());
  }
  void heartbeat() {
    mv::Message m;
    m.id = mv::kIdHeartbeat;
    m.heartbeat.type = mv::kMavTypeGcs;
    m.heartbeat.autopilot = mv::kMavAutopilotInvalid;
    m.heartbeat.system_status = mv::kMavStateActive;
    send(m);
  }
  void start(float first_item = 0, float last_item = 0, bool unsigned_frame = false) {
    mv::Message m;
    m.id = mv::kIdCommandLong;
    m.command_long.target_system = 1;
    m.command_long.target_component = mv::kCompIdOnboardComputer;
    m.command_long.command = mv::kCmdMissionStart;
    m.command_long.param[0] = first_item;
    m.command_long.param[1] = last_item;
    send(m, unsigned_frame);
  }
  void poll(uint64_t timeout_us) {
    uint8_t buf[2048];
    size_t n = 0;
    while (udp.receive(buf, sizeof(buf), &n, now_us(), timeout_us) == 1) {
      timeout_us = 0;
      parser.reset();
      const uint8_t* p = buf;
      size_t left = n;
      for (;;) {
        size_t used = 0;
        mv::Frame f;
        mv::Reject why;
        const mv::ParseResult r = parser.parse(p, left, &used, &f, &why);
        p += used;
        left -= used;
        if (r == mv::ParseResult::kNeedMore) break;
        if (r != mv::ParseResult::kFrame || f.system_id != 1 || f.component_id != mv::kCompIdOnboardComputer)
          continue;
        ++frames;
        if (f.msg.id == mv::kIdHeartbeat) {
          hb = f.msg.heartbeat, hb_us = now_us(), have_hb = true;
        } else if (f.msg.id == mv::kIdCommandAck && f.msg.command_ack.target_system == 255) {
          acks.push_back(f.msg.command_ack);
        } else if (f.msg.id == mv::kIdStatusText) {
          texts.emplace_back(f.msg.status_text.text, strnlen(f.msg.status_text.text, 50));
          printf("statustext %s\n", texts.back().c_str());
        }
      }
    }
  }
  uint8_t plan_state() const { return static_cast<uint8_t>(hb.custom_mode & 0xFF); }
  uint8_t progress() const { return static_cast<uint8_t>((hb.custom_mode >> 16) & 0xFF); }
};

// Waits until `log_path` has a line with `needle`; returns the line (empty on timeout).
std::string wait_for_line(const std::string& log_path, const char* needle, uint64_t timeout_us) {
  const uint64_t end = now_us() + timeout_us;
  while (now_us() < end) {
    const std::string log = slurp(log_path);
    const size_t at = log.find(needle);
    if (at != std::string::npos) {
      const size_t bol = log.rfind('\n', at);
      const size_t eol = log.find('\n', at);
      if (eol != std::string::npos)
        return log.substr(bol == std::string::npos ? 0 : bol + 1,
                          eol - (bol == std::string::npos ? 0 : bol + 1));
    }
    usleep(20000);
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  const bool signing = argc == 7 && strcmp(argv[6], "signed") == 0;
  if (argc != 6 && !signing) {
    fprintf(stderr, "usage: xd_mavlink_scenario XDIFFUSERD XD_VEHICLE_SIM PACK MISSION LOG_DIR [signed]\n");
    return 2;
  }
  const std::string tag = signing ? "_signed" : "";
  const std::string daemon_log = std::string(argv[5]) + "/mavlink_daemon" + tag + ".log";
  const std::string vehicle_log = std::string(argv[5]) + "/mavlink_vehicle" + tag + ".log";
  const std::string key_file = std::string(argv[5]) + "/mavlink_test.key";
  uint8_t secret[mv::kSecretKeyBytes];
  std::vector<std::string> key_args;
  if (signing) {
    FILE* f = fopen(key_file.c_str(), "w");
    if (f == nullptr) return 2;
    for (size_t i = 0; i < sizeof(secret); ++i) {
      secret[i] = static_cast<uint8_t>(0x5A ^ (i * 29));
      fprintf(f, "%02x", secret[i]);
    }
    fprintf(f, "\n");
    fclose(f);
    key_args = {"--mavlink-key-file", key_file};
  }
  unlink(daemon_log.c_str());  // a previous run's ready line must not be read as this one's
  unlink(vehicle_log.c_str());
  constexpr unsigned kMission = 5;
  constexpr uint64_t kLimitUs = 120000000;  // ~32 s of mission time natively
  std::vector<std::string> daemon_args = {argv[1],
                                          "--link",
                                          "mavlink",
                                          "--udp",
                                          "127.0.0.1:0",
                                          "--pack",
                                          argv[3],
                                          "--mission",
                                          argv[4],
                                          "--mission-id",
                                          std::to_string(kMission),
                                          "--plan-deadline-ms",
                                          "3000"};
  daemon_args.insert(daemon_args.end(), key_args.begin(), key_args.end());
  pid_t daemon = spawn(daemon_args, daemon_log);
  const std::string ready = wait_for_line(daemon_log, " ready ", 30000000);
  check(!ready.empty(), "xdiffuserd ready on MAVLink", ready);
  const size_t at = ready.find(" port=");
  const unsigned port = at == std::string::npos ? 0u : static_cast<unsigned>(atoi(ready.c_str() + at + 6));
  if (port == 0) {
    stop_child(daemon);
    printf("%s", slurp(daemon_log).c_str());
    return 1;
  }
  std::vector<std::string> vehicle_args = {
      argv[2],         "--world", "drone",   "--link", "mavlink", "--udp", fmt("127.0.0.1:%u", port),
      "--bridge-seed", "1",       "--start", "1,1,1"};
  vehicle_args.insert(vehicle_args.end(), key_args.begin(), key_args.end());
  pid_t vehicle = spawn(vehicle_args, vehicle_log);
  Gcs gcs;
  check(gcs.open(static_cast<uint16_t>(port), signing ? secret : nullptr), "ground station socket");
  gcs.heartbeat();
  const std::string healthy = wait_for_line(daemon_log, "health=ok", 10000000);
  check(!healthy.empty(), "the daemon's drone link is ok (heartbeat and LOCAL_POSITION_NED arrive)");
  // The companion's heartbeat is 1 Hz (plus one on each plan-state change): wait up to 3 s.
  const uint64_t hb_deadline = now_us() + 3000000;
  while (!gcs.have_hb && now_us() < hb_deadline) gcs.poll(20000);
  check(gcs.have_hb, "the companion's heartbeat reaches the ground station",
        fmt("type=%u system_status=%u", gcs.hb.type, gcs.hb.system_status));

  if (signing) {
    // An unsigned command is not taken: no ack, nothing starts.
    gcs.start(0, 0, true);
    gcs.poll(500000);
    check(gcs.acks.empty(), "an unsigned MAV_CMD_MISSION_START is refused (no ack)");
  }
  // A part of the mission is not ours to fly: denied, and nothing starts.
  gcs.start(2, 4);
  const uint64_t t_denied = now_us() + 2000000;
  while (gcs.acks.empty() && now_us() < t_denied) gcs.poll(20000);
  check(gcs.acks.size() == 1 && gcs.acks[0].command == mv::kCmdMissionStart &&
            gcs.acks[0].result == mv::kResultDenied,
        "MAV_CMD_MISSION_START with first/last item 2/4 is denied",
        gcs.acks.empty() ? "no ack" : fmt("result %u", gcs.acks[0].result));

  const uint64_t mission_t0 = now_us();
  bool accepted = false;
  int sends = 0;
  while (!accepted && now_us() < mission_t0 + 5000000) {
    gcs.start();
    ++sends;
    const uint64_t retry = now_us() + 300000;
    while (!accepted && now_us() < retry) {
      gcs.poll(10000);
      for (const mv::CommandAck& a : gcs.acks) accepted = accepted || a.result == mv::kResultAccepted;
    }
  }
  check(accepted, "MAV_CMD_MISSION_START acknowledged (accepted)", fmt("%d send(s)", sends));
  bool reached = false;
  uint64_t last_gcs_hb = now_us();
  while (accepted && now_us() < mission_t0 + kLimitUs) {
    gcs.poll(20000);
    if (now_us() - last_gcs_hb > 1000000) gcs.heartbeat(), last_gcs_hb = now_us();
    if (gcs.have_hb && gcs.plan_state() == static_cast<uint8_t>(can::PlanState::kReached)) {
      reached = true;
      break;
    }
    if (gcs.have_hb && gcs.plan_state() == static_cast<uint8_t>(can::PlanState::kFailed)) break;
  }
  const uint64_t mission_ms = (now_us() - mission_t0) / 1000;
  check(reached, "mission reached (the companion's heartbeat: plan state reached)",
        fmt("after %llu ms", static_cast<unsigned long long>(mission_ms)));
  check(reached && gcs.progress() == 100, "heartbeat progress: every POI covered",
        fmt("%u %%", gcs.progress()));
  bool text_reached = false;
  for (const std::string& t : gcs.texts)
    text_reached = text_reached || t.find("reached") != std::string::npos;
  check(text_reached, "a STATUSTEXT announced the reached state", fmt("%zu texts", gcs.texts.size()));
  usleep(500000);
  stop_child(daemon);
  stop_child(vehicle);

  const std::string dlog = slurp(daemon_log);
  const std::string vlog = slurp(vehicle_log);
  printf("---- %s\n%s---- %s\n%s----\n", daemon_log.c_str(), dlog.c_str(), vehicle_log.c_str(), vlog.c_str());
  const long covered = stat_of(dlog, "stats", "covered"), pois = stat_of(dlog, "stats", "pois");
  check(stat_of(dlog, "stats", "reached") == 1, "daemon counted the mission reached");
  check(pois == 8 && covered == 8, "daemon's coverage record: all 8 POIs", fmt("%ld/%ld", covered, pois));
  // The mission carries sampled viewpoints (xdtool mission --pack's defaults): the tour job
  // inserted them into the pack graph.
  check(stat_of(dlog, "plan_stats", "viewpoints") > 0, "the mission's viewpoints inserted into the graph",
        fmt("viewpoints=%ld insert_ms=%ld", stat_of(dlog, "plan_stats", "viewpoints"),
            stat_of(dlog, "plan_stats", "insert_ms")));
  check(stat_of(vlog, "stats", "contact_steps") == 0, "zero contact steps in the simulator",
        fmt("contact_steps=%ld", stat_of(vlog, "stats", "contact_steps")));
  // A stall of the whole host longer than the state timeout (100 ms) is a safe stop and a resume,
  // which the mission survives (the checks above); on a loaded shared host that happens, so the
  // count is reported, not asserted (the safe-stop path is tested in hal_drone_daemon_test).
  printf("INFO safe stops %ld, resumes %ld, daemon's longest loop gap %ld ms\n",
         stat_of(dlog, "stats", "safe_stops"), stat_of(dlog, "stats", "resumes"),
         stat_of(dlog, "stats", "max_loop_gap_ms"));
  check(stat_of(dlog, "link_stats", "lost") == 0 && stat_of(vlog, "link_stats", "lost") == 0,
        "no frame lost either way (sequence numbers)",
        fmt("daemon %ld, vehicle %ld", stat_of(dlog, "link_stats", "lost"),
            stat_of(vlog, "link_stats", "lost")));
  // (Signed: the one unsigned command's bytes are the daemon's only skipped ones, checked below.)
  check(stat_of(dlog, "link_stats", "bad_crc") == 0 && stat_of(vlog, "link_stats", "bad_crc") == 0 &&
            (signing || stat_of(dlog, "link_stats", "skipped_bytes") == 0) &&
            stat_of(vlog, "link_stats", "skipped_bytes") == 0,
        "no frame refused either way",
        fmt("skipped bytes: daemon %ld, vehicle %ld", stat_of(dlog, "link_stats", "skipped_bytes"),
            stat_of(vlog, "link_stats", "skipped_bytes")));
  check(stat_of(dlog, "link_stats", "states_rejected") == 0, "every LOCAL_POSITION_NED taken");
  if (signing) {
    check(stat_of(dlog, "link_stats", "unsigned") == 1 && stat_of(dlog, "link_stats", "bad_signature") == 0 &&
              stat_of(dlog, "link_stats", "replayed") == 0 && stat_of(vlog, "link_stats", "unsigned") == 0 &&
              stat_of(vlog, "link_stats", "bad_signature") == 0 &&
              stat_of(vlog, "link_stats", "replayed") == 0,
          "signed both ways: only the one unsigned command refused",
          fmt("daemon unsigned=%ld bad_signature=%ld replayed=%ld", stat_of(dlog, "link_stats", "unsigned"),
              stat_of(dlog, "link_stats", "bad_signature"), stat_of(dlog, "link_stats", "replayed")));
  }
  check(stat_of(vlog, "stats", "setpoints") > 1000 && stat_of(vlog, "stats", "setpoints_refused") == 0,
        "the simulator followed the companion's setpoints",
        fmt("setpoints=%ld refused=%ld", stat_of(vlog, "stats", "setpoints"),
            stat_of(vlog, "stats", "setpoints_refused")));
  check(stat_of(dlog, "plan_stats", "windows") >= 3, "receding-horizon windows planned",
        fmt("windows=%ld not_exact=%ld max_plan_ms=%ld", stat_of(dlog, "plan_stats", "windows"),
            stat_of(dlog, "plan_stats", "windows_not_exact"), stat_of(dlog, "plan_stats", "max_plan_ms")));
  printf(
      "mavlink loopback%s: %d failure(s), mission %llu ms, covered %ld/%ld, contact_steps %ld, mission_s "
      "%ld\n",
      signing ? " (signed)" : "", g_failures, static_cast<unsigned long long>(mission_ms), covered, pois,
      stat_of(vlog, "stats", "contact_steps"), stat_of(dlog, "stats", "mission_s"));
  return g_failures == 0 ? 0 : 1;
}
