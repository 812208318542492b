// Arena: the one memory source of a real-time component.
//
// The caller owns an aligned buffer and hands it over at init (TFLM style). Persistent
// allocations grow up from the bottom; per-call scratch grows down from the top. After seal(),
// persistent allocation is refused with kArenaSealed, while scratch stays available and is
// released in LIFO order with a ScratchMark. The arena never touches the heap: when a request
// does not fit it returns kArenaFull and records the requested and available byte counts.
//
// Cost: every call is O(1). Not thread-safe: one arena per component instance.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd {

// What the last refused request asked for. missing_bytes() = requested - available.
struct ArenaShortfall {
  size_t requested_bytes = 0;  // including alignment padding
  size_t available_bytes = 0;
  size_t missing_bytes() const { return requested_bytes - available_bytes; }
};

// Opaque position of the scratch end, for releasing scratch in LIFO order.
struct ScratchMark {
  size_t top = 0;
};

class Arena {
 public:
  // buffer: caller-owned, must outlive the arena; any alignment (allocations align themselves).
  Arena(void* buffer, size_t size_bytes);
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  // align must be a power of two <= 4096. *out is set only on kOk.
  // Errors: kInvalidArgument (bad align, null out), kArenaSealed, kArenaFull.
  Status allocate_persistent(size_t bytes, size_t align, void** out);
  // Scratch is allowed before and after seal(). Errors: kInvalidArgument, kArenaFull.
  Status allocate_scratch(size_t bytes, size_t align, void** out);

  // Typed helpers: an uninitialised array of count T, aligned for T.
  template <typename T>
  Status persistent_array(size_t count, Span<T>* out) {
    if (count > SIZE_MAX / sizeof(T)) return fail_overflow();
    void* p = nullptr;
    XD_RETURN_IF_ERROR(allocate_persistent(count * sizeof(T), alignof(T), &p));
    *out = Span<T>(static_cast<T*>(p), count);
    return Status::kOk;
  }
  template <typename T>
  Status scratch_array(size_t count, Span<T>* out) {
    if (count > SIZE_MAX / sizeof(T)) return fail_overflow();
    void* p = nullptr;
    XD_RETURN_IF_ERROR(allocate_scratch(count * sizeof(T), alignof(T), &p));
    *out = Span<T>(static_cast<T*>(p), count);
    return Status::kOk;
  }

  ScratchMark scratch_mark() const { return ScratchMark{top_}; }
  // Releases every scratch allocation made after `mark`. A mark from the future is ignored.
  void release_scratch(ScratchMark mark);
  void release_all_scratch() { top_ = size_; }

  // Ends the init phase: from now on persistent allocation returns kArenaSealed.
  void seal() { sealed_ = true; }
  bool sealed() const { return sealed_; }

  size_t capacity_bytes() const { return size_; }
  size_t persistent_used_bytes() const { return bottom_; }
  size_t scratch_used_bytes() const { return size_ - top_; }
  size_t available_bytes() const { return top_ - bottom_; }
  // The most bytes ever in use at once (persistent + scratch), for sizing the buffer.
  size_t high_water_bytes() const { return high_water_; }
  ArenaShortfall last_shortfall() const { return shortfall_; }

 private:
  Status fail_overflow();
  void note_usage();

  uint8_t* base_;
  size_t size_;
  size_t bottom_ = 0;  // offset of the first free byte above persistent data
  size_t top_;         // offset of the lowest scratch byte
  size_t high_water_ = 0;
  bool sealed_ = false;
  ArenaShortfall shortfall_;
};

// Arena sizing by a measuring dry run, instead of a hand formula with padding: runs
// configure(Arena&) on `work` (its address a multiple of kArenaSizingAlign; work_bytes are used
// down to such a multiple) and sets *bytes to the most the arena held at once, rounded up to a
// multiple of kArenaSizingAlign. Alignment padding depends on the buffer's address and, for
// scratch (which grows down), on its end: a buffer of *bytes at an address so aligned has both
// where the dry run had them, so it holds the same allocations. The component configured in
// `work` is a throwaway (it points there). A component whose later calls take nothing from the
// arena (every planner here: plan() uses what configure took) then needs exactly *bytes. No
// heap: on a target the work buffer can be the arena itself, before the real configure.
// Errors: kInvalidArgument (null, misaligned work), configure's own (kArenaFull, with
// *shortfall, when work is too small; hal/arena_sizing.h grows it on the host).
constexpr size_t kArenaSizingAlign = 16;
template <typename Configure>
Status measure_arena_bytes(void* work, size_t work_bytes, Configure&& configure, size_t* bytes,
                           ArenaShortfall* shortfall = nullptr) {
  if (work == nullptr || bytes == nullptr || reinterpret_cast<uintptr_t>(work) % kArenaSizingAlign != 0) {
    return Status::kInvalidArgument;
  }
  Arena arena(work, work_bytes / kArenaSizingAlign * kArenaSizingAlign);
  const Status s = configure(arena);
  if (shortfall != nullptr) *shortfall = arena.last_shortfall();
  if (s != Status::kOk) return s;
  *bytes = (arena.high_water_bytes() + kArenaSizingAlign - 1) / kArenaSizingAlign * kArenaSizingAlign;
  return Status::kOk;
}

}  // namespace xd
