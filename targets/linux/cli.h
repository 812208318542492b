// Small helpers shared by xdiffuserd and xd_vehicle_sim (their flags are CLI11: host/include/xd/host/cli.h):
// an "x,y" pair and an "x,y,z" triple, a stop flag set by SIGINT/SIGTERM, a sleep.
#pragma once
#include <stdint.h>

#include "xd/rtcore/clock.h"

namespace xd::targets {

bool parse_xy(const char* text, float* x, float* y);  // "x,y"
bool parse_xyz(const char* text, float* x, float* y, float* z);  // "x,y,z"

// Installs SIGINT/SIGTERM handlers that set the flag returned by stop_requested().
void install_stop_handlers();
bool stop_requested();

// Sleeps for duration_us (interrupted early by a signal).
void sleep_us(uint64_t duration_us);

// The daemon's real-time loop: installs the stop handlers, then calls step(context) and sleeps
// loop_ms, until SIGINT/SIGTERM or run_for_s seconds (0: no limit). Returns the longest gap
// between two steps, in us. No heap.
uint64_t run_loop(const Clock& clock, uint64_t loop_ms, uint64_t run_for_s, void (*step)(void*),
                  void* context);

}  // namespace xd::targets
