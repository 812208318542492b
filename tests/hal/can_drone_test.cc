// The 3-D drone pair (DroneState 0x110 + v, DroneSetpoint 0x188 + v, CAN FD 20 and 16 bytes):
// layout, round trips, ranges, corrupt frames and fleet addressing. The DBC side is checked by
// dbc_test.cc through the same table.
#include <gtest/gtest.h>
#include <string.h>

#include "xd/hal/can_protocol.h"

namespace xd::hal::can {
namespace {

constexpr uint64_t kNowUs = 10'000'000;

CanFrame encoded(const Message& m, uint8_t counter) {
  CanFrame f;
  EXPECT_EQ(encode(m, counter, &f), Status::kOk);
  f.timestamp_us = kNowUs;
  return f;
}

// Rewrites the CRC-16 of an FD frame of any length after a test edited its payload on purpose.
void reseal_fd(CanFrame* f) {
  const uint16_t crc = frame_crc16(f->id, f->data, f->len - 2u);
  f->data[f->len - 2] = static_cast<uint8_t>(crc);
  f->data[f->len - 1] = static_cast<uint8_t>(crc >> 8);
}

Message drone_state(float x, float y, float z, float vx, float vy, float vz, uint32_t sample_us = 0,
                    uint8_t flags = 0) {
  return Message(DroneState{x, y, z, vx, vy, vz, sample_us, flags});
}

Message drone_setpoint(float x, float y, float z, float vx, float vy, float vz) {
  return Message(DroneSetpoint{x, y, z, vx, vy, vz});
}

int16_t le16(const uint8_t* p) { return static_cast<int16_t>(p[0] | p[1] << 8); }

TEST(CanDrone, TheStateLayoutIsTheDocumentedOne) {
  const CanFrame f =
      encoded(drone_state(1.234f, -0.5f, 9.999f, 4.5f, -5.0f, 0.001f, 0xA1B2C3D4u, kDroneFlagContact), 0x42);
  EXPECT_EQ(f.id, kIdDroneState);
  EXPECT_EQ(f.len, kDroneStateBytes);
  EXPECT_TRUE(f.is_fd());
  EXPECT_NE(f.flags & kCanFlagBrs, 0);
  EXPECT_EQ(le16(f.data + 0), 1234);
  EXPECT_EQ(le16(f.data + 2), -500);
  EXPECT_EQ(le16(f.data + 4), 9999);
  EXPECT_EQ(le16(f.data + 6), 4500);
  EXPECT_EQ(le16(f.data + 8), -5000);
  EXPECT_EQ(le16(f.data + 10), 1);
  const uint8_t sample[4] = {0xD4, 0xC3, 0xB2, 0xA1};
  EXPECT_EQ(memcmp(f.data + 12, sample, 4), 0);
  EXPECT_EQ(f.data[16], kDroneFlagContact);
  EXPECT_EQ(f.data[17], 0x42) << "counter";
  const uint16_t crc = frame_crc16(kIdDroneState, f.data, 18);
  EXPECT_EQ(f.data[18], static_cast<uint8_t>(crc));
  EXPECT_EQ(f.data[19], static_cast<uint8_t>(crc >> 8));
}

TEST(CanDrone, TheSetpointLayoutIsTheDocumentedOne) {
  const CanFrame f = encoded(drone_setpoint(5.0f, 5.0f, 2.0f, -1.0f, 0.0f, 0.25f), 7);
  EXPECT_EQ(f.id, kIdDroneSetpoint);
  EXPECT_EQ(f.len, kDroneSetpointBytes);
  EXPECT_TRUE(f.is_fd());
  EXPECT_EQ(le16(f.data + 0), 5000);
  EXPECT_EQ(le16(f.data + 4), 2000);
  EXPECT_EQ(le16(f.data + 6), -1000);
  EXPECT_EQ(le16(f.data + 10), 250);
  EXPECT_EQ(f.data[12], 0) << "reserved";
  EXPECT_EQ(f.data[13], 7) << "counter";
  const uint16_t crc = frame_crc16(kIdDroneSetpoint, f.data, 14);
  EXPECT_EQ(f.data[14] | f.data[15] << 8, crc);
}

TEST(CanDrone, StateAndSetpointRoundTripWithinHalfAStep) {
  Decoder decoder;
  const float ps[] = {0.0f, 10.0f, -20.0f, 20.0f, 3.1416f};
  const float vs[] = {0.0f, 5.0f, -8.0f, 8.0f, -4.9996f};
  for (uint8_t i = 0; i < 5; ++i) {
    const Message in = drone_state(ps[i], ps[4 - i], 0.5f * i, vs[i], vs[4 - i], -vs[i], 1000000u * i + 17u,
                                   static_cast<uint8_t>(i % 4));
    Message out;
    ASSERT_EQ(decoder.decode(encoded(in, i), kNowUs, &out), DecodeResult::kAccepted);
    ASSERT_EQ(out.kind, MessageKind::kDroneState);
    const DroneState& a = in.drone_state;
    const DroneState& b = out.drone_state;
    const float dp = kDronePositionScale_m / 2 + 1e-5f, dv = kDroneVelocityScale_mps / 2 + 1e-5f;
    EXPECT_NEAR(b.x_m, a.x_m, dp);
    EXPECT_NEAR(b.y_m, a.y_m, dp);
    EXPECT_NEAR(b.z_m, a.z_m, dp);
    EXPECT_NEAR(b.vx_mps, a.vx_mps, dv);
    EXPECT_NEAR(b.vy_mps, a.vy_mps, dv);
    EXPECT_NEAR(b.vz_mps, a.vz_mps, dv);
    EXPECT_EQ(b.sample_us, a.sample_us);
    EXPECT_EQ(b.flags, a.flags);
    EXPECT_EQ(out.counter, i);

    const Message sp_in = drone_setpoint(ps[i], 1.0f, ps[4 - i], vs[4 - i], vs[i], 0.0f);
    ASSERT_EQ(decoder.decode(encoded(sp_in, i), kNowUs, &out), DecodeResult::kAccepted);
    ASSERT_EQ(out.kind, MessageKind::kDroneSetpoint);
    EXPECT_NEAR(out.drone_setpoint.x_m, sp_in.drone_setpoint.x_m, dp);
    EXPECT_NEAR(out.drone_setpoint.z_m, sp_in.drone_setpoint.z_m, dp);
    EXPECT_NEAR(out.drone_setpoint.vx_mps, sp_in.drone_setpoint.vx_mps, dv);
    EXPECT_NEAR(out.drone_setpoint.vy_mps, sp_in.drone_setpoint.vy_mps, dv);
  }
  EXPECT_EQ(decoder.stats().accepted, 10u);
  EXPECT_EQ(decoder.stats().rejected(), 0u);
  EXPECT_EQ(decoder.stats().lost, 0u) << "state and setpoint are separate streams";
}

TEST(CanDrone, EncodeRefusesValuesOutsideTheDocumentedRanges) {
  CanFrame f;
  f.id = 0x123;
  EXPECT_EQ(encode(drone_state(20.001f, 0, 0, 0, 0, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(drone_state(0, 0, -20.001f, 0, 0, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(drone_state(0, 0, 0, 0, 8.001f, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(drone_state(0, 0, 0, 0, 0, __builtin_nanf("")), 0, &f), Status::kInvalidArgument);
  EXPECT_EQ(encode(drone_state(0, 0, 0, 0, 0, 0, 0, kDroneFlagsMask + 1), 0, &f), Status::kInvalidArgument);
  EXPECT_EQ(encode(drone_setpoint(0, 0, 0, -8.001f, 0, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(drone_setpoint(0, __builtin_inff(), 0, 0, 0, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(f.id, 0x123u) << "out is untouched on error";
  Message far = drone_state(1, 1, 1, 0, 0, 0);
  far.vehicle = kMaxVehicles;
  EXPECT_EQ(encode(far, 0, &f), Status::kInvalidArgument);
}

TEST(CanDrone, TheDecoderRejectsOutOfRangeFieldsBehindAValidCrc) {
  Decoder decoder;
  Message out;
  CanFrame x = encoded(drone_state(0, 0, 0, 0, 0, 0), 0);
  x.data[0] = 0x21;  // x raw = 20001 (0x4E21) > 20000
  x.data[1] = 0x4E;
  reseal_fd(&x);
  EXPECT_EQ(decoder.decode(x, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame v = encoded(drone_state(0, 0, 0, 0, 0, 0), 1);
  v.data[10] = 0xBF;  // vz raw = -8001 (0xE0BF)
  v.data[11] = 0xE0;
  reseal_fd(&v);
  EXPECT_EQ(decoder.decode(v, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame flags = encoded(drone_state(0, 0, 0, 0, 0, 0), 2);
  flags.data[16] = 0x04;  // an undefined flag bit
  reseal_fd(&flags);
  EXPECT_EQ(decoder.decode(flags, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame reserved = encoded(drone_setpoint(0, 0, 0, 0, 0, 0), 0);
  reserved.data[12] = 1;
  reseal_fd(&reserved);
  EXPECT_EQ(decoder.decode(reserved, kNowUs, &out), DecodeResult::kOutOfRange);
  EXPECT_EQ(decoder.stats().out_of_range, 4u);
  EXPECT_EQ(decoder.stats().rejected(), 4u);
}

TEST(CanDrone, CorruptFramesAreRejected) {
  const CanFrame frames[] = {encoded(drone_state(3.0f, 4.0f, 2.0f, 1.0f, -1.0f, 0.5f, 99u, 1), 0),
                             encoded(drone_setpoint(3.0f, 4.0f, 2.0f, 1.0f, -1.0f, 0.5f), 0)};
  for (const CanFrame& good : frames) {
    SCOPED_TRACE(good.id);
    Decoder decoder;
    Message out;
    for (int bit = 0; bit < good.len * 8; ++bit) {
      CanFrame bad = good;
      bad.data[bit / 8] = static_cast<uint8_t>(bad.data[bit / 8] ^ (1u << (bit % 8)));
      EXPECT_EQ(decoder.decode(bad, kNowUs, &out), DecodeResult::kBadCrc) << "bit " << bit;
    }
    CanFrame other_vehicle = good;
    other_vehicle.id = good.id + 1;  // the CRC covers the id: vehicle 1 does not take vehicle 0's frame
    EXPECT_EQ(decoder.decode(other_vehicle, kNowUs, &out), DecodeResult::kBadCrc);
    CanFrame classic = good;
    classic.flags = 0;
    EXPECT_EQ(decoder.decode(classic, kNowUs, &out), DecodeResult::kBadLength);
    CanFrame longer = good;
    longer.len = static_cast<uint8_t>(good.len == kDroneStateBytes ? 24 : 20);
    EXPECT_EQ(decoder.decode(longer, kNowUs, &out), DecodeResult::kBadLength);
    CanFrame stale = good;
    stale.timestamp_us = kNowUs - 200000;
    EXPECT_EQ(decoder.decode(stale, kNowUs, &out), DecodeResult::kStale);
    EXPECT_EQ(decoder.stats().accepted, 0u);
    EXPECT_EQ(decoder.decode(good, kNowUs, &out), DecodeResult::kRepeated)
        << "the stale frame passed its CRC, so its counter was taken";
  }
}

TEST(CanDrone, FleetVehiclesAreAddressedByTheIdOffset) {
  Encoder encoder;
  Decoder decoder;
  for (uint8_t v = 0; v < kMaxVehicles; ++v) {
    Message state = drone_state(1.0f * v, 2.0f, 3.0f, 0, 0, 0);
    state.vehicle = v;
    Message sp = drone_setpoint(2.0f, 1.0f * v, 3.0f, 0, 0, 0);
    sp.vehicle = v;
    CanFrame fs, fp;
    ASSERT_EQ(encoder.encode(state, &fs), Status::kOk);
    ASSERT_EQ(encoder.encode(sp, &fp), Status::kOk);
    EXPECT_EQ(fs.id, kIdDroneState + v);
    EXPECT_EQ(fp.id, kIdDroneSetpoint + v);
    EXPECT_EQ(fs.id & kVehicleIdMask, kIdDroneState);
    EXPECT_EQ(fp.id & kVehicleIdMask, kIdDroneSetpoint);
    EXPECT_EQ(fs.data[17], 0) << "each vehicle's drone state is its own counter stream";
    Message out;
    ASSERT_EQ(decoder.decode(fs, kNowUs, &out), DecodeResult::kAccepted);
    EXPECT_EQ(out.vehicle, v);
    EXPECT_NEAR(out.drone_state.x_m, 1.0f * v, 1e-3f);
    ASSERT_EQ(decoder.decode(fp, kNowUs, &out), DecodeResult::kAccepted);
    EXPECT_EQ(out.vehicle, v);
    EXPECT_NEAR(out.drone_setpoint.y_m, 1.0f * v, 1e-3f);
  }
  // Every state outranks every setpoint; the drone ids sit between the planar ones and the chunk.
  EXPECT_LT(kIdDroneState + kMaxVehicles - 1, kIdSetpoint);
  EXPECT_GT(kIdDroneState, kIdVehicleState + kMaxVehicles - 1);
  EXPECT_LT(kIdDroneSetpoint + kMaxVehicles - 1, kIdTrajectoryChunk);
  CanFrame past = encoded(drone_state(0, 0, 0, 0, 0, 0), 0);
  past.id = kIdDroneState + kMaxVehicles;
  Message out;
  EXPECT_EQ(decoder.decode(past, kNowUs, &out), DecodeResult::kUnknownId);
}

}  // namespace
}  // namespace xd::hal::can
