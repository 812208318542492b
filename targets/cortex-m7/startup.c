/* Reset and fault handling for the Cortex-M7 firmware: the vector table, FPU enable (before
 * any float instruction), .data copy, .bss zeroing, C/C++ constructors, main, and exit over
 * semihosting with main's return code. Faults and xd_panic exit with distinct codes. */
#include <stdint.h>
#include <string.h>

#include "semihosting.h"

extern uint32_t __stack_top;
extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end;
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);
void xd_reset_handler(void);

enum { kExitHardFault = 90, kExitPanic = 91, kExitPureVirtual = 92 };

static void fault_handler(void) {
  xd_semihost_write0("xd-error hard fault\n");
  xd_semihost_exit(kExitHardFault);
}

/* Replaces rtcore's weak default (a trap) with a message and a distinct exit code. */
void xd_panic(const char* file, int line, const char* what) {
  (void)line;
  xd_semihost_write0("xd-error XD_CHECK failed: ");
  xd_semihost_write0(what);
  xd_semihost_write0(" at ");
  xd_semihost_write0(file);
  xd_semihost_write0("\n");
  xd_semihost_exit(kExitPanic);
}

/* A pure virtual call is a bug; libsupc++'s version would pull in std::terminate and abort. */
void __cxa_pure_virtual(void) {
  xd_semihost_write0("xd-error pure virtual call\n");
  xd_semihost_exit(kExitPureVirtual);
}

typedef void (*vector_fn)(void);
/* Initial SP, reset, NMI, HardFault, MemManage, BusFault, UsageFault. */
__attribute__((section(".vectors"), used)) static const vector_fn kVectors[7] = {
    (vector_fn)(uintptr_t)&__stack_top,
    xd_reset_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler};

void xd_reset_handler(void) {
  /* CPACR: full access to CP10/CP11 (the FPU), then a barrier before the first VFP use. */
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= (0xFu << 20);
  __asm volatile("dsb\n isb" ::: "memory");
  memcpy(&__data_start, &__data_load, (size_t)((uint8_t*)&__data_end - (uint8_t*)&__data_start));
  memset(&__bss_start, 0, (size_t)((uint8_t*)&__bss_end - (uint8_t*)&__bss_start));
  for (void (**ctor)(void) = __init_array_start; ctor != __init_array_end; ++ctor) (*ctor)();
  xd_semihost_exit(main());
}
