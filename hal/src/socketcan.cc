#include "xd/hal/socketcan.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

namespace xd::hal {
namespace {

uint64_t clock_us(clockid_t id) {
  timespec ts;
  clock_gettime(id, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000ull + static_cast<uint64_t>(ts.tv_nsec) / 1000ull;
}

canid_t to_linux_id(const CanFrame& f) {
  return f.is_extended() ? (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG : f.id & CAN_SFF_MASK;
}

}  // namespace

SocketCanTransport::~SocketCanTransport() { close(); }

int SocketCanTransport::fail(int err) {
  last_errno_ = err;
  return transport_error(Status::kIoError);
}

void SocketCanTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status SocketCanTransport::open(const char* ifname, const SocketCanConfig& config) {
  close();
  last_errno_ = 0;
  if (ifname == nullptr || strnlen(ifname, IFNAMSIZ) >= IFNAMSIZ || ifname[0] == '\0') {
    return Status::kInvalidArgument;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    last_errno_ = errno;
    return Status::kIoError;
  }
  auto give_up = [&]() {
    last_errno_ = errno;
    ::close(fd);
    return Status::kIoError;
  };
  const int on = 1;
  const int fd_frames = config.fd ? 1 : 0;
  const int loopback = config.loopback ? 1 : 0;
  const int own = config.receive_own ? 1 : 0;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &fd_frames, sizeof(fd_frames)) != 0 ||
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof(loopback)) != 0 ||
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own)) != 0 ||
      setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) != 0 ||
      setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) != 0) {
    return give_up();
  }
  if (config.rx_buffer_bytes != 0) {
    const int bytes = static_cast<int>(config.rx_buffer_bytes);
    // FORCE needs CAP_NET_ADMIN; fall back to the rmem_max-capped variant.
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof(bytes)) != 0 &&
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes)) != 0) {
      return give_up();
    }
  }
  ifreq ifr;
  memset(&ifr, 0, sizeof(ifr));
  memcpy(ifr.ifr_name, ifname, strnlen(ifname, IFNAMSIZ - 1));
  if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) return give_up();
  sockaddr_can addr;
  memset(&addr, 0, sizeof(addr));
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) return give_up();
  fd_ = fd;
  can_fd_ = config.fd;
  last_errno_ = 0;
  kernel_drops_ = 0;
  return Status::kOk;
}

void SocketCanTransport::describe_open_error(Status open_status, char* out, size_t out_bytes) const {
  if (out == nullptr || out_bytes == 0) return;
  // snprintf cuts a message longer than out_bytes; a cut message is still terminated and useful.
  if (open_status == Status::kInvalidArgument) {
    (void)snprintf(out, out_bytes, "not a valid interface name (1 to %d characters)", IFNAMSIZ - 1);
  } else if (last_errno_ != 0) {
    (void)snprintf(out, out_bytes, "%s (errno %d)", strerror(last_errno_), last_errno_);
  } else {
    (void)snprintf(out, out_bytes, "%s", status_name(open_status));
  }
}

Status SocketCanTransport::set_filters(Span<const CanFilter> filters) {
  if (fd_ < 0) return Status::kNotConfigured;
  if (filters.size() > kMaxFilters) return Status::kCapacityExceeded;
  can_filter kernel[kMaxFilters];
  for (size_t i = 0; i < filters.size(); ++i) {
    const CanFilter& f = filters[i];
    // EFF_FLAG in both id and mask: the filter only matches frames of its own id width.
    kernel[i].can_id = f.extended ? (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG : f.id & CAN_SFF_MASK;
    kernel[i].can_mask = (f.extended ? (f.mask & CAN_EFF_MASK) : (f.mask & CAN_SFF_MASK)) |
                         CAN_EFF_FLAG | CAN_RTR_FLAG;
  }
  // An empty list restores "accept everything" (the kernel default filter).
  can_filter accept_all{0, 0};
  const void* data = filters.empty() ? static_cast<const void*>(&accept_all) : kernel;
  const socklen_t bytes = static_cast<socklen_t>((filters.empty() ? 1 : filters.size()) * sizeof(can_filter));
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, data, bytes) != 0) {
    last_errno_ = errno;
    return Status::kIoError;
  }
  return Status::kOk;
}

int SocketCanTransport::send(const CanFrame& frame, uint64_t /*now_us*/) {
  if (fd_ < 0) return transport_error(Status::kNotConfigured);
  if (!can_frame_valid(frame) || (frame.is_fd() && !can_fd_)) {
    return transport_error(Status::kInvalidArgument);
  }
  canfd_frame out;
  memset(&out, 0, sizeof(out));
  out.can_id = to_linux_id(frame);
  out.len = frame.len;
  memcpy(out.data, frame.data, frame.len);
  size_t bytes = CAN_MTU;
  if (frame.is_fd()) {
    out.flags = static_cast<uint8_t>(CANFD_FDF | ((frame.flags & kCanFlagBrs) != 0 ? CANFD_BRS : 0));
    bytes = CANFD_MTU;
  }
  const ssize_t n = ::write(fd_, &out, bytes);
  if (n == static_cast<ssize_t>(bytes)) return 1;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
    last_errno_ = errno;
    return 0;
  }
  return fail(n < 0 ? errno : EIO);
}

int SocketCanTransport::receive(CanFrame* frame, uint64_t now_us, uint64_t timeout_us) {
  if (fd_ < 0) return transport_error(Status::kNotConfigured);
  if (frame == nullptr) return transport_error(Status::kInvalidArgument);
  if (timeout_us > 0) {
    pollfd p{fd_, POLLIN, 0};
    const uint64_t ms = (timeout_us + 999) / 1000;  // poll() has ms resolution
    const int ready = ::poll(&p, 1, ms > 60000 ? 60000 : static_cast<int>(ms));
    if (ready == 0) return 0;
    if (ready < 0) return errno == EINTR ? 0 : fail(errno);
  }
  canfd_frame in;
  alignas(cmsghdr) uint8_t control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t))];
  iovec iov{&in, sizeof(in)};
  msghdr msg;
  memset(&msg, 0, sizeof(msg));
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof(control);
  const ssize_t n = ::recvmsg(fd_, &msg, 0);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    return fail(errno);
  }
  if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) return fail(EPROTO);
  uint64_t kernel_realtime_us = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPNS) {
      timespec ts;
      memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      kernel_realtime_us = static_cast<uint64_t>(ts.tv_sec) * 1000000ull +
                           static_cast<uint64_t>(ts.tv_nsec) / 1000ull;
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      memcpy(&kernel_drops_, CMSG_DATA(c), sizeof(kernel_drops_));
    }
  }
  CanFrame f;
  f.flags = 0;
  if ((in.can_id & CAN_EFF_FLAG) != 0) {
    f.flags = kCanFlagExtended;
    f.id = in.can_id & CAN_EFF_MASK;
  } else {
    f.id = in.can_id & CAN_SFF_MASK;
  }
  const bool is_fd = n == static_cast<ssize_t>(CANFD_MTU);
  f.len = in.len;
  if (is_fd) {
    f.flags = static_cast<uint8_t>(f.flags | kCanFlagFd | ((in.flags & CANFD_BRS) != 0 ? kCanFlagBrs : 0));
  }
  if (!can_length_valid(f.len, is_fd)) return fail(EPROTO);
  memcpy(f.data, in.data, f.len);
  // Kernel time is CLOCK_REALTIME; move it onto CLOCK_MONOTONIC with the offset between the
  // two. The offset is re-measured every frame but only adopted when it moved by more than 1 ms
  // (a clock step), so that read jitter cannot make consecutive stamps go backwards. A
  // measurement is used only if the realtime read sits inside a tight monotonic bracket: a
  // preemption between the two reads (common under emulation) would look like a clock step.
  if (kernel_realtime_us != 0) {
    const int64_t mono_before_us = static_cast<int64_t>(clock_us(CLOCK_MONOTONIC));
    const int64_t realtime_us = static_cast<int64_t>(clock_us(CLOCK_REALTIME));
    const int64_t mono_after_us = static_cast<int64_t>(clock_us(CLOCK_MONOTONIC));
    const bool tight = mono_after_us - mono_before_us <= 200;
    const int64_t offset_us = realtime_us - (mono_before_us + mono_after_us) / 2;
    const int64_t moved_us = offset_us - realtime_offset_us_;
    if (!have_offset_ || (tight && (moved_us > 1000 || moved_us < -1000))) {
      realtime_offset_us_ = offset_us;
      have_offset_ = true;
    }
    const int64_t mono_us = static_cast<int64_t>(kernel_realtime_us) - realtime_offset_us_;
    f.timestamp_us = mono_us > 0 ? static_cast<uint64_t>(mono_us) : 1;
  } else {
    f.timestamp_us = now_us;
  }
  *frame = f;
  return 1;
}

}  // namespace xd::hal
