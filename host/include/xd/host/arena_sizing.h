// Host side: an arena's size from measuring dry runs (xd::measure_arena_bytes), with no formula.
// configure runs into a heap work buffer that grows by at least the reported shortfall until
// configure fits; the high-water mark of that run is the size. Host only (heap, before any
// real-time call). Cost: a few configure calls (each grows the buffer to at least twice).
#pragma once
#include <stddef.h>

#include <cstddef>
#include <memory>

#include "xd/rtcore/arena.h"

namespace xd::host {

// configure: Status(Arena&), configuring a throwaway component. Errors: configure's own, and
// kArenaFull when max_bytes do not suffice.
template <typename Configure>
Status dry_run_arena_bytes(Configure&& configure, size_t* bytes, size_t max_bytes = size_t{1} << 32) {
  static_assert(alignof(std::max_align_t) % kArenaSizingAlign == 0, "new[] must align the work buffer");
  size_t work_bytes = 64 * 1024;
  for (;;) {
    std::unique_ptr<std::max_align_t[]> work(new std::max_align_t[work_bytes / sizeof(std::max_align_t) + 1]);
    ArenaShortfall shortfall;
    const Status s = measure_arena_bytes(work.get(), work_bytes, configure, bytes, &shortfall);
    if (s != Status::kArenaFull) return s;
    if (work_bytes >= max_bytes) return Status::kArenaFull;
    const size_t grown =
        work_bytes + (shortfall.missing_bytes() > work_bytes ? shortfall.missing_bytes() : work_bytes);
    work_bytes = grown < max_bytes ? grown : max_bytes;
  }
}

}  // namespace xd::host
