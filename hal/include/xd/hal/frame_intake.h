// The one receive loop of the CAN side (VehicleLink and the vehicle simulators): drain the
// transport without blocking, decode every frame, hand each accepted message on.
// Real-time: no heap (on_message must not allocate either). Cost: at most max_frames
// receive + decode calls.
#pragma once
#include <stdint.h>

#include "xd/hal/can_protocol.h"
#include "xd/hal/can_transport.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

// Receives up to max_frames frames; on_message(msg) for each the decoder accepts. Counts frames
// into *rx_frames and transport errors into *rx_errors (both non-null). Stops at the first
// transport error and returns kIoError; otherwise kOk.
template <class OnMessage>
Status drain_and_decode(CanTransport& transport, can::Decoder& decoder, uint32_t max_frames, uint64_t now_us,
                        uint32_t* rx_frames, uint32_t* rx_errors, OnMessage&& on_message) {
  for (uint32_t i = 0; i < max_frames; ++i) {
    CanFrame frame;
    const int rc = transport.receive(&frame, now_us, 0);
    if (rc == 0) break;
    if (rc < 0) {
      ++*rx_errors;
      return Status::kIoError;
    }
    ++*rx_frames;
    can::Message msg;
    if (decoder.decode(frame, now_us, &msg) == can::DecodeResult::kAccepted) on_message(msg);
  }
  return Status::kOk;
}

}  // namespace xd::hal
