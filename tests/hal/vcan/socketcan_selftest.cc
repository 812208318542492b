// SocketCAN backend self-test on a real vcan0. Runs inside the QEMU VM (run_vcan_test.sh) as a
// static binary: classic, extended and FD frames, kernel filters, kernel timestamps, a burst with
// nothing lost, and the VehicleLink over SocketCAN. Prints one PASS/FAIL line per check and
// measured figures ("burst: N frames in T ms = F frames/s"); exit status 0 = all passed.
//
// usage: xd_socketcan_selftest [interface] [burst_frames] [candump_log_path]
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <atomic>
#include <thread>

#include "xd/hal/can_protocol.h"
#include "xd/hal/candump_log.h"
#include "xd/hal/posix_clock.h"
#include "xd/hal/socketcan.h"
#include "xd/hal/vehicle_link.h"

namespace {

using namespace xd::hal;

int g_failures = 0;
const xd::hal::PosixClock g_clock;

void check(bool ok, const char* name, const char* detail = "") {
  printf("%s %s%s%s\n", ok ? "PASS" : "FAIL", name, detail[0] != '\0' ? ": " : "", detail);
  if (!ok) ++g_failures;
}

CanFrame make(uint32_t id, uint8_t flags, uint8_t len, uint8_t seed) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  f.len = len;
  for (uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<uint8_t>(seed + 7 * i);
  return f;
}

bool same(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.flags == b.flags && memcmp(a.data, b.data, a.len) == 0;
}

// Waits up to 200 ms for a frame.
bool take(SocketCanTransport& t, CanFrame* out) {
  return t.receive(out, g_clock.now_us(), 200000) == 1;
}
// True if nothing arrives within 50 ms.
bool nothing(SocketCanTransport& t) {
  CanFrame f;
  return t.receive(&f, g_clock.now_us(), 50000) == 0;
}

bool open_or_fail(SocketCanTransport& t, const char* ifname, const SocketCanConfig& config, const char* what) {
  const xd::Status s = t.open(ifname, config);
  if (s != xd::Status::kOk) {
    char detail[128];
    snprintf(detail, sizeof(detail), "%s (errno %d: %s)", xd::status_name(s), t.last_errno(),
             strerror(t.last_errno()));
    check(false, what, detail);
    return false;
  }
  return true;
}

void test_frames(const char* ifname) {
  SocketCanTransport tx, rx_fd, rx_classic, rx_filtered;
  SocketCanConfig fd_config;
  SocketCanConfig classic_config;
  classic_config.fd = false;
  if (!open_or_fail(tx, ifname, fd_config, "open tx") || !open_or_fail(rx_fd, ifname, fd_config, "open rx_fd") ||
      !open_or_fail(rx_classic, ifname, classic_config, "open rx_classic") ||
      !open_or_fail(rx_filtered, ifname, fd_config, "open rx_filtered")) {
    return;
  }
  const CanFilter filter{0x100, 0x7F0, false};  // 0x100..0x10F only
  check(rx_filtered.set_filters(xd::Span<const CanFilter>(&filter, 1)) == xd::Status::kOk, "set kernel filter");

  // Classic frame: every socket but the filtered one sees it.
  const CanFrame classic = make(0x123, 0, 8, 1);
  const uint64_t before_us = g_clock.now_us();
  check(tx.send(classic, before_us) == 1, "send classic");
  CanFrame got;
  check(take(rx_fd, &got) && same(got, classic), "classic frame received intact");
  check(got.timestamp_us >= before_us && got.timestamp_us <= g_clock.now_us(),
        "kernel timestamp lies between send and now");
  check(take(rx_classic, &got) && same(got, classic), "classic frame on a classic-only socket");
  check(nothing(rx_filtered), "kernel filter drops 0x123");

  // Extended id through the filter width rule; 0x105 passes the filter.
  const CanFrame extended = make(0x1ABCDEF, kCanFlagExtended, 3, 2);
  const CanFrame pass = make(0x105, 0, 2, 3);
  check(tx.send(extended, g_clock.now_us()) == 1 && tx.send(pass, g_clock.now_us()) == 1, "send ext + 0x105");
  check(take(rx_fd, &got) && same(got, extended), "extended frame received intact");
  check(take(rx_filtered, &got) && same(got, pass), "kernel filter passes 0x105");
  check(nothing(rx_filtered), "kernel filter drops extended ids");
  (void)take(rx_fd, &got);
  (void)take(rx_classic, &got);
  (void)take(rx_classic, &got);

  // CAN FD 64 bytes with BRS: the FD socket sees it (flags intact), a classic socket does not.
  const CanFrame fd = make(0x190, kCanFlagFd | kCanFlagBrs, 64, 4);
  check(tx.send(fd, g_clock.now_us()) == 1, "send FD 64 bytes");
  check(take(rx_fd, &got) && same(got, fd), "FD frame received intact (FDF/BRS mapped)");
  check(nothing(rx_classic), "classic-only socket never sees FD frames");
  const CanFrame fd12 = make(0x191, kCanFlagFd, 12, 5);
  check(tx.send(fd12, g_clock.now_us()) == 1 && take(rx_fd, &got) && same(got, fd12), "FD 12-byte frame");

  // Invalid frames are refused before the kernel.
  CanFrame bad = make(0x123, 0, 8, 0);
  bad.len = 9;
  check(tx.send(bad, g_clock.now_us()) < 0, "invalid frame refused");
  SocketCanTransport classic_tx;
  if (open_or_fail(classic_tx, ifname, classic_config, "open classic tx")) {
    check(classic_tx.send(fd, g_clock.now_us()) < 0, "FD frame refused on a classic socket");
  }
}

void test_burst(const char* ifname, int frames, const char* log_path) {
  SocketCanTransport tx, rx;
  SocketCanConfig rx_config;
  rx_config.rx_buffer_bytes = 4u << 20;
  if (!open_or_fail(tx, ifname, SocketCanConfig(), "open burst tx") ||
      !open_or_fail(rx, ifname, rx_config, "open burst rx")) {
    return;
  }
  std::atomic<bool> ready{false};
  int received = 0, out_of_order = 0, corrupt = 0;
  uint64_t last_stamp_us = 0;
  int stamp_backwards = 0;
  CandumpLog log;
  const bool logging = log_path != nullptr && log.open(log_path, ifname) == xd::Status::kOk;
  std::thread reader([&]() {
    ready.store(true);
    while (received < frames) {
      CanFrame f;
      const int rc = rx.receive(&f, g_clock.now_us(), 500000);
      if (rc <= 0) break;  // 0.5 s of silence: the sender is done
      const int seq = f.data[0] | f.data[1] << 8;
      if (seq != received) ++out_of_order;
      const CanFrame expect = make(0x300 + static_cast<uint32_t>(seq % 16),
                                   seq % 4 == 3 ? static_cast<uint8_t>(kCanFlagFd | kCanFlagBrs) : 0,
                                   seq % 4 == 3 ? 64 : 8, static_cast<uint8_t>(seq));
      CanFrame f_check = f;
      f_check.data[0] = expect.data[0];
      f_check.data[1] = expect.data[1];
      if (!same(f_check, expect)) ++corrupt;
      if (f.timestamp_us < last_stamp_us) ++stamp_backwards;
      last_stamp_us = f.timestamp_us;
      if (logging) (void)log.write(f, f.timestamp_us);
      ++received;
    }
  });
  while (!ready.load()) std::this_thread::yield();
  const uint64_t start_us = g_clock.now_us();
  int would_block = 0;
  for (int seq = 0; seq < frames; ++seq) {
    CanFrame f = make(0x300 + static_cast<uint32_t>(seq % 16),
                      seq % 4 == 3 ? static_cast<uint8_t>(kCanFlagFd | kCanFlagBrs) : 0,
                      seq % 4 == 3 ? 64 : 8, static_cast<uint8_t>(seq));
    f.data[0] = static_cast<uint8_t>(seq);
    f.data[1] = static_cast<uint8_t>(seq >> 8);
    int rc;
    while ((rc = tx.send(f, g_clock.now_us())) == 0) {
      ++would_block;
      std::this_thread::yield();
    }
    if (rc < 0) {
      check(false, "burst send", strerror(tx.last_errno()));
      break;
    }
  }
  reader.join();
  const uint64_t elapsed_us = g_clock.now_us() - start_us;
  char detail[200];
  snprintf(detail, sizeof(detail), "%d/%d received, %d out of order, %d corrupt, kernel drops %u", received,
           frames, out_of_order, corrupt, rx.kernel_drops());
  check(received == frames && out_of_order == 0 && corrupt == 0 && rx.kernel_drops() == 0,
        "burst with nothing lost", detail);
  check(stamp_backwards == 0, "kernel timestamps never go backwards");
  printf("burst: %d frames (1 in 4 CAN FD 64 B) in %.1f ms = %.0f frames/s, %d tx retries\n", frames,
         elapsed_us / 1000.0, frames * 1e6 / (elapsed_us > 0 ? elapsed_us : 1), would_block);
  if (logging) {
    check(log.close() == xd::Status::kOk, "candump log closed without a write error");
    printf("candump log: %u lines in %s\n", log.lines(), log_path);
  }
}

void test_vehicle_link(const char* ifname) {
  SocketCanTransport planner_side, vehicle_side;
  if (!open_or_fail(planner_side, ifname, SocketCanConfig(), "open planner") ||
      !open_or_fail(vehicle_side, ifname, SocketCanConfig(), "open vehicle")) {
    return;
  }
  alignas(16) static uint8_t arena_bytes[1024];
  xd::Arena arena(arena_bytes, sizeof(arena_bytes));
  VehicleLink link;
  check(link.configure(&planner_side, VehicleLinkConfig(), &arena) == xd::Status::kOk, "link configure");
  can::Encoder encoder;
  CanFrame f;
  // Noise the kernel filter must keep away from the planner.
  const CanFrame noise = make(0x555, 0, 8, 9);
  for (int i = 0; i < 20; ++i) (void)vehicle_side.send(noise, g_clock.now_us());
  (void)encoder.encode(can::Message(can::VehicleState{12.5f, -3.0f, 0.5f, 0.0f}), &f);
  (void)vehicle_side.send(f, g_clock.now_us());
  (void)encoder.encode(can::Message(can::Heartbeat{can::kNodeVehicle, can::NodeState::kOperational, 0, 1}), &f);
  (void)vehicle_side.send(f, g_clock.now_us());
  const uint64_t deadline_us = g_clock.now_us() + 500000;
  VehicleStateSample sample;
  while (g_clock.now_us() < deadline_us) {
    (void)link.read(g_clock.now_us());
    if (link.latest_state(&sample) && link.stats().vehicle_heartbeats > 0) break;
  }
  check(link.latest_state(&sample) && sample.state.x_m > 12.49f && sample.state.x_m < 12.51f,
        "VehicleLink reads state over SocketCAN");
  check(link.health(g_clock.now_us()) == LinkHealth::kOk, "link health ok");
  check(link.stats().rx_frames == 2, "kernel filter kept 20 noise frames from the link");
  check(link.write_setpoint(can::Setpoint{1, 2, 0, 0}, g_clock.now_us()) == xd::Status::kOk, "setpoint sent");
  CanFrame got;
  can::Decoder decoder;
  can::Message msg;
  check(take(vehicle_side, &got) && decoder.decode(got, g_clock.now_us(), &msg) == can::DecodeResult::kAccepted &&
            msg.kind == can::MessageKind::kSetpoint,
        "vehicle decodes the setpoint");
}

}  // namespace

int main(int argc, char** argv) {
  const char* ifname = argc > 1 ? argv[1] : "vcan0";
  const int burst = argc > 2 ? atoi(argv[2]) : 1000;
  const char* log_path = argc > 3 ? argv[3] : nullptr;
  printf("socketcan selftest on %s\n", ifname);
  test_frames(ifname);
  test_burst(ifname, burst > 0 && burst <= 65535 ? burst : 1000, log_path);
  test_vehicle_link(ifname);
  printf("socketcan selftest: %d failure(s)\n", g_failures);
  return g_failures == 0 ? 0 : 1;
}
