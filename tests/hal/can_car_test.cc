// The car pair (CarState 0x120 + v, CAN FD 16 bytes; CarSetpoint 0x170 + v, classic 8 bytes):
// layout, round trips, ranges, corrupt frames and fleet addressing. The DBC side is checked by
// dbc_test.cc through the same table.
#include <gtest/gtest.h>
#include <stdio.h>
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

// Rewrites the CRC of a frame after a test edited its payload on purpose.
void reseal(CanFrame* f) {
  if (f->is_fd()) {
    const uint16_t crc = frame_crc16(f->id, f->data, f->len - 2u);
    f->data[f->len - 2] = static_cast<uint8_t>(crc);
    f->data[f->len - 1] = static_cast<uint8_t>(crc >> 8);
  } else {
    f->data[7] = frame_crc8(f->id, f->data, 7);
  }
}

Message car_state(float x, float y, float heading, float speed, float steer, uint16_t contacts = 0,
                  uint8_t flags = 0) {
  return Message(CarState{x, y, heading, speed, steer, contacts, flags});
}

Message car_setpoint(float speed, float steer, uint8_t flags = 0) {
  return Message(CarSetpoint{speed, steer, flags});
}

int16_t le16(const uint8_t* p) { return static_cast<int16_t>(p[0] | p[1] << 8); }

TEST(CanCar, TheStateLayoutIsTheDocumentedOne) {
  const CanFrame f =
      encoded(car_state(12.5f, -0.25f, -3.1416f, -0.8f, 0.4636f, 0x1234, kCarFlagContact), 0x42);
  EXPECT_EQ(f.id, kIdCarState);
  EXPECT_EQ(f.len, kCarStateBytes);
  EXPECT_TRUE(f.is_fd());
  EXPECT_NE(f.flags & kCanFlagBrs, 0);
  EXPECT_EQ(le16(f.data + 0), 6250);
  EXPECT_EQ(le16(f.data + 2), -125);
  EXPECT_EQ(le16(f.data + 4), -31416);
  EXPECT_EQ(le16(f.data + 6), -800);
  EXPECT_EQ(le16(f.data + 8), 4636);
  EXPECT_EQ(f.data[10], 0x34);
  EXPECT_EQ(f.data[11], 0x12);
  EXPECT_EQ(f.data[12], kCarFlagContact);
  EXPECT_EQ(f.data[13], 0x42) << "counter";
  const uint16_t crc = frame_crc16(kIdCarState, f.data, 14);
  EXPECT_EQ(f.data[14] | f.data[15] << 8, crc);
}

TEST(CanCar, TheSetpointLayoutIsTheDocumentedOne) {
  const CanFrame f = encoded(car_setpoint(1.5f, -0.25f, kCarSetpointFlagStop), 7);
  EXPECT_EQ(f.id, kIdCarSetpoint);
  EXPECT_EQ(f.len, kClassicFrameBytes);
  EXPECT_FALSE(f.is_fd()) << "any CAN 2.0 drive-by-wire ECU can take it";
  EXPECT_EQ(le16(f.data + 0), 1500);
  EXPECT_EQ(le16(f.data + 2), -2500);
  EXPECT_EQ(f.data[4], kCarSetpointFlagStop);
  EXPECT_EQ(f.data[5], 0) << "reserved";
  EXPECT_EQ(f.data[6], 7) << "counter";
  EXPECT_EQ(f.data[7], frame_crc8(kIdCarSetpoint, f.data, 7));
}

TEST(CanCar, StateAndSetpointRoundTripWithinHalfAStep) {
  Decoder decoder;
  const float xs[] = {0.0f, 53.3f, -60.0f, 60.0f, 17.123f};
  const float headings[] = {0.0f, 3.1416f, -3.1416f, 1.5707963f, -0.001f};
  const float speeds[] = {0.0f, 2.0f, -1.0f, 4.0f, -4.0f};
  const float steers[] = {0.0f, 0.4636476f, -0.4636476f, 1.5708f, -1.5708f};
  for (uint8_t i = 0; i < 5; ++i) {
    const Message in = car_state(xs[i], xs[4 - i], headings[i], speeds[i], steers[i],
                                 static_cast<uint16_t>(i * 16000), static_cast<uint8_t>(i % 4));
    Message out;
    ASSERT_EQ(decoder.decode(encoded(in, i), kNowUs, &out), DecodeResult::kAccepted);
    ASSERT_EQ(out.kind, MessageKind::kCarState);
    const CarState& a = in.car_state;
    const CarState& b = out.car_state;
    const float dp = kPositionScale_m / 2 + 1e-5f, da = kCarAngleScale_rad / 2 + 1e-6f,
                dv = kCarSpeedScale_mps / 2 + 1e-6f;
    EXPECT_NEAR(b.x_m, a.x_m, dp);
    EXPECT_NEAR(b.y_m, a.y_m, dp);
    EXPECT_NEAR(b.heading_rad, a.heading_rad, da);
    EXPECT_NEAR(b.speed_mps, a.speed_mps, dv);
    EXPECT_NEAR(b.steer_rad, a.steer_rad, da);
    EXPECT_EQ(b.contact_steps, a.contact_steps);
    EXPECT_EQ(b.flags, a.flags);
    EXPECT_EQ(out.counter, i);

    const Message sp_in = car_setpoint(speeds[4 - i], steers[i], static_cast<uint8_t>(i % 2));
    ASSERT_EQ(decoder.decode(encoded(sp_in, i), kNowUs, &out), DecodeResult::kAccepted);
    ASSERT_EQ(out.kind, MessageKind::kCarSetpoint);
    EXPECT_NEAR(out.car_setpoint.speed_mps, sp_in.car_setpoint.speed_mps, dv);
    EXPECT_NEAR(out.car_setpoint.steer_rad, sp_in.car_setpoint.steer_rad, da);
    EXPECT_EQ(out.car_setpoint.flags, sp_in.car_setpoint.flags);
  }
  EXPECT_EQ(decoder.stats().accepted, 10u);
  EXPECT_EQ(decoder.stats().rejected(), 0u);
  EXPECT_EQ(decoder.stats().lost, 0u) << "state and setpoint are separate streams";
}

TEST(CanCar, EncodeRefusesValuesOutsideTheDocumentedRanges) {
  CanFrame f;
  f.id = 0x123;
  EXPECT_EQ(encode(car_state(60.01f, 0, 0, 0, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(car_state(0, 0, 3.1418f, 0, 0), 0, &f), Status::kOutOfRange) << "heading past pi";
  EXPECT_EQ(encode(car_state(0, 0, 0, 4.001f, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(car_state(0, 0, 0, 0, -1.571f), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(car_state(0, 0, __builtin_nanf(""), 0, 0), 0, &f), Status::kInvalidArgument);
  EXPECT_EQ(encode(car_state(0, 0, 0, 0, 0, 0, kCarFlagsMask + 1), 0, &f), Status::kInvalidArgument);
  EXPECT_EQ(encode(car_setpoint(-4.001f, 0), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(car_setpoint(0, __builtin_inff()), 0, &f), Status::kOutOfRange);
  EXPECT_EQ(encode(car_setpoint(__builtin_nanf(""), 0), 0, &f), Status::kInvalidArgument);
  EXPECT_EQ(encode(car_setpoint(0, 0, 0x02), 0, &f), Status::kInvalidArgument) << "undefined flag";
  EXPECT_EQ(f.id, 0x123u) << "out is untouched on error";
  Message far = car_setpoint(0, 0);
  far.vehicle = kMaxVehicles;
  EXPECT_EQ(encode(far, 0, &f), Status::kInvalidArgument);
}

TEST(CanCar, TheDecoderRejectsOutOfRangeFieldsBehindAValidCrc) {
  Decoder decoder;
  Message out;
  CanFrame heading = encoded(car_state(0, 0, 0, 0, 0), 0);
  heading.data[4] = 0xB9;  // raw 31417 (0x7AB9) > 31416
  heading.data[5] = 0x7A;
  reseal(&heading);
  EXPECT_EQ(decoder.decode(heading, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame speed = encoded(car_state(0, 0, 0, 0, 0), 1);
  speed.data[6] = 0x5F;  // raw -4001 (0xF05F)
  speed.data[7] = 0xF0;
  reseal(&speed);
  EXPECT_EQ(decoder.decode(speed, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame flags = encoded(car_state(0, 0, 0, 0, 0), 2);
  flags.data[12] = 0x04;  // an undefined flag bit
  reseal(&flags);
  EXPECT_EQ(decoder.decode(flags, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame steer = encoded(car_setpoint(0, 0), 0);
  steer.data[2] = 0x5D;  // raw 15709 (0x3D5D) > 15708
  steer.data[3] = 0x3D;
  reseal(&steer);
  EXPECT_EQ(decoder.decode(steer, kNowUs, &out), DecodeResult::kOutOfRange);
  CanFrame reserved = encoded(car_setpoint(0, 0), 1);
  reserved.data[5] = 1;
  reseal(&reserved);
  EXPECT_EQ(decoder.decode(reserved, kNowUs, &out), DecodeResult::kOutOfRange);
  EXPECT_EQ(decoder.stats().out_of_range, 5u);
  EXPECT_EQ(decoder.stats().rejected(), 5u);
}

TEST(CanCar, CorruptFramesAreRejected) {
  const CanFrame frames[] = {encoded(car_state(3.0f, 4.0f, 1.0f, -0.5f, 0.2f, 9, kCarFlagHolding), 0),
                             encoded(car_setpoint(1.25f, -0.3f), 0)};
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
    CanFrame wrong_format = good;
    wrong_format.flags = good.is_fd() ? 0 : static_cast<uint8_t>(kCanFlagFd | kCanFlagBrs);
    EXPECT_EQ(decoder.decode(wrong_format, kNowUs, &out), DecodeResult::kBadLength);
    CanFrame shorter = good;
    shorter.len = static_cast<uint8_t>(good.len == kCarStateBytes ? 12 : 7);
    EXPECT_EQ(decoder.decode(shorter, kNowUs, &out), DecodeResult::kBadLength);
    CanFrame stale = good;
    stale.timestamp_us = kNowUs - 200000;
    EXPECT_EQ(decoder.decode(stale, kNowUs, &out), DecodeResult::kStale);
    EXPECT_EQ(decoder.stats().accepted, 0u);
    EXPECT_EQ(decoder.decode(good, kNowUs, &out), DecodeResult::kRepeated)
        << "the stale frame passed its CRC, so its counter was taken";
  }
}

TEST(CanCar, FleetVehiclesAreAddressedByTheIdOffsetAndKeepTheIdOrder) {
  Encoder encoder;
  Decoder decoder;
  for (uint8_t v = 0; v < kMaxVehicles; ++v) {
    Message state = car_state(1.0f * v, 2.0f, 0.5f, 1.0f, 0.0f);
    state.vehicle = v;
    Message sp = car_setpoint(0.1f * v, 0.0f);
    sp.vehicle = v;
    CanFrame fs, fp;
    ASSERT_EQ(encoder.encode(state, &fs), Status::kOk);
    ASSERT_EQ(encoder.encode(sp, &fp), Status::kOk);
    EXPECT_EQ(fs.id, kIdCarState + v);
    EXPECT_EQ(fp.id, kIdCarSetpoint + v);
    EXPECT_EQ(fs.id & kVehicleIdMask, kIdCarState);
    EXPECT_EQ(fp.id & kVehicleIdMask, kIdCarSetpoint);
    EXPECT_EQ(fs.data[13], 0) << "each vehicle's car state is its own counter stream";
    Message out;
    ASSERT_EQ(decoder.decode(fs, kNowUs, &out), DecodeResult::kAccepted);
    EXPECT_EQ(out.vehicle, v);
    EXPECT_NEAR(out.car_state.x_m, 1.0f * v, 1e-3f);
    ASSERT_EQ(decoder.decode(fp, kNowUs, &out), DecodeResult::kAccepted);
    EXPECT_EQ(out.vehicle, v);
    EXPECT_NEAR(out.car_setpoint.speed_mps, 0.1f * v, 1e-3f);
  }
  // Every state outranks every setpoint, every setpoint every chunk; no id range overlaps.
  EXPECT_GT(kIdCarState, kIdDroneState + kMaxVehicles - 1);
  EXPECT_LT(kIdCarState + kMaxVehicles - 1, kIdCarSetpoint);
  EXPECT_LT(kIdCarSetpoint + kMaxVehicles - 1, kIdSetpoint);
  CanFrame past = encoded(car_state(0, 0, 0, 0, 0), 0);
  past.id = kIdCarState + kMaxVehicles;
  Message out;
  EXPECT_EQ(decoder.decode(past, kNowUs, &out), DecodeResult::kUnknownId);
}

}  // namespace
}  // namespace xd::hal::can

namespace xd::hal::can {
namespace {

// The fuzzer's car seed (tests/fuzz/corpus/fuzz_can_decoder/car, records of [id lo, id hi, len,
// flags, age lo, age hi, data...]) holds valid frames, so the fuzzer starts behind the CRC.
TEST(CanCar, TheFuzzSeedHoldsValidCarFrames) {
  FILE* f = fopen(XD_CAN_CORPUS_DIR "/car", "rb");
  ASSERT_NE(f, nullptr);
  uint8_t bytes[256];
  const size_t size = fread(bytes, 1, sizeof(bytes), f);
  fclose(f);
  Decoder decoder;
  size_t offset = 0, accepted = 0;
  while (size - offset >= 6) {
    CanFrame frame;
    frame.id = static_cast<uint32_t>(bytes[offset] | bytes[offset + 1] << 8);
    frame.len = bytes[offset + 2];
    frame.flags = bytes[offset + 3];
    ASSERT_LE(offset + 6 + frame.len, size);
    memcpy(frame.data, bytes + offset + 6, frame.len);
    offset += 6u + frame.len;
    Message out;
    ASSERT_EQ(decoder.decode(frame, kNowUs, &out), DecodeResult::kAccepted) << frame.id;
    EXPECT_TRUE(out.kind == MessageKind::kCarState || out.kind == MessageKind::kCarSetpoint);
    ++accepted;
  }
  EXPECT_EQ(accepted, 4u) << "state and setpoint of vehicles 0 and 2";
}

}  // namespace
}  // namespace xd::hal::can
