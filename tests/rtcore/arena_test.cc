#include "xd/rtcore/arena.h"

#include <gtest/gtest.h>

namespace xd {
namespace {

TEST(Arena, PersistentAllocationsAreAlignedAndDisjoint) {
  alignas(64) uint8_t buffer[256];
  Arena arena(buffer + 1, sizeof(buffer) - 1);  // deliberately misaligned buffer
  void* a = nullptr;
  void* b = nullptr;
  ASSERT_EQ(arena.allocate_persistent(10, 16, &a), Status::kOk);
  ASSERT_EQ(arena.allocate_persistent(8, 8, &b), Status::kOk);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(a) % 16, 0u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(b) % 8, 0u);
  EXPECT_GE(static_cast<uint8_t*>(b), static_cast<uint8_t*>(a) + 10);
}

TEST(Arena, ScratchComesFromTheTopAndReleasesLifo) {
  alignas(16) uint8_t buffer[128];
  Arena arena(buffer, sizeof(buffer));
  void* p = nullptr;
  ASSERT_EQ(arena.allocate_persistent(32, 16, &p), Status::kOk);
  const ScratchMark mark = arena.scratch_mark();
  void* s = nullptr;
  ASSERT_EQ(arena.allocate_scratch(40, 8, &s), Status::kOk);
  EXPECT_GE(static_cast<uint8_t*>(s), buffer + 32);
  EXPECT_LE(static_cast<uint8_t*>(s) + 40, buffer + sizeof(buffer));
  EXPECT_EQ(arena.scratch_used_bytes(), 40u);
  arena.release_scratch(mark);
  EXPECT_EQ(arena.scratch_used_bytes(), 0u);
  EXPECT_EQ(arena.high_water_bytes(), 72u);
}

TEST(Arena, FullArenaReportsByteCountsAndNeverHandsOutMemory) {
  alignas(16) uint8_t buffer[100];
  Arena arena(buffer, sizeof(buffer));
  void* p = nullptr;
  ASSERT_EQ(arena.allocate_persistent(64, 16, &p), Status::kOk);
  void* q = reinterpret_cast<void*>(0x1);
  EXPECT_EQ(arena.allocate_persistent(64, 16, &q), Status::kArenaFull);
  EXPECT_EQ(q, reinterpret_cast<void*>(0x1));  // untouched on failure
  const ArenaShortfall shortfall = arena.last_shortfall();
  EXPECT_EQ(shortfall.requested_bytes, 64u);
  EXPECT_EQ(shortfall.available_bytes, 36u);
  EXPECT_EQ(shortfall.missing_bytes(), 28u);
  EXPECT_EQ(arena.allocate_scratch(37, 1, &q), Status::kArenaFull);
  EXPECT_EQ(arena.last_shortfall().available_bytes, 36u);
}

TEST(Arena, SealRefusesPersistentButKeepsScratch) {
  alignas(16) uint8_t buffer[64];
  Arena arena(buffer, sizeof(buffer));
  arena.seal();
  void* p = nullptr;
  EXPECT_EQ(arena.allocate_persistent(4, 4, &p), Status::kArenaSealed);
  EXPECT_EQ(arena.allocate_scratch(4, 4, &p), Status::kOk);
}

TEST(Arena, RejectsBadAlignmentAndOverflowingCounts) {
  alignas(16) uint8_t buffer[64];
  Arena arena(buffer, sizeof(buffer));
  void* p = nullptr;
  EXPECT_EQ(arena.allocate_persistent(4, 3, &p), Status::kInvalidArgument);
  EXPECT_EQ(arena.allocate_persistent(4, 0, &p), Status::kInvalidArgument);
  EXPECT_EQ(arena.allocate_persistent(4, 8, nullptr), Status::kInvalidArgument);
  Span<uint64_t> huge;
  EXPECT_EQ(arena.persistent_array<uint64_t>(SIZE_MAX / 4, &huge), Status::kArenaFull);
  EXPECT_EQ(arena.allocate_persistent(SIZE_MAX, 16, &p), Status::kArenaFull);
  EXPECT_EQ(arena.persistent_used_bytes(), 0u);
}

TEST(Arena, NullBufferIsAnEmptyArena) {
  Arena arena(nullptr, 1024);
  void* p = nullptr;
  EXPECT_EQ(arena.capacity_bytes(), 0u);
  EXPECT_EQ(arena.allocate_persistent(1, 1, &p), Status::kArenaFull);
}

}  // namespace
}  // namespace xd
