// The codec and the validating decoder: round trips, integrity, and one test per rejection kind.
#include <gtest/gtest.h>
#include <string.h>

#include "xd/hal/can_protocol.h"
#include "xd/rtcore/hash.h"

namespace xd::hal::can {
namespace {

constexpr uint64_t kNowUs = 10'000'000;

Message state_msg(float x, float y, float vx, float vy) {
  Message m;
  m.kind = MessageKind::kVehicleState;
  m.state = VehicleState{x, y, vx, vy};
  return m;
}

CanFrame encoded(const Message& m, uint8_t counter, uint64_t stamp_us = kNowUs) {
  CanFrame f;
  EXPECT_EQ(encode(m, counter, &f), Status::kOk);
  f.timestamp_us = stamp_us;
  return f;
}

// Rewrites the integrity bytes after a test edited the payload on purpose.
void reseal(CanFrame* f) {
  if (f->is_fd()) {
    const uint16_t crc = frame_crc16(f->id, f->data, 62);
    f->data[62] = static_cast<uint8_t>(crc);
    f->data[63] = static_cast<uint8_t>(crc >> 8);
  } else {
    f->data[7] = frame_crc8(f->id, f->data, 7);
  }
}

TEST(CanCrc, MatchesTheCatalogueCheckValues) {
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8_sae_j1850(check, 9) ^ 0xFF, 0x4B);  // CRC-8/SAE-J1850 check value
  EXPECT_EQ(crc16_ccitt_false(check, 9), 0x29B1);    // CRC-16/CCITT-FALSE check value
}

TEST(CanCodec, VehicleStateRoundTripsWithinHalfAStep) {
  Decoder decoder;
  const float xs[] = {0.0f, -1.3f, 53.24f, 59.999f, -60.0f};
  for (uint8_t i = 0; i < 5; ++i) {
    const Message in = state_msg(xs[i], 37.29f - i, 2.5f - i, -2.5f + i);
    Message out;
    ASSERT_EQ(decoder.decode(encoded(in, i), kNowUs, &out), DecodeResult::kAccepted);
    ASSERT_EQ(out.kind, MessageKind::kVehicleState);
    EXPECT_NEAR(out.state.x_m, in.state.x_m, kPositionScale_m / 2 + 1e-5f);
    EXPECT_NEAR(out.state.y_m, in.state.y_m, kPositionScale_m / 2 + 1e-5f);
    EXPECT_NEAR(out.state.vx_mps, in.state.vx_mps, kVelocityScale_mps / 2 + 1e-5f);
    EXPECT_NEAR(out.state.vy_mps, in.state.vy_mps, kVelocityScale_mps / 2 + 1e-5f);
    EXPECT_EQ(out.counter, i);
  }
  EXPECT_EQ(decoder.stats().accepted, 5u);
  EXPECT_EQ(decoder.stats().rejected(), 0u);
}

TEST(CanCodec, EveryMessageKindRoundTrips) {
  Decoder decoder;
  Message mission;
  mission.kind = MessageKind::kMissionCommand;
  mission.mission = MissionCommand{MissionCommandCode::kSetGoal, 7, 52.0f, 36.0f};
  Message out;
  ASSERT_EQ(decoder.decode(encoded(mission, 0), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(out.mission.command, MissionCommandCode::kSetGoal);
  EXPECT_EQ(out.mission.mission_id, 7);
  EXPECT_NEAR(out.mission.goal_x_m, 52.0f, 1e-3f);

  Message sp;
  sp.kind = MessageKind::kSetpoint;
  sp.setpoint = Setpoint{1.5f, -2.25f, 0.4f, -0.6f};
  ASSERT_EQ(decoder.decode(encoded(sp, 0), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_NEAR(out.setpoint.y_m, -2.25f, 1e-3f);
  EXPECT_NEAR(out.setpoint.vy_mps, -0.6f, 1e-2f);

  Message chunk;
  chunk.kind = MessageKind::kTrajectoryChunk;
  chunk.chunk = TrajectoryChunk();
  chunk.chunk.plan_id = 3;
  chunk.chunk.start_index = 700;
  chunk.chunk.point_count = kTrajectoryPointsPerChunk;
  chunk.chunk.point_dt_ms = 100;
  for (int i = 0; i < kTrajectoryPointsPerChunk; ++i) {
    chunk.chunk.x_m[i] = 0.5f * i;
    chunk.chunk.y_m[i] = -0.25f * i;
  }
  const CanFrame fd = encoded(chunk, 9);
  EXPECT_TRUE(fd.is_fd());
  EXPECT_EQ(fd.len, 64);
  ASSERT_EQ(decoder.decode(fd, kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(out.chunk.start_index, 700);
  EXPECT_EQ(out.chunk.point_count, kTrajectoryPointsPerChunk);
  for (int i = 0; i < kTrajectoryPointsPerChunk; ++i) {
    EXPECT_NEAR(out.chunk.x_m[i], 0.5f * i, 1e-3f);
    EXPECT_NEAR(out.chunk.y_m[i], -0.25f * i, 1e-3f);
  }

  Message status;
  status.kind = MessageKind::kPlanStatus;
  status.status = PlanStatus{PlanState::kSafeStop, 7, PlanReason::kLinkLost, 42, 123.45f};
  ASSERT_EQ(decoder.decode(encoded(status, 0), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(out.status.state, PlanState::kSafeStop);
  EXPECT_EQ(out.status.reason, PlanReason::kLinkLost);
  EXPECT_EQ(out.status.progress_pct, 42);
  EXPECT_NEAR(out.status.distance_to_goal_m, 123.45f, 0.006f);

  Message hb;
  hb.kind = MessageKind::kHeartbeat;
  hb.heartbeat = Heartbeat{kNodeVehicle, NodeState::kOperational, 0x5A, 4000000000u};
  const CanFrame hb_frame = encoded(hb, 0);
  EXPECT_EQ(hb_frame.id, kIdHeartbeatBase + kNodeVehicle);
  ASSERT_EQ(decoder.decode(hb_frame, kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(out.heartbeat.node_id, kNodeVehicle);
  EXPECT_EQ(out.heartbeat.uptime_ms, 4000000000u);
  EXPECT_EQ(out.heartbeat.health_flags, 0x5A);
}

TEST(CanCodec, EncodeRefusesValuesOutsideTheProtocol) {
  CanFrame f;
  f.id = 0x123;
  EXPECT_EQ(encode(state_msg(60.01f, 0, 0, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(state_msg(0, 0, 2.6f, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(state_msg(__builtin_nanf(""), 0, 0, 0), 0, &f), Status::kInvalidArgument);
  EXPECT_EQ(f.id, 0x123u) << "out is untouched on error";

  Message chunk;
  chunk.kind = MessageKind::kTrajectoryChunk;
  chunk.chunk = TrajectoryChunk();
  chunk.chunk.point_count = 0;
  EXPECT_EQ(encode(chunk, 0, &f), Status::kInvalidArgument);
  chunk.chunk.point_count = kTrajectoryPointsPerChunk + 1;
  EXPECT_EQ(encode(chunk, 0, &f), Status::kInvalidArgument);

  Message hb;
  hb.kind = MessageKind::kHeartbeat;
  hb.heartbeat.node_id = 0;
  EXPECT_EQ(encode(hb, 0, &f), Status::kInvalidArgument);
  hb.heartbeat.node_id = kMaxNodeId + 1;
  EXPECT_EQ(encode(hb, 0, &f), Status::kInvalidArgument);

  Message mission;
  mission.kind = MessageKind::kMissionCommand;
  mission.mission.command = static_cast<MissionCommandCode>(9);
  EXPECT_EQ(encode(mission, 0, &f), Status::kInvalidArgument);
}

TEST(CanDecoder, RejectsUnknownIdsAndWrongFormats) {
  Decoder decoder;
  Message out;
  CanFrame f = encoded(state_msg(1, 2, 0, 0), 0);
  CanFrame unknown = f;
  unknown.id = kIdVehicleState + kMaxVehicles;  // just past the last vehicle's state id
  EXPECT_EQ(decoder.decode(unknown, kNowUs, &out), DecodeResult::kUnknownId);
  CanFrame extended = f;
  extended.flags = kCanFlagExtended;
  EXPECT_EQ(decoder.decode(extended, kNowUs, &out), DecodeResult::kUnknownId);
  CanFrame heartbeat_16 = f;
  heartbeat_16.id = kIdHeartbeatBase + kMaxNodeId + 1;
  EXPECT_EQ(decoder.decode(heartbeat_16, kNowUs, &out), DecodeResult::kUnknownId);

  CanFrame short_frame = f;
  short_frame.len = 7;
  EXPECT_EQ(decoder.decode(short_frame, kNowUs, &out), DecodeResult::kBadLength);
  CanFrame as_fd = f;
  as_fd.flags = kCanFlagFd;
  EXPECT_EQ(decoder.decode(as_fd, kNowUs, &out), DecodeResult::kBadLength);

  EXPECT_EQ(decoder.stats().unknown_id, 3u);
  EXPECT_EQ(decoder.stats().bad_length, 2u);
  EXPECT_EQ(decoder.stats().accepted, 0u);
}

TEST(CanDecoder, EverySingleBitErrorIsCaughtByTheCrc) {
  Message chunk;
  chunk.kind = MessageKind::kTrajectoryChunk;
  chunk.chunk = TrajectoryChunk();
  chunk.chunk.point_count = 5;
  const CanFrame frames[] = {encoded(state_msg(3.0f, 4.0f, 1.0f, -1.0f), 0), encoded(chunk, 0)};
  for (const CanFrame& good : frames) {
    Decoder decoder;
    Message out;
    for (int bit = 0; bit < good.len * 8; ++bit) {
      CanFrame bad = good;
      bad.data[bit / 8] = static_cast<uint8_t>(bad.data[bit / 8] ^ (1u << (bit % 8)));
      EXPECT_EQ(decoder.decode(bad, kNowUs, &out), DecodeResult::kBadCrc) << "bit " << bit;
    }
    // The identifier is covered too: a frame moved to another id fails the check.
    CanFrame moved = good;
    moved.id = good.is_fd() ? good.id : kIdSetpoint;
    if (!good.is_fd()) {
      EXPECT_EQ(decoder.decode(moved, kNowUs, &out), DecodeResult::kBadCrc);
    }
    EXPECT_EQ(decoder.stats().accepted, 0u);
    EXPECT_EQ(decoder.decode(good, kNowUs, &out), DecodeResult::kAccepted);
  }
}

TEST(CanDecoder, CountsLostFramesAndRefusesRepeats) {
  Decoder decoder;
  Message out;
  const Message m = state_msg(1, 1, 0, 0);
  EXPECT_EQ(decoder.decode(encoded(m, 250), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(decoder.decode(encoded(m, 250), kNowUs, &out), DecodeResult::kRepeated);
  EXPECT_EQ(decoder.decode(encoded(m, 249), kNowUs, &out), DecodeResult::kRepeated);  // reordered
  EXPECT_EQ(decoder.decode(encoded(m, 251), kNowUs, &out), DecodeResult::kAccepted);
  // Wraps: 252..255 and 0..2 are missing.
  EXPECT_EQ(decoder.decode(encoded(m, 3), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(decoder.stats().lost, 7u);
  EXPECT_EQ(decoder.stats().repeated, 2u);
  // Streams are independent: a setpoint with the same counter is not a repeat.
  Message sp;
  sp.kind = MessageKind::kSetpoint;
  EXPECT_EQ(decoder.decode(encoded(sp, 3), kNowUs, &out), DecodeResult::kAccepted);
}

TEST(CanDecoder, ARestartedSenderIsResynchronisedAfterAFewFrames) {
  DecoderConfig config;
  config.resync_after_rejects = 3;
  Decoder decoder(config);
  Message out;
  const Message m = state_msg(1, 1, 0, 0);
  EXPECT_EQ(decoder.decode(encoded(m, 5), kNowUs, &out), DecodeResult::kAccepted);
  // The sender restarts at 0: 0 and 1 look like old frames, the third in a row resyncs.
  EXPECT_EQ(decoder.decode(encoded(m, 0), kNowUs, &out), DecodeResult::kRepeated);
  EXPECT_EQ(decoder.decode(encoded(m, 1), kNowUs, &out), DecodeResult::kRepeated);
  EXPECT_EQ(decoder.decode(encoded(m, 2), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(decoder.decode(encoded(m, 3), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(decoder.stats().resyncs, 1u);
  EXPECT_EQ(decoder.stats().lost, 0u);
  // A jump beyond max_gap is a resync, not 100 lost frames.
  EXPECT_EQ(decoder.decode(encoded(m, 103), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(decoder.stats().resyncs, 2u);
  EXPECT_EQ(decoder.stats().lost, 0u);
}

TEST(CanDecoder, RejectsStaleAndFutureFrames) {
  DecoderConfig config;
  config.max_age_us = 100000;
  config.max_future_us = 5000;
  Decoder decoder(config);
  Message out;
  const Message m = state_msg(1, 1, 0, 0);
  EXPECT_EQ(decoder.decode(encoded(m, 0, kNowUs - 100000), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(decoder.decode(encoded(m, 1, kNowUs - 100001), kNowUs, &out), DecodeResult::kStale);
  EXPECT_EQ(decoder.decode(encoded(m, 2, kNowUs + 5001), kNowUs, &out), DecodeResult::kStale);
  EXPECT_EQ(decoder.decode(encoded(m, 3, 0), kNowUs, &out), DecodeResult::kAccepted);
  EXPECT_EQ(out.timestamp_us, kNowUs) << "an unstamped frame counts as received now";
  EXPECT_EQ(decoder.stats().stale, 2u);
  EXPECT_EQ(decoder.stats().lost, 0u) << "stale frames advanced the counter";
}

TEST(CanDecoder, RejectsOutOfRangeFieldsBehindAValidCrc) {
  Decoder decoder;
  Message out;
  CanFrame f = encoded(state_msg(0, 0, 0, 0), 0);
  f.data[0] = 0x31;  // x raw = 30001 (0x7531) > 30000
  f.data[1] = 0x75;
  reseal(&f);
  EXPECT_EQ(decoder.decode(f, kNowUs, &out), DecodeResult::kOutOfRange);

  Message status;
  status.kind = MessageKind::kPlanStatus;
  CanFrame s = encoded(status, 0);
  s.data[0] = 6;  // no such PlanState
  reseal(&s);
  EXPECT_EQ(decoder.decode(s, kNowUs, &out), DecodeResult::kOutOfRange);

  Message chunk;
  chunk.kind = MessageKind::kTrajectoryChunk;
  chunk.chunk = TrajectoryChunk();
  chunk.chunk.point_count = 1;
  CanFrame c = encoded(chunk, 0);
  c.data[3] = 15;  // point_count > 14
  reseal(&c);
  EXPECT_EQ(decoder.decode(c, kNowUs, &out), DecodeResult::kOutOfRange);
  EXPECT_EQ(decoder.stats().out_of_range, 3u);
  EXPECT_EQ(decoder.stats().rejected(), 3u);
}

TEST(CanCodec, TheAbortFrameOfTheDocsIsExact) {
  // docs/can-protocol.md shows `cansend can0 010#030700000000004A`; the CRC byte was computed
  // independently (a Python CRC-8/SAE-J1850) from the documented rule.
  CanFrame f;
  ASSERT_EQ(encode(Message(MissionCommand{MissionCommandCode::kAbort, 7, 0.0f, 0.0f}), 0, &f), Status::kOk);
  const uint8_t expected[8] = {0x03, 0x07, 0, 0, 0, 0, 0x00, 0x4A};
  EXPECT_EQ(f.id, kIdMissionCommand);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(memcmp(f.data, expected, 8), 0);
}

TEST(CanEncoder, KeepsOneRollingCounterPerStream) {
  Encoder encoder;
  CanFrame f;
  const Message m = state_msg(0, 0, 0, 0);
  Message hb1, hb2;
  hb1.kind = hb2.kind = MessageKind::kHeartbeat;
  hb1.heartbeat.node_id = 1;
  hb2.heartbeat.node_id = 2;
  for (int i = 0; i < 300; ++i) {
    ASSERT_EQ(encoder.encode(m, &f), Status::kOk);
    EXPECT_EQ(f.data[6], static_cast<uint8_t>(i));
  }
  ASSERT_EQ(encoder.encode(hb1, &f), Status::kOk);
  EXPECT_EQ(f.data[6], 0);
  ASSERT_EQ(encoder.encode(hb1, &f), Status::kOk);
  EXPECT_EQ(f.data[6], 1);
  ASSERT_EQ(encoder.encode(hb2, &f), Status::kOk);
  EXPECT_EQ(f.data[6], 0);
}

// ---- fleets: one planner, vehicles addressed by id offset -------------------------------------
TEST(CanFleet, EveryPerVehicleMessageIsAddressedByItsIdOffset) {
  for (const MessageSpec& spec : message_specs()) {
    if (!spec.per_vehicle) continue;
    SCOPED_TRACE(spec.name);
    for (uint8_t v = 0; v < kMaxVehicles; ++v) {
      Message m;
      m.kind = static_cast<MessageKind>(&spec - message_specs().data());
      m.vehicle = v;
      if (m.kind == MessageKind::kMissionCommand) m.mission.command = MissionCommandCode::kStart;
      if (m.kind == MessageKind::kTrajectoryChunk) {
        m.chunk.point_count = 1;
        m.chunk.point_dt_ms = 100;
      }
      const CanFrame f = encoded(m, 3);
      EXPECT_EQ(f.id, spec.id + v);
      Decoder decoder;
      Message out;
      ASSERT_EQ(decoder.decode(f, kNowUs, &out), DecodeResult::kAccepted);
      EXPECT_EQ(out.kind, m.kind);
      EXPECT_EQ(out.vehicle, v);
    }
    Message bad;
    bad.kind = static_cast<MessageKind>(&spec - message_specs().data());
    bad.vehicle = kMaxVehicles;
    CanFrame f;
    EXPECT_EQ(encode(bad, 0, &f), Status::kInvalidArgument);
  }
  Message hb(Heartbeat{kNodePlanner, NodeState::kOperational, 0, 0});
  hb.vehicle = 1;  // heartbeats are addressed by node id, never by vehicle offset
  CanFrame f;
  EXPECT_EQ(encode(hb, 0, &f), Status::kInvalidArgument);
}

TEST(CanFleet, VehicleZeroKeepsTheSingleVehicleWireAndAMisaddressedFrameFailsItsCrc) {
  // Vehicle 0's frames are the single-vehicle frames: the same ids and bytes as before fleets
  // existed (the abort frame of the docs is checked byte for byte in TheAbortFrameOfTheDocsIsExact).
  const CanFrame f = encoded(state_msg(1.5f, -2.0f, 0.2f, 0), 9);
  EXPECT_EQ(f.id, kIdVehicleState);
  // The CRC covers the id: a frame that lands on another vehicle's id is refused.
  for (uint8_t v = 1; v < kMaxVehicles; ++v) {
    CanFrame moved = f;
    moved.id = kIdVehicleState + v;
    Decoder decoder;
    Message out;
    EXPECT_EQ(decoder.decode(moved, kNowUs, &out), DecodeResult::kBadCrc) << int{v};
  }
}

TEST(CanFleet, EachVehicleHasItsOwnCounterStreamAndNodeId) {
  Encoder encoder;
  Decoder decoder;
  for (int i = 0; i < 5; ++i) {
    for (uint8_t v = 0; v < kMaxVehicles; ++v) {
      Message m = state_msg(0.1f * v, 0, 0, 0);
      m.vehicle = v;
      CanFrame f;
      ASSERT_EQ(encoder.encode(m, &f), Status::kOk);
      EXPECT_EQ(f.data[6], static_cast<uint8_t>(i)) << "vehicle " << int{v};
      f.timestamp_us = kNowUs;
      Message out;
      EXPECT_EQ(decoder.decode(f, kNowUs, &out), DecodeResult::kAccepted);
      EXPECT_EQ(out.vehicle, v);
    }
  }
  EXPECT_EQ(decoder.stats().repeated, 0u);
  EXPECT_EQ(decoder.stats().lost, 0u);
  // Heartbeat node ids: vehicle 0 keeps node 2; all distinct, valid, never the planner's or
  // the operator's; none past the last vehicle.
  bool used[kMaxNodeId + 1] = {};
  used[kNodePlanner] = used[kNodeOperator] = true;
  EXPECT_EQ(vehicle_node_id(0), kNodeVehicle);
  for (uint8_t v = 0; v < kMaxVehicles; ++v) {
    const uint8_t node = vehicle_node_id(v);
    ASSERT_GE(node, 1);
    ASSERT_LE(node, kMaxNodeId);
    EXPECT_FALSE(used[node]) << "node " << int{node} << " of vehicle " << int{v};
    used[node] = true;
  }
  EXPECT_EQ(vehicle_node_id(kMaxVehicles), 0);
}

TEST(CanEncoder, OutputIsDeterministic) {
  // Two encoders fed the same sequence produce the same bytes (hash of all frames).
  uint64_t hashes[2];
  for (uint64_t& h : hashes) {
    Encoder encoder;
    h = kFnv1a64Offset;
    for (int i = 0; i < 200; ++i) {
      CanFrame f;
      ASSERT_EQ(encoder.encode(state_msg(0.1f * i - 10, 0.05f * i, 0.01f * i - 1, 0), &f), Status::kOk);
      h = fnv1a64(f.data, f.len, h);
    }
  }
  EXPECT_EQ(hashes[0], hashes[1]);
}

}  // namespace
}  // namespace xd::hal::can
