// Small command-line helpers shared by xdiffuserd and xd_vehicle_sim: strict number parsing
// (the whole argument must be a number in range) and a stop flag set by SIGINT/SIGTERM.
#pragma once
#include <stdint.h>

namespace xd::targets {

bool parse_u64(const char* text, uint64_t min, uint64_t max, uint64_t* out);
bool parse_float(const char* text, float min, float max, float* out);
bool parse_xy(const char* text, float* x, float* y);  // "x,y"

// Installs SIGINT/SIGTERM handlers that set the flag returned by stop_requested().
void install_stop_handlers();
bool stop_requested();

// Sleeps for duration_us (interrupted early by a signal).
void sleep_us(uint64_t duration_us);

}  // namespace xd::targets
