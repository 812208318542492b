// DatagramTransport: the small interface a MAVLink backend sends and receives through (UDP on
// POSIX: udp_transport.h). Each datagram carries whole MAVLink frames. The link above it does no
// I/O of its own. Return convention as CanTransport's (can_transport.h): 1 = done, 0 = would
// block / nothing within the timeout, negative = an xd::Status (kIoError, kInvalidArgument).
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace xd::hal {

class DatagramTransport {
 public:
  // Real-time: no heap. Sends data[0 .. bytes) to every peer. 1 = sent; 0 = not sent (the
  // queue is full, or no peer is known yet: retry later); < 0 = error.
  virtual int send(const uint8_t* data, size_t bytes, uint64_t now_us) = 0;
  // Real-time: no heap. 1 = one datagram in data[0 .. *bytes) (cut to capacity), received by
  // now_us; 0 = none within timeout_us (0 = poll, never blocks); < 0 = error.
  virtual int receive(uint8_t* data, size_t capacity, size_t* bytes, uint64_t now_us,
                      uint64_t timeout_us) = 0;

 protected:
  ~DatagramTransport() = default;  // not deletable through the interface (no operator delete)
};

}  // namespace xd::hal
