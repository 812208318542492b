// Fuzzes the CAN protocol decoder. The input is cut into records of [id lo, id hi, len, flags,
// age lo, age hi, data...]; each record becomes a frame decoded by one long-lived Decoder (so the
// counter state machine is fuzzed too). Every record is tried twice: as-is, and resealed with a
// valid CRC so that the counter, age and range checks behind the CRC are reached. Whatever is
// accepted must re-encode to the same payload and id (vehicle index included): the decoder
// never accepts what the encoder would refuse.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "xd/hal/can_protocol.h"

namespace {

using namespace xd::hal;

void check_accepted(const can::Message& msg, const CanFrame& frame) {
  // A vehicle index comes only from a per-vehicle id offset, and is always a valid one.
  if (msg.vehicle >= can::kMaxVehicles) __builtin_trap();
  if (msg.kind == can::MessageKind::kHeartbeat && msg.vehicle != 0) __builtin_trap();
  CanFrame again;
  if (can::encode(msg, msg.counter, &again) != xd::Status::kOk) __builtin_trap();
  if (again.id != frame.id || again.len != frame.len) __builtin_trap();
  // Unused trajectory slots are zeroed by the encoder; compare only the used prefix there.
  const size_t compare = msg.kind == can::MessageKind::kTrajectoryChunk
                             ? 4u + 4u * msg.chunk.point_count
                             : static_cast<size_t>(frame.len);
  if (memcmp(again.data, frame.data, compare) != 0) __builtin_trap();
}

// FD frames (the 64-byte chunk, the 20- and 16-byte drone pair, the 16-byte car state) end with a
// CRC-16 LE; classic frames (the car setpoint among them) with a CRC-8.
void reseal(CanFrame* f) {
  if (f->is_fd() && f->len >= 3) {
    const uint16_t crc = can::frame_crc16(f->id, f->data, f->len - 2u);
    f->data[f->len - 2] = static_cast<uint8_t>(crc);
    f->data[f->len - 1] = static_cast<uint8_t>(crc >> 8);
  } else if (f->len == 8) {
    f->data[7] = can::frame_crc8(f->id, f->data, 7);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  can::DecoderConfig config;
  config.resync_after_rejects = static_cast<uint8_t>(size % 5);
  can::Decoder decoder(config);
  uint64_t now_us = 1000000;
  size_t offset = 0;
  while (size - offset >= 6) {
    const uint8_t* r = data + offset;
    CanFrame f;
    f.id = static_cast<uint32_t>(r[0] | r[1] << 8);
    f.len = r[2] % 65;
    f.flags = r[3] & 0x07;
    if ((f.flags & kCanFlagExtended) == 0) f.id &= 0x7FF;
    const uint64_t age_us = static_cast<uint64_t>(r[4] | r[5] << 8) * 8;
    f.timestamp_us = (r[3] & 0x80) != 0 ? now_us + age_us : now_us - age_us;
    const size_t available = size - offset - 6;
    const size_t copy = f.len < available ? f.len : available;
    memcpy(f.data, r + 6, copy);
    offset += 6 + copy;

    can::Message msg;
    if (decoder.decode(f, now_us, &msg) == can::DecodeResult::kAccepted) check_accepted(msg, f);
    reseal(&f);
    if (decoder.decode(f, now_us, &msg) == can::DecodeResult::kAccepted) check_accepted(msg, f);
    now_us += 1000;
  }
  const can::DecodeStats& s = decoder.stats();
  if (s.accepted + s.rejected() > 2 * (size / 6 + 1)) __builtin_trap();
  return 0;
}
