/* Stage profile: where the denoiser's time goes, for timing builds (the Cortex-M7 firmware
 * under QEMU -icount, whose clock counts instructions). Off until a clock is set; when off
 * every probe is one load and one branch. The counters are process-global and not
 * thread-safe: enable it only in a single-threaded timing program. C and C++.
 *
 *   xd_stage_profile_enable(clock, ctx);   the clock: any monotonic counter (instructions, us)
 *   ... xd_stage_profile_reset(); plan ...; xd_stage_profile_read(&totals);
 *
 * What is attributed (by the int8 network executor and the kernels that opt in; every tick
 * goes to one stage only):
 *   layers       the fully connected layers' multiply-accumulate loops
 *   requantize   the per-output requantization of those layers (bias, multiplier, clamp)
 *   elementwise  quantize / dequantize at the network edges, residual adds, skip copies
 *   macs         multiply-adds of the layers (batch x in x out), not a time */
#ifndef XD_RTCORE_STAGE_PROFILE_H
#define XD_RTCORE_STAGE_PROFILE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum xd_profile_stage {
  XD_PROFILE_LAYERS = 0,
  XD_PROFILE_REQUANTIZE = 1,
  XD_PROFILE_ELEMENTWISE = 2,
  XD_PROFILE_STAGE_COUNT = 3
} xd_profile_stage;

typedef struct xd_stage_profile_totals {
  uint64_t ticks[XD_PROFILE_STAGE_COUNT]; /* in the clock's unit */
  uint64_t macs;
} xd_stage_profile_totals;

typedef uint64_t (*xd_profile_clock_fn)(void* context);

/* clock == NULL switches the profile off. Resets the totals. */
void xd_stage_profile_enable(xd_profile_clock_fn clock, void* context);
void xd_stage_profile_reset(void);
void xd_stage_profile_read(xd_stage_profile_totals* out);

/* The probes (used by rtcore/planners). begin returns a mark for end; both are no-ops when off. */
int xd_stage_profile_on(void);
uint64_t xd_stage_profile_begin(void);
void xd_stage_profile_end(xd_profile_stage stage, uint64_t mark);
void xd_stage_profile_add_macs(uint64_t macs);
/* The running total of one stage (0 when off): lets a caller exclude what a callee booked. */
uint64_t xd_stage_profile_ticks(xd_profile_stage stage);

#ifdef __cplusplus
}
#endif

#endif
