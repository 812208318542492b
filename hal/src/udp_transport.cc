#include "xd/hal/udp_transport.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

namespace xd::hal {

bool parse_udp_endpoint(const char* text, uint32_t* ipv4_host_order, uint16_t* port) {
  if (text == nullptr) return false;
  const char* colon = strrchr(text, ':');
  if (colon == nullptr || colon == text || colon - text > 15) return false;
  char host[16];
  memcpy(host, text, static_cast<size_t>(colon - text));
  host[colon - text] = '\0';
  in_addr addr;
  if (inet_pton(AF_INET, host, &addr) != 1) return false;
  char* end = nullptr;
  errno = 0;
  const long p = strtol(colon + 1, &end, 10);
  if (errno != 0 || end == colon + 1 || *end != '\0' || p < 0 || p > 65535) return false;
  *ipv4_host_order = ntohl(addr.s_addr);
  *port = static_cast<uint16_t>(p);
  return true;
}

UdpTransport::~UdpTransport() { close(); }

void UdpTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  peer_count_ = 0;
}

int UdpTransport::fail(int err) {
  last_errno_ = err;
  return static_cast<int>(Status::kIoError);
}

Status UdpTransport::open_socket(uint32_t rx_buffer_bytes) {
  close();
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    last_errno_ = errno;
    return Status::kIoError;
  }
  if (rx_buffer_bytes > 0) {
    const int bytes = static_cast<int>(rx_buffer_bytes);
    (void)setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes));
  }
  return Status::kOk;
}

Status UdpTransport::open_server(const char* host_port, uint32_t rx_buffer_bytes) {
  uint32_t host = 0;
  uint16_t port = 0;
  if (!parse_udp_endpoint(host_port, &host, &port)) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(open_socket(rx_buffer_bytes));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(host);
  addr.sin_port = htons(port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    last_errno_ = errno;
    close();
    return Status::kIoError;
  }
  learn_peers_ = true;
  return Status::kOk;
}

Status UdpTransport::open_client(const char* host_port, uint32_t rx_buffer_bytes) {
  uint32_t host = 0;
  uint16_t port = 0;
  if (!parse_udp_endpoint(host_port, &host, &port) || port == 0) return Status::kInvalidArgument;
  XD_RETURN_IF_ERROR(open_socket(rx_buffer_bytes));
  sockaddr_in any{};
  any.sin_family = AF_INET;
  any.sin_addr.s_addr = htonl(INADDR_ANY);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&any), sizeof(any)) != 0) {
    last_errno_ = errno;
    close();
    return Status::kIoError;
  }
  peers_[0].ipv4 = htonl(host);
  peers_[0].port = htons(port);
  peer_count_ = 1;
  learn_peers_ = false;
  return Status::kOk;
}

uint16_t UdpTransport::local_port() const {
  if (fd_ < 0) return 0;
  sockaddr_in addr{};
  socklen_t len = sizeof(addr);
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return 0;
  return ntohs(addr.sin_port);
}

int UdpTransport::send(const uint8_t* data, size_t bytes, uint64_t now_us) {
  (void)now_us;
  if (fd_ < 0) return static_cast<int>(Status::kNotConfigured);
  if (data == nullptr || bytes == 0) return static_cast<int>(Status::kInvalidArgument);
  int sent = 0;
  for (size_t i = 0; i < peer_count_; ++i) {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_addr.s_addr = peers_[i].ipv4;
    to.sin_port = peers_[i].port;
    const ssize_t n =
        ::sendto(fd_, data, bytes, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to), sizeof(to));
    if (n == static_cast<ssize_t>(bytes)) {
      sent = 1;
    } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != ENOBUFS &&
               errno != ECONNREFUSED) {
      // ECONNREFUSED: a peer's port was closed (an ICMP error from an earlier datagram), not ours.
      return fail(errno);
    }
  }
  return sent;
}

int UdpTransport::receive(uint8_t* data, size_t capacity, size_t* bytes, uint64_t now_us,
                          uint64_t timeout_us) {
  (void)now_us;
  if (fd_ < 0) return static_cast<int>(Status::kNotConfigured);
  if (data == nullptr || bytes == nullptr || capacity == 0) return static_cast<int>(Status::kInvalidArgument);
  if (timeout_us > 0) {
    pollfd p{fd_, POLLIN, 0};
    const int timeout_ms = static_cast<int>((timeout_us + 999) / 1000);
    const int rc = ::poll(&p, 1, timeout_ms);
    if (rc == 0) return 0;
    if (rc < 0) return errno == EINTR ? 0 : fail(errno);
  }
  sockaddr_in from{};
  socklen_t from_len = sizeof(from);
  const ssize_t n =
      ::recvfrom(fd_, data, capacity, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &from_len);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR || errno == ECONNREFUSED) return 0;
    return fail(errno);
  }
  *bytes = static_cast<size_t>(n);
  if (learn_peers_) {
    bool known = false;
    for (size_t i = 0; i < peer_count_ && !known; ++i)
      known = peers_[i].ipv4 == from.sin_addr.s_addr && peers_[i].port == from.sin_port;
    if (!known) {
      if (peer_count_ < kMaxPeers) {
        peers_[peer_count_].ipv4 = from.sin_addr.s_addr;
        peers_[peer_count_].port = from.sin_port;
        ++peer_count_;
      } else {
        ++peers_refused_;
      }
    }
  }
  return 1;
}

}  // namespace xd::hal
