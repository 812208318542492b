/* xd_plan_tasks: the C API from plain C on the host. Reads a planner pack, plans the five
 * OGBench tasks of its maze (fixed starts and goals, seed = task number) with the onboard
 * int8 xdiffuser, and prints one "xd-plan" line (outcome, plan hash) per task, the stage
 * times in microseconds and the arena use. No heap: the pack and the arena are static buffers.
 *
 *   xd_plan_tasks PACK.xdp
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdio.h>
#include <time.h>

#include "plan_tasks.h"

#define PACK_CAPACITY_BYTES (8u << 20)
#define ARENA_CAPACITY_BYTES (16u << 20)

static _Alignas(16) unsigned char g_pack[PACK_CAPACITY_BYTES];
static _Alignas(16) unsigned char g_arena[ARENA_CAPACITY_BYTES];

static uint64_t monotonic_us(void* context) {
  struct timespec ts;
  (void)context;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static void write_line(const char* line) { printf("%s\n", line); }

int main(int argc, char** argv) {
  FILE* f;
  size_t size;
  xd_task_run run = {0};
  if (argc != 2) {
    fprintf(stderr, "usage: xd_plan_tasks PACK.xdp\n");
    return 2;
  }
  f = fopen(argv[1], "rb");
  if (f == NULL) {
    fprintf(stderr, "xd_plan_tasks: cannot open %s\n", argv[1]);
    return 1;
  }
  size = fread(g_pack, 1, sizeof(g_pack), f);
  if (size == sizeof(g_pack) && fgetc(f) != EOF) {
    fprintf(stderr, "xd_plan_tasks: %s is larger than %u bytes\n", argv[1], PACK_CAPACITY_BYTES);
    fclose(f);
    return 1;
  }
  fclose(f);
  run.pack = g_pack;
  run.pack_bytes = size;
  run.arena = g_arena;
  run.arena_bytes = sizeof(g_arena);
  run.clock = monotonic_us;
  run.clock_context = NULL;
  run.clock_unit = "us";
  run.write_line = write_line;
  run.batch_segments = 1; /* memory is not scarce here: each weight row loaded once per DDIM step */
  return xd_plan_ogbench_tasks(&run);
}
