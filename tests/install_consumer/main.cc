// Links against the installed xd::rtcore and uses it the way firmware does.
#include <stdio.h>

#include "xd/rtcore/arena.h"
#include "xd/rtcore/hash.h"

int main() {
  alignas(16) static unsigned char buffer[256];
  xd::Arena arena(buffer, sizeof(buffer));
  void* p = nullptr;
  if (arena.allocate_persistent(128, 16, &p) != xd::Status::kOk) return 1;
  arena.seal();
  if (arena.allocate_persistent(1, 1, &p) != xd::Status::kArenaSealed) return 2;
  if (xd::crc32("123456789", 9) != 0xCBF43926u) return 3;
  puts("consumer ok");
  return 0;
}
