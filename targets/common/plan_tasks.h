/* Plans the five OGBench tasks of a pack's maze through the C API and writes one line per
 * plan; shared by the host C example (targets/c_example) and the Cortex-M7 firmware
 * (targets/cortex-m7), so that both print the same lines for the same pack:
 *
 *   xd-sampler pack_version=<1|2> ddim_steps=<n> schedule=<uniform|fixed> guidance=<pair|folded>
 *       rows_per_step=<2|1>
 *   xd-plan env=<env> task=<1..5> outcome=<name> steps=<n> hash=<16 hex digits>
 *   xd-stages task=<n> unit=<unit> validate=<n> insert=<n> search=<n> waypoints=<n> denoise=<n> total=<n>
 *   xd-memory arena_bytes=<n> high_water_bytes=<n>
 *
 * The caller's plan_hook may print more lines after each plan (the firmware's xd-denoise).
 *
 * "xd-plan" lines are the bit-identity contract (packs/plan_hashes.tsv); "xd-stages" carry the
 * stage costs in the clock's unit (us on the host, instructions under QEMU -icount). */
#ifndef XD_TARGETS_PLAN_TASKS_H
#define XD_TARGETS_PLAN_TASKS_H

#include <stddef.h>

#include "xd/c/xdiffuser.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef void (*xd_write_line_fn)(const char* line);
struct xd_task_run;
/* Called just before (result == NULL) and just after each plan, e.g. to print more figures. */
typedef void (*xd_plan_hook_fn)(const struct xd_task_run* run, int task, const xd_plan_result* result);

typedef struct xd_task_run {
  const void* pack;
  size_t pack_bytes;
  void* arena; /* caller buffer for the planner */
  size_t arena_bytes;
  xd_now_us_fn clock; /* nullable */
  void* clock_context;
  const char* clock_unit; /* printed in xd-stages lines, e.g. "us" */
  xd_write_line_fn write_line;
  xd_plan_hook_fn plan_hook; /* nullable */
  /* Nonzero: the buffer beyond the planner's own need goes to the denoiser's packed weights
   * (xd_planner_config.packed_weight_bytes_max; nothing on x86). */
  int pack_weights;
  /* Nonzero: one denoiser call per DDIM step for all K segments (xd_planner_config.
   * batch_segments: the same plans, ~100 KB more arena; the x86 example, not the firmware). */
  int batch_segments;
} xd_task_run;

/* Returns 0 when every task planned (any outcome), else a non-zero code after printing an
 * "xd-error" line. */
int xd_plan_ogbench_tasks(const xd_task_run* run);

/* Appends decimal / 16-digit hex text to buf at *pos (bounded by size); no libc formatting,
 * so that the firmware needs no printf. */
void xd_append_text(char* buf, size_t size, size_t* pos, const char* text);
void xd_append_u64(char* buf, size_t size, size_t* pos, unsigned long long value);
void xd_append_hex64(char* buf, size_t size, size_t* pos, unsigned long long value);

#ifdef __cplusplus
}
#endif

#endif
