// MavlinkLink (hal/mavlink_link.h) over real UDP sockets on the loopback interface: the far ends
// are a plain Encoder/Parser playing the vehicle and a ground station, so these tests pin the
// wire contract from the other side: frames (ENU <-> NED), setpoints and their type mask,
// commands and their acks, health, signing, status and heartbeat, and no heap in the link.
#include <gtest/gtest.h>
#include <string.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "alloc_counter.h"
#include "xd/hal/mavlink_link.h"
#include "xd/hal/udp_transport.h"

namespace xd::hal {
namespace {

namespace mv = mavlink;

// A far end: a UDP client with its own encoder and parser.
struct Peer {
  UdpTransport udp;
  mv::Encoder enc;
  mv::Parser parser;
  void open(uint16_t port, uint8_t sysid, uint8_t compid, const mv::SigningKey* key = nullptr,
            const uint8_t* verify = nullptr) {
    ASSERT_EQ(udp.open_client(("127.0.0.1:" + std::to_string(port)).c_str()), Status::kOk);
    enc.configure(sysid, compid, key);
    mv::ParserConfig pc;
    pc.secret = verify;
    pc.require_signed = verify != nullptr;
    parser.configure(pc);
  }
  void send(const mv::Message& m, uint64_t ts = 1, int copies = 1) {
    uint8_t buf[mv::kMaxFrameBytes];
    const size_t n = enc.encode(m, ts, buf, sizeof(buf));
    ASSERT_GT(n, 0u);
    for (int i = 0; i < copies; ++i) ASSERT_EQ(udp.send(buf, n, 0), 1);
  }
  // Every frame that arrives within timeout_us.
  std::vector<mv::Frame> receive(uint64_t timeout_us = 20000) {
    std::vector<mv::Frame> out;
    uint8_t buf[2048];
    size_t n = 0;
    while (udp.receive(buf, sizeof(buf), &n, 0, timeout_us) == 1) {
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
        if (r == mv::ParseResult::kFrame) out.push_back(f);
        if (r == mv::ParseResult::kNeedMore) break;
      }
      timeout_us = 2000;
    }
    return out;
  }
};

mv::Message local_position(float n, float e, float d, float vn, float ve, float vd, uint32_t t_ms = 100) {
  mv::Message m;
  m.id = mv::kIdLocalPositionNed;
  m.local_position = mv::LocalPositionNed{t_ms, n, e, d, vn, ve, vd};
  return m;
}

mv::Message heartbeat() {
  mv::Message m;
  m.id = mv::kIdHeartbeat;
  m.heartbeat.type = mv::kMavTypeQuadrotor;
  m.heartbeat.system_status = mv::kMavStateActive;
  return m;
}

mv::Message command(uint16_t cmd, float p1 = 0, float p2 = 0, uint8_t target_sys = 1,
                    uint8_t target_comp = mv::kCompIdOnboardComputer) {
  mv::Message m;
  m.id = mv::kIdCommandLong;
  m.command_long.command = cmd;
  m.command_long.target_system = target_sys;
  m.command_long.target_component = target_comp;
  m.command_long.param[0] = p1;
  m.command_long.param[1] = p2;
  return m;
}

class MavlinkLinkTest : public testing::Test {
 protected:
  void SetUp() override { start(MavlinkLinkConfig()); }
  void start(const MavlinkLinkConfig& config) {
    config_ = config;
    config_.mission_id = 5;
    ASSERT_EQ(udp_.open_server("127.0.0.1:0"), Status::kOk);
    ASSERT_EQ(link_.configure(&udp_, config_, &arena_), Status::kOk);
    port_ = udp_.local_port();
    ASSERT_NE(port_, 0);
  }
  // read() until the link has taken in what the peers sent (loopback delivery is immediate,
  // the retries only guard a busy host).
  void read_at(uint64_t now_us) {
    for (int i = 0; i < 20; ++i) {
      const uint32_t before = link_.stats().rx_datagrams;
      ASSERT_EQ(link_.read(now_us), Status::kOk);
      if (link_.stats().rx_datagrams > before) return;
      usleep(1000);
    }
  }

  alignas(16) uint8_t memory_[1024];
  Arena arena_{memory_, sizeof(memory_)};
  UdpTransport udp_;
  MavlinkLink link_;
  MavlinkLinkConfig config_;
  uint16_t port_ = 0;
};

TEST_F(MavlinkLinkTest, StateArrivesInTheWorldFrameAndSetpointsLeaveInNed) {
  Peer vehicle;
  vehicle.open(port_, 1, mv::kCompIdAutopilot);
  EXPECT_EQ(link_.health(1000), LinkHealth::kWaiting);
  // NED (north 2, east 1, down -3) is world (x east 1, y north 2, z up 3).
  vehicle.send(local_position(2.0f, 1.0f, -3.0f, 0.2f, 0.1f, -0.3f, 4321));
  read_at(1000);
  DroneStateSample s;
  ASSERT_TRUE(link_.latest_drone_state(&s));
  EXPECT_EQ(s.state.x_m, 1.0f);
  EXPECT_EQ(s.state.y_m, 2.0f);
  EXPECT_EQ(s.state.z_m, 3.0f);
  EXPECT_EQ(s.state.vx_mps, 0.1f);
  EXPECT_EQ(s.state.vy_mps, 0.2f);
  EXPECT_EQ(s.state.vz_mps, 0.3f);
  EXPECT_EQ(s.state.sample_us, 4321000u);
  EXPECT_EQ(s.stamp_us, 1000u);
  EXPECT_EQ(link_.health(1000), LinkHealth::kOk);
  EXPECT_EQ(link_.state_dim(), 6);
  VehicleStateSample planar;
  EXPECT_FALSE(link_.latest_state(&planar));
  EXPECT_EQ(link_.write_setpoint(can::Setpoint(), 1000), Status::kUnsupported);

  can::DroneSetpoint sp{4.0f, 5.0f, 6.0f, 0.5f, -0.5f, 1.0f};
  ASSERT_EQ(link_.write_drone_setpoint(sp, 21000), Status::kOk);
  const std::vector<mv::Frame> got = vehicle.receive();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].msg.id, mv::kIdSetPositionTargetLocalNed);
  EXPECT_EQ(got[0].system_id, 1);
  EXPECT_EQ(got[0].component_id, mv::kCompIdOnboardComputer);
  const mv::PositionTargetLocalNed& t = got[0].msg.position_target;
  EXPECT_EQ(t.x_m, 5.0f);   // north = world y
  EXPECT_EQ(t.y_m, 4.0f);   // east = world x
  EXPECT_EQ(t.z_m, -6.0f);  // down = -up
  EXPECT_EQ(t.vx_mps, -0.5f);
  EXPECT_EQ(t.vy_mps, 0.5f);
  EXPECT_EQ(t.vz_mps, -1.0f);
  EXPECT_EQ(t.type_mask, 0x0DC0);
  EXPECT_EQ(t.coordinate_frame, mv::kMavFrameLocalNed);
  EXPECT_EQ(t.target_system, 1);
  EXPECT_EQ(t.target_component, mv::kCompIdAutopilot);
  EXPECT_EQ(t.time_boot_ms, 20u);  // since the link's first real-time call (1000 us)
}

TEST_F(MavlinkLinkTest, HealthGoesStaleThenLost) {
  Peer vehicle;
  vehicle.open(port_, 1, mv::kCompIdAutopilot);
  vehicle.send(heartbeat());
  read_at(0);
  EXPECT_EQ(link_.health(0), LinkHealth::kStateStale);  // alive, but no state yet
  vehicle.send(local_position(0, 0, -1, 0, 0, 0));
  read_at(10000);
  EXPECT_EQ(link_.health(10000), LinkHealth::kOk);
  // UDP may duplicate a datagram: not a loss. A skipped sequence number is one.
  vehicle.send(local_position(0, 0, -1, 0, 0, 0), 1, 2);
  read_at(10000);
  EXPECT_EQ(link_.stats().lost, 0u);
  vehicle.enc.set_next_seq(static_cast<uint8_t>(vehicle.enc.next_seq() + 2));
  vehicle.send(local_position(0, 0, -1, 0, 0, 0));
  read_at(10000);
  EXPECT_EQ(link_.stats().lost, 2u);
  EXPECT_EQ(link_.health(10000 + config_.state_timeout_us + 1), LinkHealth::kStateStale);
  EXPECT_EQ(link_.health(10000 + config_.vehicle_timeout_us + 1), LinkHealth::kLost);
  // Another system's frames do not keep the link alive.
  Peer stranger;
  stranger.open(port_, 9, mv::kCompIdAutopilot);
  stranger.send(local_position(1, 1, -1, 0, 0, 0));
  read_at(500000);
  EXPECT_EQ(link_.health(500000), LinkHealth::kLost);
  EXPECT_EQ(link_.stats().foreign, 1u);
  // A non-finite state is refused and counted.
  vehicle.send(local_position(0, __builtin_nanf(""), -1, 0, 0, 0));
  read_at(600000);
  EXPECT_EQ(link_.stats().states_rejected, 1u);
  EXPECT_EQ(link_.write_drone_setpoint(can::DroneSetpoint{__builtin_inff(), 0, 0, 0, 0, 0}, 600000),
            Status::kOutOfRange);
}

TEST_F(MavlinkLinkTest, CommandsAreQueuedAndAcknowledged) {
  Peer gcs;
  gcs.open(port_, 255, mv::kCompIdMissionPlanner);
  struct Case {
    mv::Message msg;
    uint8_t result;
  };
  const Case cases[] = {
      {command(mv::kCmdMissionStart), mv::kResultAccepted},              // start the preloaded mission 5
      {command(mv::kCmdMissionStart, 2, 4), mv::kResultDenied},          // a part of it: not ours
      {command(mv::kCmdUser1, 2, 5), mv::kResultAccepted},               // start mission 5
      {command(mv::kCmdUser1, 2, 6), mv::kResultDenied},                 // another mission
      {command(mv::kCmdUser1, 2.5f, 5), mv::kResultDenied},              // not an action code
      {command(mv::kCmdUser1, 3, 5), mv::kResultAccepted},               // abort
      {command(400), mv::kResultUnsupported},                            // MAV_CMD_COMPONENT_ARM_DISARM
      {command(mv::kCmdMissionStart, 0, 0, 0, 0), mv::kResultAccepted},  // broadcast target
  };
  for (const Case& c : cases) {
    gcs.send(c.msg);
    read_at(1000);
    const std::vector<mv::Frame> got = gcs.receive();
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].msg.id, mv::kIdCommandAck);
    EXPECT_EQ(got[0].msg.command_ack.command, c.msg.command_long.command);
    EXPECT_EQ(got[0].msg.command_ack.result, c.result) << "command " << c.msg.command_long.command;
    EXPECT_EQ(got[0].msg.command_ack.target_system, 255);
    EXPECT_EQ(got[0].msg.command_ack.target_component, mv::kCompIdMissionPlanner);
  }
  // The abort cleared the two starts before it; the broadcast start came after it.
  can::MissionCommand cmd;
  ASSERT_EQ(link_.pop_command(&cmd), Status::kOk);
  EXPECT_EQ(cmd.command, can::MissionCommandCode::kAbort);
  EXPECT_EQ(cmd.mission_id, 5);
  ASSERT_EQ(link_.pop_command(&cmd), Status::kOk);
  EXPECT_EQ(cmd.command, can::MissionCommandCode::kStart);
  EXPECT_EQ(cmd.mission_id, 5);
  EXPECT_EQ(link_.pop_command(&cmd), Status::kEmpty);
  EXPECT_EQ(link_.stats().commands_received, 8u);
  EXPECT_EQ(link_.stats().commands_accepted, 4u);
  EXPECT_EQ(link_.stats().commands_refused, 4u);
  EXPECT_EQ(link_.stats().commands_dropped, 2u);
  // A command for another component is not ours: no ack.
  gcs.send(command(mv::kCmdMissionStart, 0, 0, 1, mv::kCompIdAutopilot));
  read_at(2000);
  EXPECT_TRUE(gcs.receive(5000).empty());
}

TEST_F(MavlinkLinkTest, StatusChangesGoOutAsStatusTextAndTheHeartbeatCarriesThePlanState) {
  Peer gcs;
  gcs.open(port_, 255, mv::kCompIdMissionPlanner);
  gcs.send(heartbeat());  // so that the link knows where the ground station is
  read_at(0);
  can::PlanStatus status;
  status.state = can::PlanState::kExecuting;
  status.mission_id = 5;
  status.progress_pct = 25;
  ASSERT_EQ(link_.write_heartbeat(can::NodeState::kOperational, 0), Status::kOk);
  ASSERT_EQ(link_.write_status(status, 1000), Status::kOk);
  status.progress_pct = 50;
  ASSERT_EQ(link_.write_status(status, 2000), Status::kOk);  // no change of state: nothing sent
  ASSERT_EQ(link_.write_heartbeat(can::NodeState::kOperational, 3000), Status::kOk);  // not due
  std::vector<mv::Frame> got = gcs.receive();
  ASSERT_EQ(got.size(), 3u);  // heartbeat, statustext, the early heartbeat
  EXPECT_EQ(got[0].msg.heartbeat.type, mv::kMavTypeOnboardController);
  EXPECT_EQ(got[0].msg.heartbeat.system_status, mv::kMavStateActive);
  EXPECT_EQ(got[1].msg.id, mv::kIdStatusText);
  EXPECT_STREQ(got[1].msg.status_text.text, "xdiffuser: executing/none mission 5 25%");
  EXPECT_EQ(got[2].msg.heartbeat.custom_mode, 2u | (25u << 16) | (5u << 24));
  ASSERT_EQ(link_.write_heartbeat(can::NodeState::kSafeStop, 1001000), Status::kOk);  // due
  got = gcs.receive();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].msg.heartbeat.custom_mode, 2u | (50u << 16) | (5u << 24));
  EXPECT_EQ(got[0].msg.heartbeat.system_status, mv::kMavStateCritical);
}

TEST(MavlinkLinkSigning, OnlyFramesSignedWithTheSecretAreTakenAndOursAreSigned) {
  uint8_t secret[mv::kSecretKeyBytes];
  for (size_t i = 0; i < sizeof(secret); ++i) secret[i] = static_cast<uint8_t>(0xA0 + i);
  MavlinkLinkConfig config;
  config.signing_secret = secret;
  config.signing_link_id = 2;
  alignas(16) uint8_t memory[1024];
  Arena arena(memory, sizeof(memory));
  UdpTransport udp;
  ASSERT_EQ(udp.open_server("127.0.0.1:0"), Status::kOk);
  MavlinkLink link;
  ASSERT_EQ(link.configure(&udp, config, &arena), Status::kOk);
  mv::SigningKey key;
  memcpy(key.secret, secret, sizeof(secret));
  key.link_id = 1;
  Peer plain, signed_vehicle;
  plain.open(udp.local_port(), 1, mv::kCompIdAutopilot);
  signed_vehicle.open(udp.local_port(), 1, mv::kCompIdAutopilot, &key, secret);
  plain.send(local_position(1, 1, -1, 0, 0, 0));
  usleep(2000);
  ASSERT_EQ(link.read(0), Status::kOk);
  DroneStateSample s;
  EXPECT_FALSE(link.latest_drone_state(&s));
  EXPECT_EQ(link.stats().parser.unsigned_frames, 1u);
  signed_vehicle.send(local_position(1, 1, -1, 0, 0, 0), 100);
  usleep(2000);
  ASSERT_EQ(link.read(1000), Status::kOk);
  EXPECT_TRUE(link.latest_drone_state(&s));
  ASSERT_EQ(link.write_drone_setpoint(can::DroneSetpoint{1, 1, 1, 0, 0, 0}, 2000), Status::kOk);
  const std::vector<mv::Frame> got = signed_vehicle.receive();  // its parser requires the signature
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].is_signed);
  EXPECT_EQ(got[0].link_id, 2);
}

TEST_F(MavlinkLinkTest, ReadAndWriteAllocateNothing) {
  Peer vehicle;
  vehicle.open(port_, 1, mv::kCompIdAutopilot);
  Peer gcs;
  gcs.open(port_, 255, mv::kCompIdMissionPlanner);
  vehicle.send(heartbeat());
  read_at(0);
  test::AllocCounter counter;
  for (uint32_t i = 0; i < 50; ++i) {
    vehicle.send(local_position(static_cast<float>(i), 0, -1, 0, 0, 0, i));
    if (i % 10 == 0) gcs.send(command(mv::kCmdMissionStart));
    usleep(200);
    const uint64_t now = 20000u * (i + 1);
    ASSERT_EQ(link_.read(now), Status::kOk);
    can::MissionCommand cmd;
    while (link_.pop_command(&cmd) == Status::kOk) {
    }
    (void)link_.write_drone_setpoint(can::DroneSetpoint{1, 2, 3, 0, 0, 0}, now);
    can::PlanStatus st;
    st.state = i < 25 ? can::PlanState::kPlanning : can::PlanState::kExecuting;
    (void)link_.write_status(st, now);
    (void)link_.write_heartbeat(can::NodeState::kOperational, now);
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_GE(link_.stats().states, 40u);
  EXPECT_EQ(link_.stats().lost, 0u);
}

TEST(UdpEndpoint, ParsesHostAndPort) {
  uint32_t host = 0;
  uint16_t port = 0;
  EXPECT_TRUE(parse_udp_endpoint("127.0.0.1:14540", &host, &port));
  EXPECT_EQ(host, 0x7F000001u);
  EXPECT_EQ(port, 14540);
  EXPECT_FALSE(parse_udp_endpoint("localhost:14540", &host, &port));
  EXPECT_FALSE(parse_udp_endpoint("127.0.0.1", &host, &port));
  EXPECT_FALSE(parse_udp_endpoint("127.0.0.1:70000", &host, &port));
  EXPECT_FALSE(parse_udp_endpoint("127.0.0.1:12x", &host, &port));
  UdpTransport udp;
  EXPECT_EQ(udp.open_client("127.0.0.1:0"), Status::kInvalidArgument);
}

}  // namespace
}  // namespace xd::hal
