// HIL scenarios on real vcan buses inside the QEMU VM: xdiffuserd <-> xd_vehicle_sim in closed
// loop, with a fault proxy between them. Topology:
//
//   xdiffuserd --vcan0-- [fault proxy, this process] --vcan1-- xd_vehicle_sim
//                                                         \--- operator + monitor (this process)
//
// The proxy forwards every frame between the two buses and applies the scenario's faults,
// counting exactly what it did per direction. The operator sends mission commands from the
// vehicle's side (so they cross the faults too) and repeats them until PlanStatus
// acknowledges them: no command may be lost. The monitor decodes everything on vcan1.
// Each check prints PASS/FAIL; exit 0 = all passed. Child logs are printed at the end.
//
// usage: xd_hil_scenario SCENARIO PACK
//   SCENARIO: reach (giant maze, trained pack) | clean | drop | corrupt | delay | silent | restart
//             (the last six: medium maze corner, any pack covering it, graph-only method)
//           | multi: two vehicles crossing paths in the medium maze, one xdiffuserd --vehicles 2
//             (pp-xdiffuser, the trained medium pack) and one xd_vehicle_sim --vehicles 2
//           | multi_silent: the same, with vehicle 1 silenced mid-mission
//   xd_hil_scenario drone PACK MISSION: xd_vehicle_sim --world drone and xdiffuserd --mission
//             (an 8-POI inspection mission on the drone pack's graph), one operator start
//   xd_hil_scenario car PACK: xd_vehicle_sim --world car and xdiffuserd on a car pack, one short
//             problem in the large maze (CarState / CarSetpoint frames)
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "xd/hal/can_protocol.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"

namespace {

using namespace xd;
using namespace xd::hal;
namespace can = xd::hal::can;

const PosixClock g_clock;
int g_failures = 0;

uint64_t now_us() { return g_clock.now_us(); }
double ms(uint64_t us) { return static_cast<double>(us) / 1000.0; }

void check(bool ok, const char* name, const std::string& detail = "") {
  printf("%s %s%s%s\n", ok ? "PASS" : "FAIL", name, detail.empty() ? "" : ": ", detail.c_str());
  fflush(stdout);
  if (!ok) ++g_failures;
}

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  vsnprintf(buf, sizeof(buf), f, ap);
  va_end(ap);
  return buf;
}

// ---- scenario table -------------------------------------------------------------------------
struct Scenario {
  const char* name;
  const char* maze;
  float start[2];
  float goal[2];
  const char* method;
  uint32_t step_ms;
  uint32_t drop_every = 0;     // per stream, frames n, 2n, ... (never a stream's first frame)
  uint32_t corrupt_every = 0;  // one data bit flipped, per stream as above
  uint32_t delay_ms = 0;       // every frame, both ways
  bool silence = false;        // vehicle -> planner blocked for 1.5 s mid-mission
  bool restart = false;        // planner killed mid-mission, a new one started 1 s later
  uint32_t limit_s = 25;       // mission time limit
};

// Giant task 5 of OGBench: cell (5, 9) -> (3, 8), BFS 17 cells; x = 4j - 4, y = 4i - 4.
const Scenario kScenarios[] = {
    {"reach", "giant", {32.0f, 16.0f}, {28.0f, 8.0f}, "xdiffuser", 10, 0, 0, 0, false, false, 22},
    {"clean", "medium", {1.0f, 1.0f}, {4.5f, 4.5f}, "graph", 20},
    {"drop", "medium", {1.0f, 1.0f}, {4.5f, 4.5f}, "graph", 20, 5},
    {"corrupt", "medium", {1.0f, 1.0f}, {4.5f, 4.5f}, "graph", 20, 0, 7},
    {"delay", "medium", {1.0f, 1.0f}, {4.5f, 4.5f}, "graph", 20, 0, 0, 30},
    {"silent", "medium", {1.0f, 1.0f}, {4.5f, 4.5f}, "graph", 20, 0, 0, 0, true},
    {"restart", "medium", {1.0f, 1.0f}, {4.5f, 4.5f}, "graph", 20, 0, 0, 0, false, true},
};

// ---- the fault proxy ------------------------------------------------------------------------
struct DirectionCounts {
  std::atomic<uint32_t> forwarded{0}, dropped{0}, corrupted{0}, blocked{0}, send_failures{0};
  // Drops on the periodic streams (all but mission commands and trajectory chunks): the next
  // frame of the stream always reveals them, so the receiver must count each one as lost.
  std::atomic<uint32_t> dropped_periodic{0};
};

bool periodic_stream(uint32_t id) { return id != can::kIdMissionCommand && id != can::kIdTrajectoryChunk; }

class FaultProxy {
 public:
  bool open() {
    return a_.open("vcan0") == Status::kOk && b_.open("vcan1") == Status::kOk;
  }
  void start(const Scenario& s) {
    scenario_ = s;
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    stop_ = true;
    thread_.join();
  }
  void set_vehicle_silent(bool silent) { vehicle_silent_ = silent; }
  // Which vehicle set_vehicle_silent() silences (its state and heartbeat ids); vehicle 0 by default.
  void set_silent_vehicle(uint8_t v) {
    silent_state_id_ = can::vehicle_id(can::kIdVehicleState, v);
    silent_heartbeat_id_ = can::kIdHeartbeatBase + can::vehicle_node_id(v);
  }
  // Drops and corruption apply only while enabled: both programs must be running, so that
  // every faulty frame has a receiver that can count it.
  void enable_faults(bool on) { faults_on_ = on; }
  // Time the last VehicleState was forwarded to the planner.
  uint64_t last_state_forwarded_us() const { return last_state_forwarded_us_; }
  DirectionCounts to_planner, to_vehicle;

 private:
  struct Held {
    CanFrame frame;
    uint64_t release_us;
  };
  // Returns false if the frame is dropped.
  bool apply(CanFrame* f, bool toward_vehicle) {
    DirectionCounts& c = toward_vehicle ? to_vehicle : to_planner;
    uint32_t& index = (toward_vehicle ? index_to_vehicle_ : index_to_planner_)[f->id & 0x7FF];
    const uint32_t i = index++;
    if (!toward_vehicle && vehicle_silent_ && (f->id == silent_state_id_ || f->id == silent_heartbeat_id_)) {
      ++c.blocked;
      return false;
    }
    if (!faults_on_) return true;
    if (scenario_.drop_every > 0 && i > 0 && i % scenario_.drop_every == 0) {
      ++c.dropped;
      if (periodic_stream(f->id)) ++c.dropped_periodic;
      return false;
    }
    if (scenario_.corrupt_every > 0 && i > 0 && i % scenario_.corrupt_every == 0 && f->len > 0) {
      const uint32_t bit = (i * 37u) % (f->len * 8u);
      f->data[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
      ++c.corrupted;
    }
    return true;
  }
  void forward(SocketCanTransport& out, std::deque<Held>& queue, DirectionCounts& c, bool toward_vehicle) {
    const uint64_t now = now_us();
    while (!queue.empty() && queue.front().release_us <= now) {
      const int rc = out.send(queue.front().frame, now);
      if (rc == 0) return;  // queue full: retry on the next pass
      if (rc != 1) ++c.send_failures;
      else {
        ++c.forwarded;
        if (!toward_vehicle && queue.front().frame.id == can::kIdVehicleState) last_state_forwarded_us_ = now;
      }
      queue.pop_front();
    }
  }
  void pump(SocketCanTransport& in, std::deque<Held>& queue, bool toward_vehicle, uint64_t timeout_us) {
    CanFrame f;
    for (int n = 0; n < 64; ++n) {
      if (in.receive(&f, now_us(), n == 0 ? timeout_us : 0) != 1) return;
      if (!apply(&f, toward_vehicle)) continue;
      queue.push_back({f, now_us() + uint64_t{scenario_.delay_ms} * 1000});
    }
  }
  void run() {
    while (!stop_) {
      pump(a_, q_to_vehicle_, true, 300);
      pump(b_, q_to_planner_, false, 300);
      forward(b_, q_to_vehicle_, to_vehicle, true);
      forward(a_, q_to_planner_, to_planner, false);
    }
  }

  SocketCanTransport a_, b_;  // vcan0 (planner side), vcan1 (vehicle side)
  Scenario scenario_{};
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> vehicle_silent_{false};
  std::atomic<uint32_t> silent_state_id_{can::kIdVehicleState};
  std::atomic<uint32_t> silent_heartbeat_id_{can::kIdHeartbeatBase + can::kNodeVehicle};
  std::atomic<bool> faults_on_{false};
  std::atomic<uint64_t> last_state_forwarded_us_{0};
  std::deque<Held> q_to_vehicle_, q_to_planner_;
  uint32_t index_to_vehicle_[2048] = {};
  uint32_t index_to_planner_[2048] = {};
};

// ---- child processes ------------------------------------------------------------------------
pid_t spawn(const std::vector<std::string>& args, const std::string& log_path) {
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

int stop_child(pid_t pid, int sig) {
  if (pid <= 0) return -1;
  kill(pid, sig);
  for (int i = 0; i < 300; ++i) {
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

// The value of key=N on the last (or first) line of `log` that contains " event ".
long stat_of(const std::string& log, const char* event, const char* key, bool first = false) {
  const std::string tag = std::string(" ") + event + " ";
  const size_t line = first ? log.find(tag) : log.rfind(tag);
  if (line == std::string::npos) return -1;
  const size_t end = log.find('\n', line);
  const std::string l = log.substr(line, end == std::string::npos ? std::string::npos : end - line);
  const std::string k = std::string(" ") + key + "=";
  const size_t at = l.find(k);
  if (at == std::string::npos) return -1;
  return strtol(l.c_str() + at + k.size(), nullptr, 10);
}

// ---- the monitor / operator -----------------------------------------------------------------
struct Monitor {
  SocketCanTransport bus;
  can::Decoder decoder;
  can::Encoder encoder;
  bool have_status = false;
  can::PlanStatus status;
  uint64_t status_us = 0;
  bool have_state = false;
  can::VehicleState state;
  uint64_t state_us = 0;
  bool have_drone_state = false;
  can::DroneState drone_state;
  uint32_t drone_states = 0;
  bool have_car_state = false;
  can::CarState car_state;
  uint32_t car_states = 0, car_contact_states = 0, car_setpoints = 0, car_stop_setpoints = 0;
  can::Setpoint setpoint;
  uint64_t setpoint_us = 0;
  uint32_t setpoints = 0, moving_setpoints_in_stop = 0;
  bool have_vehicle_hb = false, have_planner_hb = false;
  can::Heartbeat planner_hb;
  uint64_t planner_hb_us = 0, max_planner_hb_gap_us = 0;  // the daemon's loop, seen from the bus
  bool measure_hb_gap = false;
  can::Heartbeat vehicle_hb;
  uint64_t vehicle_hb_us = 0;
  bool in_stop = false;
  uint64_t first_safe_stop_us = 0;
  float stop_x = 0, stop_y = 0, max_stop_displacement = 0;

  void poll(uint64_t timeout_us) {
    CanFrame f;
    for (int n = 0; n < 256; ++n) {
      if (bus.receive(&f, now_us(), n == 0 ? timeout_us : 0) != 1) return;
      can::Message m;
      if (decoder.decode(f, now_us(), &m) != can::DecodeResult::kAccepted) continue;
      if (m.kind == can::MessageKind::kPlanStatus) {
        status = m.status;
        status_us = now_us();
        have_status = true;
        const bool stop = status.state == can::PlanState::kSafeStop &&
                          (status.reason == can::PlanReason::kStateStale || status.reason == can::PlanReason::kLinkLost);
        if (stop && !in_stop) {
          in_stop = true;
          if (first_safe_stop_us == 0) first_safe_stop_us = status_us;
          stop_x = state.x_m;
          stop_y = state.y_m;
        } else if (!stop && (status.state == can::PlanState::kExecuting || status.state == can::PlanState::kPlanning)) {
          in_stop = false;
        }
      } else if (m.kind == can::MessageKind::kVehicleState) {
        state = m.state;
        state_us = now_us();
        have_state = true;
        if (in_stop) {
          const float d = hypotf(state.x_m - stop_x, state.y_m - stop_y);
          if (d > max_stop_displacement) max_stop_displacement = d;
        }
      } else if (m.kind == can::MessageKind::kDroneState) {
        drone_state = m.drone_state;
        have_drone_state = true;
        ++drone_states;
      } else if (m.kind == can::MessageKind::kCarState) {
        car_state = m.car_state;
        have_car_state = true;
        ++car_states;
        if ((car_state.flags & can::kCarFlagContact) != 0) ++car_contact_states;
      } else if (m.kind == can::MessageKind::kCarSetpoint) {
        ++car_setpoints;
        if ((m.car_setpoint.flags & can::kCarSetpointFlagStop) != 0) ++car_stop_setpoints;
      } else if (m.kind == can::MessageKind::kHeartbeat && m.heartbeat.node_id == can::kNodeVehicle) {
        vehicle_hb = m.heartbeat;
        vehicle_hb_us = now_us();
        have_vehicle_hb = true;
      } else if (m.kind == can::MessageKind::kHeartbeat && m.heartbeat.node_id == can::kNodePlanner) {
        planner_hb = m.heartbeat;
        const uint64_t t = now_us();
        if (measure_hb_gap && have_planner_hb && t - planner_hb_us > max_planner_hb_gap_us) {
          max_planner_hb_gap_us = t - planner_hb_us;
        }
        planner_hb_us = t;
        have_planner_hb = true;
      } else if (m.kind == can::MessageKind::kSetpoint) {
        setpoint = m.setpoint;
        setpoint_us = now_us();
        ++setpoints;
        if (in_stop && (setpoint.vx_mps != 0.0f || setpoint.vy_mps != 0.0f)) ++moving_setpoints_in_stop;
      }
    }
  }
  void wait_us(uint64_t duration_us) {
    const uint64_t end = now_us() + duration_us;
    while (now_us() < end) poll(2000);
  }
  bool send(const can::MissionCommand& cmd) {
    CanFrame f;
    if (encoder.encode(can::Message(cmd), &f) != Status::kOk) return false;
    return bus.send(f, now_us()) == 1;
  }
  bool acknowledged(uint8_t mission) const {
    return have_status && status.mission_id == mission &&
           (status.state == can::PlanState::kPlanning || status.state == can::PlanState::kExecuting ||
            status.state == can::PlanState::kReached || status.state == can::PlanState::kSafeStop);
  }
  // Sends set_goal + start and repeats them until PlanStatus shows the mission under way.
  // Returns the number of sends (>= 1), 0 if never acknowledged within limit_us.
  int start_mission(uint8_t mission, const float goal[2], uint64_t limit_us) {
    can::MissionCommand set_goal;
    set_goal.command = can::MissionCommandCode::kSetGoal;
    set_goal.mission_id = mission;
    set_goal.goal_x_m = goal[0];
    set_goal.goal_y_m = goal[1];
    can::MissionCommand start;
    start.command = can::MissionCommandCode::kStart;
    start.mission_id = mission;
    const uint64_t end = now_us() + limit_us;
    int sends = 0;
    while (now_us() < end) {
      send(set_goal);
      send(start);
      ++sends;
      const uint64_t retry_at = now_us() + 300000;
      while (now_us() < retry_at) {
        poll(2000);
        if (acknowledged(mission) && status_us > now_us() - 300000) return sends;
      }
    }
    return 0;
  }
  float distance_to(const float goal[2]) const { return hypotf(state.x_m - goal[0], state.y_m - goal[1]); }
};

std::vector<std::string> daemon_args(const Scenario& s, const char* pack) {
  return {"/bin/xdiffuserd", "--can", "vcan0", "--pack", pack, "--step-ms", std::to_string(s.step_ms),
          "--method", s.method, "--plan-deadline-ms", s.method[0] == 'x' ? "3000" : "200"};
}

// ---- multi: one planner, two vehicles crossing paths --------------------------------------
// OGBench medium tasks 1 and 2: cell (1,1) -> (6,6) and (6,1) -> (1,6) (x = 4j - 4, y = 4i - 4),
// whose paths cross. Both must reach their goals within 1 m, their centres never closer than
// delta = 1.4 m at any env step, and no contact (the simulator's own per-step count).
// multi_silent: the same, and vehicle 1's uplink (state + heartbeat) is blocked 1.5 s after both
// execute, until vehicle 0 has reached its goal: vehicle 1 must be safe-stopped within the
// bound and hold still, vehicle 0 must go on around it, and vehicle 1 must resume afterwards.
struct FleetMonitor {
  static constexpr int kVehicles = 2;
  SocketCanTransport bus;
  can::Decoder decoder;
  can::Encoder encoder;
  bool have_state[kVehicles] = {}, have_status[kVehicles] = {};
  can::VehicleState state[kVehicles];
  uint64_t state_us[kVehicles] = {};
  can::PlanStatus status[kVehicles];
  uint64_t status_us[kVehicles] = {};
  bool have_planner_hb = false;
  can::Heartbeat planner_hb;
  float min_distance_m = 1e9f;  // between the newest states of both, whenever one arrives
  uint32_t safe_stops = 0;

  void poll(uint64_t timeout_us) {
    CanFrame f;
    for (int n = 0; n < 256; ++n) {
      if (bus.receive(&f, now_us(), n == 0 ? timeout_us : 0) != 1) return;
      can::Message m;
      if (decoder.decode(f, now_us(), &m) != can::DecodeResult::kAccepted) continue;
      const int v = m.vehicle;
      if (m.kind == can::MessageKind::kVehicleState && v < kVehicles) {
        state[v] = m.state;
        state_us[v] = now_us();
        have_state[v] = true;
        if (have_state[0] && have_state[1]) {
          min_distance_m =
              fminf(min_distance_m, hypotf(state[0].x_m - state[1].x_m, state[0].y_m - state[1].y_m));
        }
      } else if (m.kind == can::MessageKind::kPlanStatus && v < kVehicles) {
        if (m.status.state == can::PlanState::kSafeStop &&
            (!have_status[v] || status[v].state != can::PlanState::kSafeStop)) {
          ++safe_stops;
        }
        status[v] = m.status;
        status_us[v] = now_us();
        have_status[v] = true;
      } else if (m.kind == can::MessageKind::kHeartbeat && m.heartbeat.node_id == can::kNodePlanner) {
        planner_hb = m.heartbeat;
        have_planner_hb = true;
      }
    }
  }
  bool send(can::MissionCommand cmd, int v) {
    can::Message msg(cmd);
    msg.vehicle = static_cast<uint8_t>(v);
    CanFrame f;
    if (encoder.encode(msg, &f) != Status::kOk) return false;
    return bus.send(f, now_us()) == 1;
  }
  bool under_way(int v, uint8_t mission) const {
    return have_status[v] && status[v].mission_id == mission && status[v].state != can::PlanState::kIdle &&
           status[v].state != can::PlanState::kFailed;
  }
  // set_goal + start for every vehicle, repeated until each one's PlanStatus shows its mission.
  int start_missions(const uint8_t* missions, const float (*goals)[2], uint64_t limit_us) {
    const uint64_t end = now_us() + limit_us;
    int sends = 0;
    while (now_us() < end) {
      bool all = true;
      for (int v = 0; v < kVehicles; ++v) {
        if (under_way(v, missions[v])) continue;
        all = false;
        can::MissionCommand set_goal;
        set_goal.command = can::MissionCommandCode::kSetGoal;
        set_goal.mission_id = missions[v];
        set_goal.goal_x_m = goals[v][0];
        set_goal.goal_y_m = goals[v][1];
        can::MissionCommand start;
        start.command = can::MissionCommandCode::kStart;
        start.mission_id = missions[v];
        send(set_goal, v);
        send(start, v);
        ++sends;
      }
      if (all) return sends;
      const uint64_t retry_at = now_us() + 300000;
      while (now_us() < retry_at) poll(2000);
    }
    return 0;
  }
};

int run_multi(const char* pack, bool silence) {
  const float starts[2][2] = {{0.0f, 0.0f}, {0.0f, 20.0f}};
  const float goals[2][2] = {{20.0f, 20.0f}, {20.0f, 0.0f}};
  const uint8_t missions[2] = {21, 22};
  printf(
      "scenario multi%s: medium maze, vehicle 0 (%.0f,%.0f) -> (%.0f,%.0f), vehicle 1 (%.0f,%.0f) -> "
      "(%.0f,%.0f), "
      "pp-xdiffuser, step 20 ms\n",
      silence ? "_silent" : "", static_cast<double>(starts[0][0]), static_cast<double>(starts[0][1]),
      static_cast<double>(goals[0][0]), static_cast<double>(goals[0][1]), static_cast<double>(starts[1][0]),
      static_cast<double>(starts[1][1]), static_cast<double>(goals[1][0]), static_cast<double>(goals[1][1]));
  FaultProxy proxy;  // no faults: it only joins vcan0 (planner) and vcan1 (vehicles)
  FleetMonitor mon;
  if (!proxy.open() || mon.bus.open("vcan1") != Status::kOk) {
    printf("FAIL cannot open vcan0/vcan1\n");
    return 1;
  }
  Scenario plain{};
  plain.name = "multi";
  proxy.start(plain);
  pid_t vehicle = spawn({"/bin/xd_vehicle_sim", "--can", "vcan1", "--maze", "medium", "--vehicles", "2",
                         "--start", "0,0", "--start", "0,20", "--step-ms", "20"},
                        "/tmp/vehicle.log");
  mon.poll(300000);
  // The state timeout is 250 ms here (100 ms by default): a whole-VM stall under TCG longer than
  // 100 ms is a safe stop and a joint replan, which this test does not need to provoke. A joint
  // plan of two agents took 4.9 s under TCG (about 40 ms natively): the deadline is 20 s.
  pid_t daemon = spawn({"/bin/xdiffuserd", "--can", "vcan0", "--pack", pack, "--vehicles", "2", "--method",
                        "xdiffuser", "--step-ms", "20", "--plan-deadline-ms", "20000", "--state-timeout-ms",
                        "250", "--vehicle-timeout-ms", "600"},
                       "/tmp/daemon.log");
  const uint64_t boot_end = now_us() + 20000000;
  while (!(mon.have_status[0] && mon.have_status[1]) && now_us() < boot_end) mon.poll(5000);
  check(mon.have_status[0] && mon.have_status[1], "daemon up (PlanStatus of both vehicles on the bus)");
  const uint64_t link_end = now_us() + 5000000;
  while (now_us() < link_end && !(mon.have_planner_hb && (mon.planner_hb.health_flags & 3) == 3))
    mon.poll(5000);
  check(mon.have_planner_hb && (mon.planner_hb.health_flags & 3) == 3,
        "planner heartbeat reports both links ok (health_flags bits 0 and 1)",
        fmt("flags 0x%02x", mon.planner_hb.health_flags));
  mon.poll(300000);
  const uint64_t t0 = now_us();
  const int sends = mon.start_missions(missions, goals, 10000000);
  check(sends > 0, "both missions acknowledged (goal + start per vehicle id)", fmt("%d send(s)", sends));
  bool reached = false, reached_0_while_silent = false;
  uint64_t both_executing_at = 0, fault_at = 0, stop_seen_at = 0, restored_at = 0;
  float stop_x = 0, stop_y = 0, max_stop_displacement = 0;
  bool settled = false;
  proxy.set_silent_vehicle(1);
  const uint64_t limit = t0 + 90000000;  // generous: TCG, joint plans of 2.5-5 s, holds during replans
  while (now_us() < limit) {
    mon.poll(2000);
    const uint64_t t = now_us();
    reached = mon.have_status[0] && mon.have_status[1] && mon.status[0].state == can::PlanState::kReached &&
              mon.status[1].state == can::PlanState::kReached && mon.status[0].mission_id == missions[0] &&
              mon.status[1].mission_id == missions[1];
    if (reached) break;
    if (!silence) continue;
    const bool executing = mon.status[0].state == can::PlanState::kExecuting &&
                           mon.status[1].state == can::PlanState::kExecuting;
    if (both_executing_at == 0 && executing) both_executing_at = t;
    if (fault_at == 0 && both_executing_at != 0 && t > both_executing_at + 1500000) {
      proxy.set_vehicle_silent(true);
      fault_at = t;
      printf("fault: vehicle 1 -> planner silenced at +%.0f ms\n", ms(t - t0));
    }
    if (fault_at != 0 && stop_seen_at == 0 && mon.status_us[1] > fault_at &&
        mon.status[1].state == can::PlanState::kSafeStop) {
      stop_seen_at = mon.status_us[1];
    }
    // The hold is at the last state the planner had (up to a state timeout old): the vehicle
    // steers back there, then must stay. Its position 0.5 s after the stop is the reference.
    if (stop_seen_at != 0 && !settled && t > stop_seen_at + 500000) {
      settled = true;
      stop_x = mon.state[1].x_m;
      stop_y = mon.state[1].y_m;
    }
    if (settled && restored_at == 0) {
      max_stop_displacement =
          fmaxf(max_stop_displacement, hypotf(mon.state[1].x_m - stop_x, mon.state[1].y_m - stop_y));
    }
    const bool zero_reached = mon.status[0].state == can::PlanState::kReached;
    if (fault_at != 0 && restored_at == 0 && (zero_reached || t > fault_at + 40000000)) {
      reached_0_while_silent = zero_reached;
      proxy.set_vehicle_silent(false);
      restored_at = t;
      printf("fault: vehicle 1 -> planner restored at +%.0f ms\n", ms(t - t0));
    }
  }
  const uint64_t mission_ms = (now_us() - t0) / 1000;
  mon.poll(500000);
  check(reached, "both vehicles reached their goals (PlanStatus reached)",
        fmt("after %llu ms", static_cast<unsigned long long>(mission_ms)));
  for (int v = 0; v < 2; ++v) {
    const float d = hypotf(mon.state[v].x_m - goals[v][0], mon.state[v].y_m - goals[v][1]);
    check(mon.have_state[v] && d <= 1.0f,
          v == 0 ? "vehicle 0 within 1 m of its goal" : "vehicle 1 within 1 m of its goal",
          fmt("%.3f m", static_cast<double>(d)));
  }
  check(mon.min_distance_m >= 1.4f, "centres never closer than delta = 1.4 m (bus states)",
        fmt("closest %.3f m", static_cast<double>(mon.min_distance_m)));

  if (silence) {
    const uint64_t latency = stop_seen_at > fault_at ? stop_seen_at - fault_at : 0;
    // Bound: the state timeout of this scenario (250 ms) + one loop (5 ms), + 200 ms of TCG slack
    // (measured 247-274 ms; the vehicle link is declared lost only at 600 ms).
    check(fault_at != 0 && stop_seen_at != 0 && latency <= 455000,
          "silent vehicle 1 safe-stopped within the bound (PlanStatus 0x201)",
          fmt("%.1f ms after the silence (bound 255 ms + 200 ms TCG slack)", ms(latency)));
    check(settled && max_stop_displacement < 0.3f,
          "vehicle 1 held still while silent (from 0.5 s after its stop)",
          fmt("moved %.3f m", static_cast<double>(max_stop_displacement)));
    check(reached_0_while_silent, "vehicle 0 went on around the parked vehicle 1 and reached its goal");
  }

  stop_child(daemon, SIGTERM);
  stop_child(vehicle, SIGTERM);
  proxy.stop();
  const std::string dlog = slurp("/tmp/daemon.log");
  const std::string vlog = slurp("/tmp/vehicle.log");
  printf("---- /tmp/daemon.log\n%s---- /tmp/vehicle.log\n%s----\n", dlog.c_str(), vlog.c_str());
  // The simulator's own count, at every env step of the one Box2D world.
  const std::string contacts =
      vlog.substr(vlog.rfind(" contacts ") == std::string::npos ? vlog.size() : vlog.rfind(" contacts "));
  const size_t sep_at = contacts.find("min_separation_m=");
  const double min_sep = sep_at == std::string::npos ? -1.0 : strtod(contacts.c_str() + sep_at + 17, nullptr);
  check(stat_of(vlog, "contacts", "contact_steps") == 0, "zero agent-agent contacts in the simulator",
        fmt("contact_steps=%ld", stat_of(vlog, "contacts", "contact_steps")));
  check(min_sep >= 1.4, "simulator: centres never closer than 1.4 m at any env step", fmt("%.3f m", min_sep));
  check(stat_of(dlog, "stats", "reached") == 2, "daemon counted both missions reached");
  check(stat_of(dlog, "stats", "plans") >= 1, "joint plans made",
        fmt("plans=%ld replans=%ld safe_stops=%ld", stat_of(dlog, "stats", "plans"),
            stat_of(dlog, "stats", "replans"), stat_of(dlog, "stats", "safe_stops")));
  if (silence) {
    check(stat_of(dlog, "stats", "parked_agents") >= 1, "a joint replan with vehicle 1 parked",
          fmt("parked_agents=%ld", stat_of(dlog, "stats", "parked_agents")));
    check(stat_of(dlog, "stats", "resumes") >= 1, "vehicle 1 resumed after its link came back");
    check(stat_of(dlog, "stats", "max_stop_latency_ms") <= 455, "planner's own last-state-to-stop latency",
          fmt("%ld ms (bound 255 + 200 ms TCG slack)", stat_of(dlog, "stats", "max_stop_latency_ms")));
  }
  check(stat_of(dlog, "link_stats", "kernel_drops", true) == 0 &&
            stat_of(dlog, "link_stats", "kernel_drops") == 0 &&
            stat_of(vlog, "link_stats", "kernel_drops") == 0,
        "no kernel receive-buffer drops");
  printf(
      "hil: scenario multi%s: %d failure(s), mission %llu ms, bus closest %.3f m, simulator closest %.3f m\n",
      silence ? "_silent" : "", g_failures, static_cast<unsigned long long>(mission_ms),
      static_cast<double>(mon.min_distance_m), min_sep);
  return g_failures == 0 ? 0 : 1;
}

// ---- drone: an inspection mission flown over the bus --------------------------------------
// xdiffuserd --mission (8 POIs on the drone pack's graph, built by `xdtool mission --pack`) and
// xd_vehicle_sim --world drone at (1, 1, 1), through the proxy (no faults). The operator sends
// only start (the mission is preloaded) and repeats it until acknowledged. Checks: PlanStatus
// reached, the daemon's coverage record (every POI, by its viewpoint groups), zero contact in the
// simulator's stats, no plan fell back to the waypoints, the heartbeat rate through the tour
// and every window's plan, a clean bus.
int run_drone_scenario(const char* pack, const char* mission_file) {
  constexpr uint8_t kMission = 5;
  constexpr uint32_t kLimitS = 150;  // ~32 s of mission; plans under TCG are tens of times slower
  printf("scenario drone: bridge 1, start (1,1,1), mission %s (id %u), xdiffuser windows\n", mission_file,
         kMission);
  FaultProxy proxy;
  Monitor mon;
  if (!proxy.open() || mon.bus.open("vcan1") != Status::kOk) {
    printf("FAIL cannot open vcan0/vcan1\n");
    return 1;
  }
  Scenario plain{};
  plain.name = "drone";
  proxy.start(plain);
  pid_t vehicle = spawn(
      {"/bin/xd_vehicle_sim", "--can", "vcan1", "--world", "drone", "--bridge-seed", "1", "--start", "1,1,1"},
      "/tmp/vehicle.log");
  mon.wait_us(300000);
  pid_t daemon = spawn({"/bin/xdiffuserd", "--can", "vcan0", "--pack", pack, "--mission", mission_file,
                        "--mission-id", std::to_string(kMission), "--plan-deadline-ms", "3000"},
                       "/tmp/daemon.log");
  const uint64_t boot_end = now_us() + 20000000;
  while (!(mon.have_planner_hb && (mon.planner_hb.health_flags & 1) != 0) && now_us() < boot_end)
    mon.poll(5000);
  check(mon.have_planner_hb && (mon.planner_hb.health_flags & 1) != 0,
        "planner heartbeat reports the drone link ok");
  check(mon.have_drone_state, "drone states on the bus", fmt("%u so far", mon.drone_states));
  mon.wait_us(300000);

  can::MissionCommand start;
  start.command = can::MissionCommandCode::kStart;
  start.mission_id = kMission;
  const uint64_t mission_t0 = now_us();
  mon.measure_hb_gap = true;
  int sends = 0;
  while (now_us() < mission_t0 + 5000000 &&
         !(mon.acknowledged(kMission) && mon.status_us > now_us() - 300000)) {
    mon.send(start);
    ++sends;
    const uint64_t retry_at = now_us() + 300000;
    while (now_us() < retry_at && !mon.acknowledged(kMission)) mon.poll(2000);
  }
  check(mon.acknowledged(kMission), "mission start acknowledged", fmt("%d send(s)", sends));
  bool reached = false;
  uint8_t progress_at_reached = 0;
  while (now_us() < mission_t0 + uint64_t{kLimitS} * 1000000) {
    mon.poll(2000);
    if (mon.have_status && mon.status.mission_id == kMission &&
        mon.status.state == can::PlanState::kReached) {
      reached = true;
      progress_at_reached = mon.status.progress_pct;
      break;
    }
    if (mon.have_status && mon.status.state == can::PlanState::kFailed) break;
  }
  const uint64_t mission_ms = (now_us() - mission_t0) / 1000;
  mon.measure_hb_gap = false;
  check(reached, "mission reached (PlanStatus reached)",
        fmt("after %llu ms", static_cast<unsigned long long>(mission_ms)));
  check(progress_at_reached == 100, "PlanStatus progress: every POI covered",
        fmt("%u %%", progress_at_reached));
  // 10 Hz nominal; the tour (1 s budget) and every window's plan run on the planner thread.
  check(mon.max_planner_hb_gap_us <= 500000,
        "planner heartbeat kept its rate through the tour and every plan",
        fmt("longest gap %.1f ms (nominal 100 ms, bound 500 ms)", ms(mon.max_planner_hb_gap_us)));
  mon.wait_us(500000);
  stop_child(daemon, SIGTERM);
  stop_child(vehicle, SIGTERM);
  proxy.stop();

  const std::string dlog = slurp("/tmp/daemon.log");
  const std::string vlog = slurp("/tmp/vehicle.log");
  printf("---- /tmp/daemon.log\n%s---- /tmp/vehicle.log\n%s----\n", dlog.c_str(), vlog.c_str());
  const long covered = stat_of(dlog, "stats", "covered"), pois = stat_of(dlog, "stats", "pois");
  check(stat_of(dlog, "stats", "reached") == 1, "daemon counted the mission reached");
  check(pois == 8 && covered == 8, "daemon's coverage record: all 8 POIs (viewpoint vertex within 0.5 m)",
        fmt("%ld/%ld", covered, pois));
  // The mission carries sampled viewpoints (xdtool mission --pack's defaults): the tour job
  // inserted them into the pack graph.
  check(stat_of(dlog, "plan_stats", "viewpoints") > 0, "the mission's viewpoints inserted into the graph",
        fmt("viewpoints=%ld insert_ms=%ld", stat_of(dlog, "plan_stats", "viewpoints"),
            stat_of(dlog, "plan_stats", "insert_ms")));
  check(stat_of(vlog, "stats", "contact_steps") == 0, "zero contact in the simulator",
        fmt("contact_steps=%ld", stat_of(vlog, "stats", "contact_steps")));
  const long windows = stat_of(dlog, "plan_stats", "windows");
  check(windows >= 3 && stat_of(dlog, "plan_stats", "windows_not_exact") == 0,
        "every receding-horizon window planned exactly",
        fmt("windows=%ld not_exact=%ld max_plan_ms=%ld", windows,
            stat_of(dlog, "plan_stats", "windows_not_exact"), stat_of(dlog, "plan_stats", "max_plan_ms")));
  check(stat_of(dlog, "stats", "safe_stops") == 0, "no safe stop on a clean bus");
  check(stat_of(dlog, "link_stats", "lost") == 0 && stat_of(vlog, "link_stats", "lost") == 0,
        "no frame lost on a clean bus",
        fmt("%ld / %ld", stat_of(dlog, "link_stats", "lost"), stat_of(vlog, "link_stats", "lost")));
  check(stat_of(dlog, "link_stats", "kernel_drops") == 0 && stat_of(vlog, "link_stats", "kernel_drops") == 0,
        "no kernel receive-buffer drops");
  printf(
      "hil: scenario drone: %d failure(s), mission %llu ms, covered %ld/%ld, reference_waits=%ld, "
      "tour_ms=%ld\n",
      g_failures, static_cast<unsigned long long>(mission_ms), covered, pois,
      stat_of(dlog, "plan_stats", "reference_waits"), stat_of(dlog, "plan_stats", "tour_ms"));
  return g_failures == 0 ? 0 : 1;
}

// ---- car: one short problem driven over the bus -------------------------------------------
// xdiffuserd on a car pack (its car mode: the car's control law onboard, CarSetpoint out) and
// xd_vehicle_sim --world car in the large maze, through the proxy (no faults). The problem: the
// car at rest at (4, 8) facing +x, the goal (16, 8) three cells down the same corridor. Checks:
// PlanStatus reached, the car within 1 m of the goal (its own CarState), zero wall contact (the
// simulator's count, and no CarState with the contact flag), no safe stop, a clean bus, and the
// car brought to rest by the daemon's stop setpoints once reached.
int run_car_scenario(const char* pack) {
  constexpr uint8_t kMission = 9;
  constexpr uint32_t kLimitS = 60;  // ~7 s of driving; plans under TCG are tens of times slower
  const float goal[2] = {16.0f, 8.0f};
  printf("scenario car: large maze, start (4, 8) heading 0 rad, goal (16, 8), pack %s\n", pack);
  FaultProxy proxy;
  Monitor mon;
  if (!proxy.open() || mon.bus.open("vcan1") != Status::kOk) {
    printf("FAIL cannot open vcan0/vcan1\n");
    return 1;
  }
  Scenario plain{};
  plain.name = "car";
  proxy.start(plain);
  pid_t vehicle = spawn(
      {"/bin/xd_vehicle_sim", "--can", "vcan1", "--world", "car", "--maze", "large", "--start", "4,8,0"},
      "/tmp/vehicle.log");
  mon.wait_us(300000);
  // A 300 ms state timeout: this scenario is about driving the car over the bus (the stop's
  // timing is the fault scenarios' and hal_car_daemon_test's); with 100 ms, a whole-VM stall
  // under TCG on a loaded host (seen: 135 ms, the daemon's loop gap 140 ms) safe-stopped it.
  pid_t daemon = spawn({"/bin/xdiffuserd", "--can", "vcan0", "--pack", pack, "--plan-deadline-ms", "3000",
                        "--state-timeout-ms", "300", "--vehicle-timeout-ms", "600"},
                       "/tmp/daemon.log");
  const uint64_t boot_end = now_us() + 20000000;
  while (!(mon.have_planner_hb && (mon.planner_hb.health_flags & 1) != 0) && now_us() < boot_end)
    mon.poll(5000);
  check(mon.have_planner_hb && (mon.planner_hb.health_flags & 1) != 0,
        "planner heartbeat reports the car link ok");
  check(mon.have_car_state, "car states on the bus", fmt("%u so far", mon.car_states));
  mon.wait_us(300000);

  const uint64_t mission_t0 = now_us();
  const int sends = mon.start_mission(kMission, goal, 5000000);
  check(sends > 0, "mission acknowledged", fmt("%d send(s)", sends));
  bool reached = false;
  while (now_us() < mission_t0 + uint64_t{kLimitS} * 1000000) {
    mon.poll(2000);
    if (mon.have_status && mon.status.mission_id == kMission &&
        mon.status.state == can::PlanState::kReached) {
      reached = true;
      break;
    }
    if (mon.have_status && mon.status.state == can::PlanState::kFailed) break;
  }
  const uint64_t mission_ms = (now_us() - mission_t0) / 1000;
  check(reached, "goal reached (PlanStatus reached)",
        fmt("after %llu ms", static_cast<unsigned long long>(mission_ms)));
  mon.wait_us(2000000);  // the daemon's stop setpoints bring the car to rest
  const float dist = hypotf(mon.car_state.x_m - goal[0], mon.car_state.y_m - goal[1]);
  check(dist <= 1.0f, "the car is within 1 m of the goal (its CarState)",
        fmt("%.2f m at (%.3f, %.3f)", static_cast<double>(dist), static_cast<double>(mon.car_state.x_m),
            static_cast<double>(mon.car_state.y_m)));
  check(fabsf(mon.car_state.speed_mps) < 0.01f && mon.car_stop_setpoints > 0,
        "stopped after reaching: stop setpoints (speed 0, steering held), the car at rest",
        fmt("speed %.3f m/s, %u stop setpoints of %u", static_cast<double>(mon.car_state.speed_mps),
            mon.car_stop_setpoints, mon.car_setpoints));
  check(mon.car_state.contact_steps == 0 && mon.car_contact_states == 0, "no wall contact seen on the bus",
        fmt("contact_steps=%u, %u states with the contact flag", mon.car_state.contact_steps,
            mon.car_contact_states));
  stop_child(daemon, SIGTERM);
  stop_child(vehicle, SIGTERM);
  proxy.stop();

  const std::string dlog = slurp("/tmp/daemon.log");
  const std::string vlog = slurp("/tmp/vehicle.log");
  printf("---- /tmp/daemon.log\n%s---- /tmp/vehicle.log\n%s----\n", dlog.c_str(), vlog.c_str());
  check(stat_of(dlog, "stats", "reached") == 1, "daemon counted the mission reached");
  check(stat_of(vlog, "stats", "contact_steps") == 0, "zero wall contact in the simulator",
        fmt("contact_steps=%ld", stat_of(vlog, "stats", "contact_steps")));
  check(stat_of(dlog, "stats", "safe_stops") == 0, "no safe stop on a clean bus");
  check(stat_of(dlog, "link_stats", "lost") == 0 && stat_of(vlog, "link_stats", "lost") == 0,
        "no frame lost on a clean bus",
        fmt("%ld / %ld", stat_of(dlog, "link_stats", "lost"), stat_of(vlog, "link_stats", "lost")));
  check(stat_of(dlog, "link_stats", "kernel_drops") == 0 && stat_of(vlog, "link_stats", "kernel_drops") == 0,
        "no kernel receive-buffer drops");
  printf(
      "hil: scenario car: %d failure(s), mission %llu ms, final distance %.2f m, plans=%ld replans=%ld "
      "max_plan_ms=%ld\n",
      g_failures, static_cast<unsigned long long>(mission_ms), static_cast<double>(dist),
      stat_of(dlog, "stats", "plans"), stat_of(dlog, "stats", "replans"),
      stat_of(dlog, "stats", "max_plan_ms"));
  return g_failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: xd_hil_scenario SCENARIO PACK\n");
    return 2;
  }
  if (strcmp(argv[1], "multi") == 0 || strcmp(argv[1], "multi_silent") == 0) {
    struct stat pack_stat;
    if (stat(argv[2], &pack_stat) != 0) {
      printf("FAIL pack %s is not in the VM\n", argv[2]);
      return 1;
    }
    signal(SIGPIPE, SIG_IGN);
    return run_multi(argv[2], strcmp(argv[1], "multi_silent") == 0);
  }
  if (strcmp(argv[1], "car") == 0) {
    struct stat pack_stat;
    if (stat(argv[2], &pack_stat) != 0) {
      printf("FAIL pack %s is not in the VM\n", argv[2]);
      return 1;
    }
    signal(SIGPIPE, SIG_IGN);
    return run_car_scenario(argv[2]);
  }
  if (strcmp(argv[1], "drone") == 0) {
    struct stat file_stat;
    for (int a = 2; a < 4; ++a) {
      if (a >= argc || stat(argv[a], &file_stat) != 0) {
        printf("FAIL drone needs PACK MISSION in the VM (%s)\n", a < argc ? argv[a] : "missing argument");
        return 1;
      }
    }
    signal(SIGPIPE, SIG_IGN);
    return run_drone_scenario(argv[2], argv[3]);
  }
  const Scenario* sc = nullptr;
  for (const Scenario& s : kScenarios) {
    if (strcmp(s.name, argv[1]) == 0) sc = &s;
  }
  if (sc == nullptr) {
    fprintf(stderr, "xd_hil_scenario: unknown scenario %s\n", argv[1]);
    return 2;
  }
  const char* pack = argv[2];
  struct stat st;
  if (stat(pack, &st) != 0) {
    printf("FAIL pack %s is not in the VM\n", pack);
    return 1;
  }
  signal(SIGPIPE, SIG_IGN);
  printf("scenario %s: maze %s start %.2f,%.2f goal %.2f,%.2f method %s step %u ms\n", sc->name, sc->maze,
         static_cast<double>(sc->start[0]), static_cast<double>(sc->start[1]), static_cast<double>(sc->goal[0]),
         static_cast<double>(sc->goal[1]), sc->method, sc->step_ms);

  FaultProxy proxy;
  Monitor mon;
  if (!proxy.open() || mon.bus.open("vcan1") != Status::kOk) {
    printf("FAIL cannot open vcan0/vcan1\n");
    return 1;
  }
  proxy.start(*sc);

  // Receivers first (frames sent before a socket is bound are lost): vehicle, then planner.
  const std::string start = fmt("%.3f,%.3f", static_cast<double>(sc->start[0]), static_cast<double>(sc->start[1]));
  pid_t vehicle = spawn({"/bin/xd_vehicle_sim", "--can", "vcan1", "--maze", sc->maze, "--start", start, "--step-ms",
                         std::to_string(sc->step_ms)},
                        "/tmp/vehicle.log");
  mon.wait_us(300000);
  std::vector<std::string> daemon_logs = {"/tmp/daemon.log"};
  pid_t daemon = spawn(daemon_args(*sc, pack), daemon_logs[0]);
  // Wait for the daemon's first status (its "ready").
  const uint64_t boot_end = now_us() + 10000000;
  while (!mon.have_status && now_us() < boot_end) mon.poll(5000);
  check(mon.have_status, "daemon up (PlanStatus seen on the vehicle bus)");
  // An operator waits until the planner's heartbeat says "vehicle link ok" (bit 0).
  const uint64_t link_end = now_us() + 5000000;
  while (now_us() < link_end) {
    mon.poll(5000);
    if (mon.have_planner_hb && (mon.planner_hb.health_flags & 1) != 0) break;
  }
  check(mon.have_planner_hb && (mon.planner_hb.health_flags & 1) != 0, "planner heartbeat reports the link ok");

  const uint8_t mission = 7;
  const uint64_t mission_t0 = now_us();
  // Link ok needs only a state; wait for a few vehicle heartbeats (10 Hz) too, so that the
  // planner has seen the first frame of every stream before a fault can hit it.
  mon.wait_us(300000);
  // The faults start with the mission: commands cross them and the operator repeats.
  proxy.enable_faults(true);
  mon.measure_hb_gap = !sc->restart;  // a killed planner sends nothing, by design
  int sends = mon.start_mission(mission, sc->goal, 5000000);
  check(sends > 0, "mission acknowledged (goal + start)", fmt("%d send(s)", sends));

  uint64_t fault_at = 0, kill_at = 0, vehicle_stopped_at = 0;
  float stop_check_x = 0, stop_check_y = 0;
  bool vehicle_still = true, restored = false;
  const uint64_t limit_end = mission_t0 + uint64_t{sc->limit_s} * 1000000;
  bool reached = false;
  while (now_us() < limit_end) {
    mon.poll(2000);
    const uint64_t t = now_us();
    if (mon.have_status && mon.status.mission_id == mission && mon.status.state == can::PlanState::kReached) {
      reached = true;
      break;
    }
    const bool executing = mon.have_status && mon.status.state == can::PlanState::kExecuting;
    if (sc->silence && fault_at == 0 && executing && t - mission_t0 > 1500000) {
      proxy.set_vehicle_silent(true);
      fault_at = t;
      mon.first_safe_stop_us = 0;  // measure this stop only
      mon.max_stop_displacement = 0.0f;
      mon.moving_setpoints_in_stop = 0;
      printf("fault: vehicle -> planner silenced at +%.0f ms\n", ms(t - mission_t0));
    }
    if (sc->silence && fault_at != 0 && !restored && t > fault_at + 1500000) {
      restored = true;
      proxy.set_vehicle_silent(false);
      printf("fault: vehicle -> planner restored\n");
    }
    if (sc->restart && kill_at == 0 && executing && t - mission_t0 > 1500000) {
      kill(daemon, SIGKILL);
      waitpid(daemon, nullptr, 0);
      kill_at = t;
      printf("fault: planner killed (SIGKILL) at +%.0f ms\n", ms(t - mission_t0));
    }
    // The vehicle reports "not following" in its heartbeat (bit 0 of health_flags).
    if (kill_at != 0 && daemon > 0 && vehicle_stopped_at == 0 && mon.have_vehicle_hb &&
        (mon.vehicle_hb.health_flags & 1) == 0 && mon.vehicle_hb_us > kill_at) {
      vehicle_stopped_at = mon.state_us;
      stop_check_x = mon.state.x_m;
      stop_check_y = mon.state.y_m;
    }
    if (vehicle_stopped_at != 0 && daemon > 0 && t < kill_at + 1000000 &&
        hypotf(mon.state.x_m - stop_check_x, mon.state.y_m - stop_check_y) > 0.001f) {
      vehicle_still = false;
    }
    if (kill_at != 0 && daemon > 0 && t > kill_at + 1000000) {
      daemon_logs.push_back("/tmp/daemon2.log");
      daemon = spawn(daemon_args(*sc, pack), daemon_logs.back());
      daemon = -daemon;  // marks "restarted"; the pid is -daemon
      printf("fault: new planner started at +%.0f ms\n", ms(now_us() - mission_t0));
      // The new daemon knows no mission: the operator sees it idle and sends it again.
      const uint64_t idle_end = now_us() + 5000000;
      while (now_us() < idle_end && !(mon.have_status && mon.status.state == can::PlanState::kIdle &&
                                      mon.status_us > kill_at + 1000000)) {
        mon.poll(2000);
      }
      check(mon.status.state == can::PlanState::kIdle, "new planner reports idle (no mission)");
      const int again = mon.start_mission(mission, sc->goal, 5000000);
      check(again > 0, "mission re-sent to the new planner and acknowledged", fmt("%d send(s)", again));
    }
  }
  const uint64_t mission_ms = (now_us() - mission_t0) / 1000;
  mon.measure_hb_gap = false;
  if (!sc->restart) {
    // 10 Hz nominal: plans run on the daemon's planner thread (nice 19), so no plan pauses its
    // loop. Before, a plan held every output back for its whole duration: 1.3-3 s for the giant
    // pack under TCG. Bound: 100 ms + 400 ms of TCG scheduling slack (gaps up to 300 ms were
    // measured with two VMs on a loaded host, in scenarios whose plans take < 0.1 s).
    check(mon.max_planner_hb_gap_us <= 500000, "planner heartbeat kept its rate through every plan",
          fmt("longest gap %.1f ms (nominal 100 ms, bound 500 ms)", ms(mon.max_planner_hb_gap_us)));
  }
  check(reached, "goal reached (PlanStatus reached)", fmt("after %llu ms", static_cast<unsigned long long>(mission_ms)));
  check(mon.have_state && mon.distance_to(sc->goal) <= 1.0f, "vehicle within 1 m of the goal",
        fmt("%.3f m", static_cast<double>(mon.distance_to(sc->goal))));
  // Faults off, then long enough for a good frame on every periodic stream (heartbeats: 10 Hz)
  // to reveal the last drop, then stop everyone.
  proxy.enable_faults(false);
  mon.wait_us(500000);

  const pid_t daemon_pid = daemon < 0 ? -daemon : daemon;
  stop_child(daemon_pid, SIGTERM);
  stop_child(vehicle, SIGTERM);
  proxy.stop();

  const std::string dlog = slurp(daemon_logs.back());
  const std::string vlog = slurp("/tmp/vehicle.log");
  for (const std::string& p : daemon_logs) printf("---- %s\n%s", p.c_str(), slurp(p).c_str());
  printf("---- /tmp/vehicle.log\n%s----\n", vlog.c_str());

  const uint32_t drop_p = proxy.to_planner.dropped, drop_v = proxy.to_vehicle.dropped;
  const uint32_t corrupt_p = proxy.to_planner.corrupted, corrupt_v = proxy.to_vehicle.corrupted;
  printf("proxy: to_planner forwarded=%u dropped=%u corrupted=%u blocked=%u; to_vehicle forwarded=%u dropped=%u "
         "corrupted=%u\n",
         proxy.to_planner.forwarded.load(), drop_p, corrupt_p, proxy.to_planner.blocked.load(),
         proxy.to_vehicle.forwarded.load(), drop_v, corrupt_v);
  const long d_lost = stat_of(dlog, "link_stats", "lost"), v_lost = stat_of(vlog, "link_stats", "lost");
  const long d_crc = stat_of(dlog, "link_stats", "bad_crc"), v_crc = stat_of(vlog, "link_stats", "bad_crc");
  const long d_stale = stat_of(dlog, "link_stats", "stale"), v_stale = stat_of(vlog, "link_stats", "stale");
  const long d_kdrop = stat_of(dlog, "link_stats", "kernel_drops"), v_kdrop = stat_of(vlog, "link_stats", "kernel_drops");
  const long safe_stops = stat_of(dlog, "stats", "safe_stops");
  printf("daemon: lost=%ld bad_crc=%ld stale=%ld kernel_drops=%ld safe_stops=%ld; vehicle: lost=%ld bad_crc=%ld "
         "stale=%ld kernel_drops=%ld\n",
         d_lost, d_crc, d_stale, d_kdrop, safe_stops, v_lost, v_crc, v_stale, v_kdrop);
  check(d_kdrop == 0 && v_kdrop == 0, "no kernel receive-buffer drops");

  if (sc->drop_every > 0) {
    check(drop_p > 10 && drop_v > 10, "frames dropped both ways", fmt("%u to planner, %u to vehicle", drop_p, drop_v));
    // Every drop on a periodic stream is a counter gap; a dropped command or chunk shows as one
    // only if another follows (the operator's retries make sure the mission still arrives).
    const uint32_t per_p = proxy.to_planner.dropped_periodic, per_v = proxy.to_vehicle.dropped_periodic;
    check(d_lost >= per_p && d_lost <= drop_p, "planner counted every dropped frame as lost",
          fmt("lost %ld, dropped %u (%u periodic)", d_lost, drop_p, per_p));
    check(v_lost >= per_v && v_lost <= drop_v, "vehicle counted every dropped frame as lost",
          fmt("lost %ld, dropped %u (%u periodic)", v_lost, drop_v, per_v));
    check(safe_stops == 0, "single drops never trigger a safe stop");
  }
  if (sc->corrupt_every > 0) {
    check(corrupt_p > 10 && corrupt_v > 10, "frames corrupted both ways", fmt("%u / %u", corrupt_p, corrupt_v));
    check(d_crc == corrupt_p, "planner rejected every corrupted frame (bad_crc)", fmt("%ld of %u", d_crc, corrupt_p));
    check(v_crc == corrupt_v, "vehicle rejected every corrupted frame (bad_crc)", fmt("%ld of %u", v_crc, corrupt_v));
    check(safe_stops == 0, "corruption never triggers a safe stop");
  }
  if (sc->delay_ms > 0) {
    // A frame's age is counted from its kernel receive stamp on the receiving socket, so the
    // proxy's 30 ms hold is not part of it: a stale frame is one its receiver read more than
    // 100 ms after arrival. Under TCG that happens to a frame now and then (one in 415 in a CI
    // run); a systematic failure (a delay counted as age, a receiver that falls behind) makes
    // most frames stale, so the bar is 1 % of the frames each side accepted.
    const long d_accepted = stat_of(dlog, "link_stats", "accepted");
    const long v_accepted = stat_of(vlog, "link_stats", "accepted");
    check(d_accepted > 100 && v_accepted > 100 && d_stale >= 0 && v_stale >= 0 &&
              d_stale * 100 <= d_accepted && v_stale * 100 <= v_accepted,
          "30 ms of delay: at most 1 % of frames read stale on either side",
          fmt("daemon %ld of %ld, vehicle %ld of %ld", d_stale, d_accepted, v_stale, v_accepted));
    check(safe_stops == 0, "delay never triggers a safe stop");
  }
  if (sc->silence) {
    const uint64_t last = proxy.last_state_forwarded_us();
    (void)last;
    const bool stopped = mon.first_safe_stop_us != 0 && fault_at != 0;
    const uint64_t latency = stopped ? mon.first_safe_stop_us - fault_at : 0;
    // Documented bound: state timeout 100 ms + one loop (5 ms), plans or not (they run on the
    // planner thread); measured from the silence start on the monitor, with 100 ms of TCG slack.
    check(stopped && latency <= 205000, "safe stop commanded within the bound after the vehicle went silent",
          fmt("%.1f ms after silence (bound 105 ms + 100 ms TCG slack)", ms(latency)));
    check(stat_of(dlog, "stats", "max_stop_latency_ms") <= 205, "planner's own last-state-to-stop latency <= 205 ms",
          fmt("%ld ms", stat_of(dlog, "stats", "max_stop_latency_ms")));
    check(mon.moving_setpoints_in_stop == 0, "only zero-velocity setpoints during the stop",
          fmt("%u moving", mon.moving_setpoints_in_stop));
    check(mon.max_stop_displacement < 0.3f, "vehicle held still during the stop",
          fmt("moved %.3f m", static_cast<double>(mon.max_stop_displacement)));
    check(stat_of(dlog, "stats", "resumes") >= 1, "planner resumed after the vehicle came back");
  }
  if (sc->restart) {
    const uint64_t stop_latency = vehicle_stopped_at > kill_at ? vehicle_stopped_at - kill_at : 0;
    // Setpoint timeout 250 ms + one env step, seen through the 10 Hz heartbeat (+100 ms).
    check(vehicle_stopped_at != 0 && stop_latency <= 250000 + sc->step_ms * 1000 + 100000 + 100000,
          "vehicle stopped on stale setpoints after the planner died",
          fmt("heartbeat says stopped %.1f ms after the kill (bound 250 + %u + 100 + 100 ms TCG slack)",
              ms(stop_latency), sc->step_ms));
    // The first stop is the one after the kill (the vehicle starts out not following); a later
    // one can come from a whole-VM stall under TCG, which both programs also ride out.
    const long age = stat_of(vlog, "stopped", "setpoint_age_ms", true);
    // Timeout + at most one env step until the step that notices, + 100 ms for TCG scheduling
    // (measured up to 316 ms with two VMs on two busy cores).
    check(age >= 250 && age <= 250 + static_cast<long>(sc->step_ms) + 100, "vehicle's own stop: setpoint age at the stop",
          fmt("%ld ms (bound 250 + %u ms + 100 ms TCG slack)", age, sc->step_ms));
    check(vehicle_still, "vehicle stayed still until the new planner streamed");
    check(stat_of(vlog, "stats", "planner_restarts") == 1, "vehicle saw the planner restart (heartbeat uptime)");
    check(stat_of(vlog, "stats", "resumes") >= 2, "vehicle followed the new planner's setpoints");
  }
  if (!sc->silence && !sc->restart && sc->drop_every == 0 && sc->corrupt_every == 0) {
    check(d_lost == 0 && v_lost == 0, "no frame lost on a clean bus", fmt("%ld / %ld", d_lost, v_lost));
  }
  printf("hil: scenario %s: %d failure(s), mission %llu ms\n", sc->name, g_failures,
         static_cast<unsigned long long>(mission_ms));
  return g_failures == 0 ? 0 : 1;
}
