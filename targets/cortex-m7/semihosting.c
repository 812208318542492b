#include "semihosting.h"

#include <stdint.h>

enum { kSysWrite0 = 0x04, kSysExitExtended = 0x20, kApplicationExit = 0x20026 };

static uintptr_t semihost_call(uintptr_t op, const void* arg) {
  register uintptr_t r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void xd_semihost_write0(const char* text) { (void)semihost_call(kSysWrite0, text); }

void xd_semihost_exit(int code) {
  const uintptr_t block[2] = {kApplicationExit, (uintptr_t)code};
  (void)semihost_call(kSysExitExtended, block);
  for (;;) {
  }
}
