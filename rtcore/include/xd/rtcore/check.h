// Always-on invariant checks. They stay in release builds: a capacity or bounds check that
// vanishes under NDEBUG is exactly the bug this project exists to avoid.
//
// XD_CHECK is for programming errors (an index past the end of a Span). Bad *input* never
// reaches it: input is validated and rejected with a Status first.
#pragma once

namespace xd {

// Called when an XD_CHECK fails. Never returns. The default traps (__builtin_trap); a
// firmware integration can replace it by defining its own xd_panic (the default is weak).
[[noreturn]] void panic(const char* file, int line, const char* what);

}  // namespace xd

#define XD_CHECK(cond) \
  ((cond) ? static_cast<void>(0) : ::xd::panic(__FILE__, __LINE__, #cond))
