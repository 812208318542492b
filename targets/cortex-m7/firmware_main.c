/* The xdiffuser firmware for the Cortex-M7 (QEMU mps2-an500): plans the five OGBench tasks of
 * the embedded pack through the C API, exactly as the host C example does, and prints each
 * plan's outcome and hash, the per-stage instruction counts and the arena use over semihosting.
 * Exit code 0 when every task planned. */
#include <stdint.h>

#include "instruction_clock.h"
#include "plan_tasks.h"
#include "semihosting.h"

extern const unsigned char xd_embedded_pack[];
extern const unsigned char xd_embedded_pack_end[];

#ifndef XD_ARENA_BYTES
#define XD_ARENA_BYTES (8u << 20)
#endif
static unsigned char g_arena[XD_ARENA_BYTES] __attribute__((section(".arena"), aligned(16)));

static void write_line(const char* line) {
  xd_semihost_write0(line);
  xd_semihost_write0("\n");
}

int main(void) {
  xd_task_run run;
  xd_instruction_clock_start();
  run.pack = xd_embedded_pack;
  run.pack_bytes = (size_t)(xd_embedded_pack_end - xd_embedded_pack);
  run.arena = g_arena;
  run.arena_bytes = sizeof(g_arena);
  run.clock = xd_instruction_clock_now;
  run.clock_context = 0;
  run.clock_unit = "instructions";
  run.write_line = write_line;
  xd_semihost_write0("xd-firmware cortex-m7 mps2-an500\n");
  return xd_plan_ogbench_tasks(&run);
}
