// SocketCanTransport: a CanTransport over a Linux raw CAN socket (AF_CAN / CAN_RAW).
//
//   open()    not real-time: socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK), CAN_RAW_FD_FRAMES (if
//             fd), kernel timestamps (SO_TIMESTAMPNS), the kernel drop counter (SO_RXQ_OVFL),
//             an optional larger receive buffer, bind to the interface. Errors: kIoError with
//             last_errno() (EAFNOSUPPORT: this kernel has no CAN; ENODEV: no such interface).
//   send()    one write(); 1 sent, 0 the queue is full (EAGAIN / ENOBUFS), < 0 error.
//   receive() one recvmsg() after a poll() bounded by timeout_us; 1 / 0 / < 0. The frame's
//             kernel receive time (CLOCK_REALTIME) is converted to CLOCK_MONOTONIC, the clock
//             of xd::hal::PosixClock: pass PosixClock time as now_us. Without a kernel stamp,
//             timestamp_us = now_us.
//
// Kernel filters (CAN_RAW_FILTER) run in the kernel, so refused frames cost this process nothing.
// Real-time calls allocate nothing; each is one or two system calls. Linux only.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/can_transport.h"

namespace xd::hal {

struct SocketCanConfig {
  bool fd = true;                  // receive and send CAN FD frames (interface MTU 72)
  bool loopback = true;            // other sockets on this host see our frames (CAN_RAW_LOOPBACK)
  bool receive_own = false;        // this socket sees its own frames (CAN_RAW_RECV_OWN_MSGS)
  uint32_t rx_buffer_bytes = 0;    // SO_RCVBUF(FORCE); 0 = kernel default (~200 frames)
};

class SocketCanTransport final : public CanTransport {
 public:
  static constexpr size_t kMaxFilters = 32;

  SocketCanTransport() = default;
  ~SocketCanTransport();
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  // ifname: e.g. "can0", "vcan0" (at most 15 chars).
  Status open(const char* ifname, const SocketCanConfig& config = SocketCanConfig());
  void close();
  bool is_open() const { return fd_ >= 0; }

  Status set_filters(Span<const CanFilter> filters) override;
  int send(const CanFrame& frame, uint64_t now_us) override;
  int receive(CanFrame* frame, uint64_t now_us, uint64_t timeout_us) override;

  // errno of the last failed system call (0 if none).
  int last_errno() const { return last_errno_; }
  // Why the last open() failed, for a message: "not a valid interface name (1 to 15 characters)"
  // or "No such device (errno 19)". Never "errno 0". Writes at most out_bytes (NUL-terminated).
  void describe_open_error(Status open_status, char* out, size_t out_bytes) const;
  // Frames the kernel dropped for this socket because its receive buffer was full
  // (SO_RXQ_OVFL), as of the last received frame.
  uint32_t kernel_drops() const { return kernel_drops_; }

 private:
  int fail(int err);

  int fd_ = -1;
  bool can_fd_ = false;
  int last_errno_ = 0;
  uint32_t kernel_drops_ = 0;
  int64_t realtime_offset_us_ = 0;  // CLOCK_REALTIME - CLOCK_MONOTONIC
  bool have_offset_ = false;
};

}  // namespace xd::hal
