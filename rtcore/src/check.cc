#include "xd/rtcore/check.h"

// The default panic handler. Weak, so that a firmware image can provide its own (log over a
// debug channel, command a safe stop, reset) without touching this library.
extern "C" __attribute__((weak, noreturn)) void xd_panic(const char* file, int line, const char* what) {
  (void)file;
  (void)line;
  (void)what;
  __builtin_trap();
}

namespace xd {

[[noreturn]] void panic(const char* file, int line, const char* what) {
  xd_panic(file, line, what);
}

}  // namespace xd
