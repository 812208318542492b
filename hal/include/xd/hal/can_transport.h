// CanTransport: the small interface every CAN backend implements (SocketCAN, the in-process
// simulated bus). The protocol and the VehicleLink above it do no I/O of their own.
//
// Return convention of the real-time calls (libcanard's SocketCAN adapter): 1 = done,
// 0 = would block / nothing within the timeout, negative = an error, the value of an xd::Status
// (kIoError, kInvalidArgument, ...). A backend may keep the OS errno for logging.
#pragma once
#include <stdint.h>

#include "xd/hal/can_frame.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

class CanTransport {
 public:
  // Configuration, not real-time. Replaces the acceptance filters; an empty list accepts all
  // frames. Errors: kCapacityExceeded (too many filters), kIoError.
  virtual Status set_filters(Span<const CanFilter> filters) = 0;

  // Real-time: no heap. 1 = queued for transmission; 0 = the transmit queue is full, nothing
  // sent (retry later); < 0 = error (kInvalidArgument for an invalid frame, kIoError).
  virtual int send(const CanFrame& frame, uint64_t now_us) = 0;

  // Real-time: no heap. 1 = *frame holds the next accepted frame with timestamp_us on the
  // monotonic clock of now_us; 0 = none arrived within timeout_us (0 = poll, never blocks);
  // < 0 = error. Waiting is bounded by timeout_us.
  virtual int receive(CanFrame* frame, uint64_t now_us, uint64_t timeout_us) = 0;

 protected:
  ~CanTransport() = default;  // not deletable through the interface (no operator delete)
};

inline int transport_error(Status status) { return static_cast<int>(status); }

}  // namespace xd::hal
