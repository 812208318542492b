#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <time.h>

namespace xd::targets {
namespace {
volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

bool parse_xy(const char* text, float* x, float* y) {
  if (text == nullptr) return false;
  char* end = nullptr;
  errno = 0;
  const float a = strtof(text, &end);
  if (errno != 0 || end == text || *end != ',') return false;
  const char* second = end + 1;
  const float b = strtof(second, &end);
  if (errno != 0 || end == second || *end != '\0' || !isfinite(a) || !isfinite(b)) return false;
  *x = a;
  *y = b;
  return true;
}

void install_stop_handlers() {
  struct sigaction sa = {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop != 0; }

void sleep_us(uint64_t duration_us) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(duration_us / 1000000u);
  ts.tv_nsec = static_cast<long>((duration_us % 1000000u) * 1000u);
  nanosleep(&ts, nullptr);
}

uint64_t run_loop(const Clock& clock, uint64_t loop_ms, uint64_t run_for_s, void (*step)(void*),
                  void* context) {
  install_stop_handlers();
  const uint64_t start_us = clock.now_us();
  uint64_t last_step_us = start_us, max_loop_gap_us = 0;
  while (!stop_requested()) {
    const uint64_t now = clock.now_us();
    if (run_for_s > 0 && now - start_us >= run_for_s * 1000000u) break;
    if (now - last_step_us > max_loop_gap_us) max_loop_gap_us = now - last_step_us;
    last_step_us = now;
    step(context);
    sleep_us(loop_ms * 1000);
  }
  return max_loop_gap_us;
}

}  // namespace xd::targets
