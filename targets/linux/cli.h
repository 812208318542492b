// Small helpers shared by xdiffuserd and xd_vehicle_sim (their flags are CLI11: tools/cli/xd_cli.h):
// an "x,y" pair, a stop flag set by SIGINT/SIGTERM, a sleep.
#pragma once
#include <stdint.h>

namespace xd::targets {

bool parse_xy(const char* text, float* x, float* y);  // "x,y"

// Installs SIGINT/SIGTERM handlers that set the flag returned by stop_requested().
void install_stop_handlers();
bool stop_requested();

// Sleeps for duration_us (interrupted early by a signal).
void sleep_us(uint64_t duration_us);

}  // namespace xd::targets
