// UdpTransport: a DatagramTransport over a POSIX UDP/IPv4 socket, the way MAVLink endpoints
// talk over UDP (MAVSDK's udp:// and udpout://, PX4's offboard port 14540):
//   open_server("HOST:PORT")  binds HOST:PORT and learns its peers from the datagrams that arrive
//                             (up to kMaxPeers, e.g. the vehicle and a ground station); send()
//                             goes to every peer heard so far, and to nobody before the first.
//   open_client("HOST:PORT")  binds an ephemeral port and sends to HOST:PORT, the one peer;
//                             the replies come back to the ephemeral port.
// HOST is a numeric IPv4 address (127.0.0.1, 0.0.0.0 to listen on every interface).
// Not real-time to open (socket, bind); send() is one sendto() per peer, receive() one poll()
// bounded by timeout_us and one recvfrom(); no heap. Receive time is now_us (no kernel stamp).
// POSIX only. Not thread-safe.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/hal/datagram_transport.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

// Parses "A.B.C.D:PORT" (PORT 0..65535; 0 = any free port, for a server). False on anything else.
bool parse_udp_endpoint(const char* text, uint32_t* ipv4_host_order, uint16_t* port);

class UdpTransport final : public DatagramTransport {
 public:
  static constexpr size_t kMaxPeers = 4;

  UdpTransport() = default;
  ~UdpTransport();
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;

  // Errors: kInvalidArgument (not HOST:PORT; a client's port 0), kIoError with last_errno()
  // (EADDRINUSE, ...).
  // rx_buffer_bytes: SO_RCVBUF, 0 = the kernel's default.
  Status open_server(const char* host_port, uint32_t rx_buffer_bytes = 0);
  Status open_client(const char* host_port, uint32_t rx_buffer_bytes = 0);
  void close();
  bool is_open() const { return fd_ >= 0; }
  // The bound port (useful after binding port 0 in tests); 0 when closed.
  uint16_t local_port() const;

  int send(const uint8_t* data, size_t bytes, uint64_t now_us) override;
  int receive(uint8_t* data, size_t capacity, size_t* bytes, uint64_t now_us, uint64_t timeout_us) override;

  size_t peer_count() const { return peer_count_; }
  // Datagrams from senders beyond kMaxPeers (received, but never answered).
  uint32_t peers_refused() const { return peers_refused_; }
  int last_errno() const { return last_errno_; }

 private:
  Status open_socket(uint32_t rx_buffer_bytes);
  int fail(int err);

  int fd_ = -1;
  int last_errno_ = 0;
  bool learn_peers_ = false;
  struct Peer {
    uint32_t ipv4 = 0;  // network byte order, as in sockaddr_in
    uint16_t port = 0;  // network byte order
  };
  Peer peers_[kMaxPeers];
  size_t peer_count_ = 0;
  uint32_t peers_refused_ = 0;
};

}  // namespace xd::hal
