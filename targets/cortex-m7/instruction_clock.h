/* A deterministic "clock" for timing checks: instructions executed, read from the CMSDK APB
 * timer 0 of the MPS2 (25 MHz, 40 ns a tick) while QEMU runs with -icount shift=6, where every
 * instruction advances virtual time by exactly 64 ns. Then ticks = floor(1.6 * instructions)
 * and instructions = floor(ticks * 5 / 8) exactly; the count repeats bit for bit run to run.
 * On real hardware use the DWT cycle counter instead (QEMU does not model it). */
#ifndef XD_CORTEX_M7_INSTRUCTION_CLOCK_H
#define XD_CORTEX_M7_INSTRUCTION_CLOCK_H

#include <stdint.h>

#define XD_ICOUNT_SHIFT 6

#ifdef __cplusplus
extern "C" {
#endif

void xd_instruction_clock_start(void);
/* Instructions since start (64-bit: the 32-bit timer's wraps are accumulated on each read;
 * read at least once per 2^32 ticks = 2.7e9 instructions). context is unused. */
uint64_t xd_instruction_clock_now(void* context);

#ifdef __cplusplus
}
#endif

#endif
