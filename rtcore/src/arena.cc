#include "xd/rtcore/arena.h"

namespace xd {
namespace {

bool is_power_of_two(size_t x) { return x != 0 && (x & (x - 1)) == 0; }
constexpr size_t kMaxAlign = 4096;

}  // namespace

Arena::Arena(void* buffer, size_t size_bytes)
    : base_(static_cast<uint8_t*>(buffer)), size_(buffer == nullptr ? 0 : size_bytes), top_(size_) {}

Status Arena::allocate_persistent(size_t bytes, size_t align, void** out) {
  if (out == nullptr || !is_power_of_two(align) || align > kMaxAlign) return Status::kInvalidArgument;
  if (sealed_) return Status::kArenaSealed;
  // Align the absolute address, not the offset: the caller's buffer may be unaligned.
  const uintptr_t address = reinterpret_cast<uintptr_t>(base_) + bottom_;
  const size_t padding = (align - (address & (align - 1))) & (align - 1);
  const size_t available = top_ - bottom_;
  if (padding > available || bytes > available - padding) {
    shortfall_ = ArenaShortfall{bytes > SIZE_MAX - padding ? SIZE_MAX : bytes + padding, available};
    return Status::kArenaFull;
  }
  *out = base_ + bottom_ + padding;
  bottom_ += padding + bytes;
  note_usage();
  return Status::kOk;
}

Status Arena::allocate_scratch(size_t bytes, size_t align, void** out) {
  if (out == nullptr || !is_power_of_two(align) || align > kMaxAlign) return Status::kInvalidArgument;
  const size_t available = top_ - bottom_;
  if (bytes > available) {
    shortfall_ = ArenaShortfall{bytes, available};
    return Status::kArenaFull;
  }
  const uintptr_t address = reinterpret_cast<uintptr_t>(base_) + (top_ - bytes);
  const size_t padding = static_cast<size_t>(address & (align - 1));
  if (padding > available - bytes) {
    shortfall_ = ArenaShortfall{bytes + padding, available};
    return Status::kArenaFull;
  }
  top_ -= bytes + padding;
  *out = base_ + top_;
  note_usage();
  return Status::kOk;
}

void Arena::release_scratch(ScratchMark mark) {
  if (mark.top >= top_ && mark.top <= size_) top_ = mark.top;
}

Status Arena::fail_overflow() {
  shortfall_ = ArenaShortfall{SIZE_MAX, top_ - bottom_};
  return Status::kArenaFull;
}

void Arena::note_usage() {
  const size_t used = bottom_ + (size_ - top_);
  if (used > high_water_) high_water_ = used;
}

}  // namespace xd
