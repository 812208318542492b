/* The xdiffuser firmware for the Cortex-M7 (QEMU mps2-an500): plans the five OGBench tasks of
 * the embedded pack through the C API, exactly as the host C example does, and prints each
 * plan's outcome and hash, the per-stage instruction counts, the denoise stage split by the
 * stage profile and the arena use over semihosting. Exit code 0 when every task planned.
 *
 *   xd-denoise task=<n> unit=instructions layers=<n> requantize=<n> elementwise=<n> sampler=<n>
 *              macs=<n> mac_per_instruction_layers=<x.xxx> mac_per_instruction_denoise=<x.xxx>
 *
 * layers: the denoiser's multiply-accumulate loops; requantize: their per-output requantization
 * (split out by the DSP kernel on packed weights, else inside layers); elementwise: quantize,
 * dequantize, residual adds, skip copies; sampler: the rest of the denoise stage (network input
 * rows, guidance mix, DDIM update, waypoint guidance). */
#include <stdint.h>

#include "instruction_clock.h"
#include "plan_tasks.h"
#include "semihosting.h"
#include "xd/rtcore/stage_profile.h"

extern const unsigned char xd_embedded_pack[];
extern const unsigned char xd_embedded_pack_end[];

#ifndef XD_ARENA_BYTES
#define XD_ARENA_BYTES (8u << 20)
#endif
#ifndef XD_PACK_WEIGHTS
#define XD_PACK_WEIGHTS 1
#endif
static unsigned char g_arena[XD_ARENA_BYTES] __attribute__((section(".arena"), aligned(16)));

static void write_line(const char* line) {
  xd_semihost_write0(line);
  xd_semihost_write0("\n");
}

static void field(char* line, size_t size, size_t* pos, const char* name, unsigned long long value) {
  xd_append_text(line, size, pos, name);
  xd_append_u64(line, size, pos, value);
}

/* value / 1000 with three decimals */
static void field_milli(char* line, size_t size, size_t* pos, const char* name, unsigned long long milli) {
  field(line, size, pos, name, milli / 1000u);
  xd_append_text(line, size, pos, ".");
  if (milli % 1000u < 100u) xd_append_text(line, size, pos, "0");
  if (milli % 1000u < 10u) xd_append_text(line, size, pos, "0");
  xd_append_u64(line, size, pos, milli % 1000u);
}

static void denoise_split(const xd_task_run* run, int task, const xd_plan_result* result) {
  xd_stage_profile_totals p;
  char line[320];
  size_t pos = 0;
  unsigned long long inside, sampler, layers;
  (void)run;
  if (result == NULL) {
    xd_stage_profile_reset();
    return;
  }
  xd_stage_profile_read(&p);
  layers = p.ticks[XD_PROFILE_LAYERS] + p.ticks[XD_PROFILE_REQUANTIZE];
  inside = layers + p.ticks[XD_PROFILE_ELEMENTWISE];
  sampler = result->stats.denoise_us > inside ? result->stats.denoise_us - inside : 0;
  field(line, sizeof(line), &pos, "xd-denoise task=", (unsigned long long)task);
  xd_append_text(line, sizeof(line), &pos, " unit=instructions");
  field(line, sizeof(line), &pos, " layers=", p.ticks[XD_PROFILE_LAYERS]);
  field(line, sizeof(line), &pos, " requantize=", p.ticks[XD_PROFILE_REQUANTIZE]);
  field(line, sizeof(line), &pos, " elementwise=", p.ticks[XD_PROFILE_ELEMENTWISE]);
  field(line, sizeof(line), &pos, " sampler=", sampler);
  field(line, sizeof(line), &pos, " macs=", p.macs);
  field_milli(line, sizeof(line), &pos, " mac_per_instruction_layers=", layers != 0 ? p.macs * 1000u / layers : 0);
  field_milli(line, sizeof(line), &pos, " mac_per_instruction_denoise=",
              result->stats.denoise_us != 0 ? p.macs * 1000u / result->stats.denoise_us : 0);
  write_line(line);
}

int main(void) {
  xd_task_run run = {0};
  xd_instruction_clock_start();
  run.pack = xd_embedded_pack;
  run.pack_bytes = (size_t)(xd_embedded_pack_end - xd_embedded_pack);
  run.arena = g_arena;
  run.arena_bytes = sizeof(g_arena);
  run.clock = xd_instruction_clock_now;
  run.clock_context = 0;
  run.clock_unit = "instructions";
  run.write_line = write_line;
  run.plan_hook = denoise_split;
  run.pack_weights = XD_PACK_WEIGHTS;
  xd_stage_profile_enable(xd_instruction_clock_now, 0);
  xd_semihost_write0("xd-firmware cortex-m7 mps2-an500\n");
  return xd_plan_ogbench_tasks(&run);
}
