#include "instruction_clock.h"

/* CMSDK APB timer 0 on the MPS2 (0x40000000): a 32-bit down counter at PCLK. */
#define TIMER0_CTRL (*(volatile uint32_t*)0x40000000u)
#define TIMER0_VALUE (*(volatile uint32_t*)0x40000004u)
#define TIMER0_RELOAD (*(volatile uint32_t*)0x40000008u)

static uint32_t g_last_value;
static uint64_t g_ticks;

void xd_instruction_clock_start(void) {
  TIMER0_CTRL = 0;
  TIMER0_RELOAD = 0xffffffffu;
  TIMER0_VALUE = 0xffffffffu;
  TIMER0_CTRL = 1u; /* enable, no interrupt */
  g_last_value = TIMER0_VALUE;
  g_ticks = 0;
}

uint64_t xd_instruction_clock_now(void* context) {
  const uint32_t value = TIMER0_VALUE;
  (void)context;
  g_ticks += (uint32_t)(g_last_value - value); /* down counter; unsigned difference wraps right */
  g_last_value = value;
  /* 1 instruction = 2^6 ns, 1 tick = 40 ns: instructions = ticks * 40 / 64. */
  return g_ticks * 5u / 8u;
}
