#include <gtest/gtest.h>

#include "xd/rtcore/arena.h"
#include "xd/rtcore/bounded_vector.h"
#include "xd/rtcore/indexed_min_heap.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/ring_buffer.h"
#include "xd/rtcore/span.h"

namespace xd {
namespace {

TEST(Span, SubspanAndBounds) {
  int data[5] = {1, 2, 3, 4, 5};
  Span<int> s(data);
  EXPECT_EQ(s.size(), 5u);
  EXPECT_EQ(s.subspan(1, 3)[2], 4);
  Span<const int> c = s;
  EXPECT_EQ(c[4], 5);
}

TEST(SpanDeathTest, IndexPastEndTrapsInEveryBuildType) {
  int data[2] = {0, 0};
  Span<int> s(data);
  EXPECT_DEATH((void)s[2], "");
  EXPECT_DEATH((void)s.subspan(1, 2), "");
}

TEST(BoundedVector, FullVectorRefusesAndKeepsContents) {
  FixedVector<int, 3> v;
  EXPECT_EQ(v.push_back(1), Status::kOk);
  EXPECT_EQ(v.push_back(2), Status::kOk);
  EXPECT_EQ(v.push_back(3), Status::kOk);
  EXPECT_EQ(v.push_back(4), Status::kCapacityExceeded);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[2], 3);
  int out = 0;
  EXPECT_EQ(v.pop_back(&out), Status::kOk);
  EXPECT_EQ(out, 3);
  EXPECT_EQ(v.resize(4), Status::kCapacityExceeded);
  EXPECT_EQ(v.size(), 2u);
  const int too_many[4] = {1, 2, 3, 4};
  EXPECT_EQ(v.assign(Span<const int>(too_many)), Status::kCapacityExceeded);
  EXPECT_EQ(v.size(), 2u);
  v.clear();
  EXPECT_EQ(v.pop_back(), Status::kEmpty);
}

TEST(BoundedVector, CopyOfFixedVectorOwnsItsOwnStorage) {
  FixedVector<int, 4> a;
  ASSERT_EQ(a.push_back(7), Status::kOk);
  FixedVector<int, 4> b = a;
  b[0] = 9;
  EXPECT_EQ(a[0], 7);
  EXPECT_EQ(b[0], 9);
}

TEST(BoundedVector, OverArenaStorage) {
  alignas(16) uint8_t buffer[256];
  Arena arena(buffer, sizeof(buffer));
  Span<uint32_t> storage;
  ASSERT_EQ(arena.persistent_array(8, &storage), Status::kOk);
  BoundedVector<uint32_t> v(storage);
  for (uint32_t i = 0; i < 8; ++i) ASSERT_EQ(v.push_back(i), Status::kOk);
  EXPECT_EQ(v.push_back(8), Status::kCapacityExceeded);
}

TEST(BoundedVectorDeathTest, IndexPastSizeTraps) {
  FixedVector<int, 4> v;
  ASSERT_EQ(v.push_back(1), Status::kOk);
  EXPECT_DEATH((void)v[1], "");
}

TEST(RingBuffer, FifoOrderWrapAndFull) {
  FixedRing<int, 3> r;
  EXPECT_EQ(r.pop(), Status::kEmpty);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(r.push(i), Status::kOk);
  EXPECT_EQ(r.push(3), Status::kCapacityExceeded);
  int out = -1;
  ASSERT_EQ(r.pop(&out), Status::kOk);
  EXPECT_EQ(out, 0);
  ASSERT_EQ(r.push(3), Status::kOk);  // wraps
  EXPECT_EQ(r[0], 1);
  EXPECT_EQ(r[2], 3);
  EXPECT_TRUE(r.push_overwrite(4));  // drops 1
  EXPECT_EQ(r.front(), 2);
  EXPECT_EQ(r.back(), 4);
  EXPECT_EQ(r.size(), 3u);
}

class HeapTest : public ::testing::Test {
 protected:
  alignas(16) uint8_t buffer_[4096];
  Arena arena_{buffer_, sizeof(buffer_)};
};

TEST_F(HeapTest, PopsInKeyOrderWithDecreaseKey) {
  IndexedMinHeap<float> heap;
  ASSERT_EQ(heap.configure(arena_, 8), Status::kOk);
  ASSERT_EQ(heap.push(3, 5.0f), Status::kOk);
  ASSERT_EQ(heap.push(1, 2.0f), Status::kOk);
  ASSERT_EQ(heap.push(6, 9.0f), Status::kOk);
  ASSERT_EQ(heap.decrease_key(6, 1.0f), Status::kOk);
  EXPECT_EQ(heap.decrease_key(3, 7.0f), Status::kInvalidArgument);  // not a decrease
  uint32_t id = 0;
  float key = 0;
  ASSERT_EQ(heap.pop_min(&id, &key), Status::kOk);
  EXPECT_EQ(id, 6u);
  EXPECT_EQ(key, 1.0f);
  ASSERT_EQ(heap.pop_min(&id, &key), Status::kOk);
  EXPECT_EQ(id, 1u);
  ASSERT_EQ(heap.pop_min(&id, &key), Status::kOk);
  EXPECT_EQ(id, 3u);
  EXPECT_EQ(heap.pop_min(&id, &key), Status::kEmpty);
}

TEST_F(HeapTest, RejectsBadIdsAndDuplicates) {
  IndexedMinHeap<uint32_t> heap;
  ASSERT_EQ(heap.configure(arena_, 4), Status::kOk);
  EXPECT_EQ(heap.push(4, 1), Status::kOutOfRange);
  ASSERT_EQ(heap.push(2, 1), Status::kOk);
  EXPECT_EQ(heap.push(2, 0), Status::kInvalidArgument);
  EXPECT_EQ(heap.decrease_key(3, 0), Status::kNotFound);
  EXPECT_FALSE(heap.push_or_decrease(9, 0));
  EXPECT_TRUE(heap.push_or_decrease(2, 0));
  EXPECT_EQ(heap.key_of(2), 0u);
  heap.clear();
  EXPECT_FALSE(heap.contains(2));
  EXPECT_EQ(heap.push(2, 5), Status::kOk);
}

TEST_F(HeapTest, FullArenaFailsConfigure) {
  IndexedMinHeap<double> heap;
  EXPECT_EQ(heap.configure(arena_, 1000), Status::kArenaFull);
}

// Random operations against a brute-force model; ties break by id.
TEST_F(HeapTest, MatchesBruteForceUnderRandomOperations) {
  constexpr uint32_t kIds = 64;
  IndexedMinHeap<uint32_t> heap;
  ASSERT_EQ(heap.configure(arena_, kIds), Status::kOk);
  uint32_t model[kIds];
  bool queued[kIds] = {};
  Pcg32 rng(7);
  for (int step = 0; step < 20000; ++step) {
    const uint32_t id = rng.bounded(kIds);
    const uint32_t key = rng.bounded(50);
    if (rng.bounded(3) != 0) {
      const bool changed = heap.push_or_decrease(id, key);
      const bool expect = !queued[id] || key < model[id];
      EXPECT_EQ(changed, expect);
      if (expect) model[id] = key;
      queued[id] = true;
    } else {
      uint32_t best = kIds;
      for (uint32_t i = 0; i < kIds; ++i) {
        if (queued[i] && (best == kIds || model[i] < model[best])) best = i;
      }
      uint32_t got_id = 0, got_key = 0;
      const Status s = heap.pop_min(&got_id, &got_key);
      if (best == kIds) {
        EXPECT_EQ(s, Status::kEmpty);
      } else {
        ASSERT_EQ(s, Status::kOk);
        EXPECT_EQ(got_id, best);
        EXPECT_EQ(got_key, model[best]);
        queued[best] = false;
      }
    }
  }
}

}  // namespace
}  // namespace xd
