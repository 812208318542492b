// Proves that the real-time calls of rtcore allocate nothing, and that the counter used to
// prove it does catch allocations.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/bounded_vector.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/indexed_min_heap.h"
#include "xd/rtcore/nn/elementwise.h"
#include "xd/rtcore/nn/float_reference.h"
#include "xd/rtcore/nn/fully_connected.h"
#include "xd/rtcore/random.h"
#include "xd/rtcore/ring_buffer.h"

namespace xd {
namespace {

// Keeps the optimizer from deleting an allocation whose result is unused.
template <typename T>
void keep(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}

TEST(AllocCounter, CatchesNewMallocAndStdContainers) {
  {
    test::AllocCounter counter;
    int* p = new int(3);
    keep(p);
    delete p;
    EXPECT_EQ(counter.allocations(), 1u);
    EXPECT_EQ(counter.deallocations(), 1u);
  }
  {
    test::AllocCounter counter;
    void* p = std::malloc(64);
    keep(p);
    p = std::realloc(p, 128);
    keep(p);
    std::free(p);
    EXPECT_EQ(counter.allocations(), 2u);
  }
  {
    test::AllocCounter counter;
    std::vector<int> v(100, 1);
    keep(v.data());
    EXPECT_GE(counter.allocations(), 1u);
  }
}

// The same real-time calls as below, but one of them sneaks in a std::vector: the check
// that the no-heap test relies on must fail here.
TEST(AllocCounter, FlagsAnAllocatingRealTimeCall) {
  auto sneaky_kernel = [](const int8_t* in, int8_t* out, int n) {
    std::vector<int8_t> tmp(in, in + n);  // the kind of bug the no-heap tests exist for
    for (int i = 0; i < n; ++i) out[i] = tmp[i];
  };
  int8_t in[16] = {}, out[16];
  test::AllocCounter counter;
  sneaky_kernel(in, out, 16);
  EXPECT_GT(counter.allocations(), 0u);
}

TEST(NoHeap, RealTimeCallsAfterSealAllocateNothing) {
  // ---- init: may allocate (here: the test's own buffers and an arena carve-up)
  alignas(64) static uint8_t buffer[1 << 20];
  Arena arena(buffer, sizeof(buffer));
  IndexedMinHeap<float> heap;
  ASSERT_EQ(heap.configure(arena, 1024), Status::kOk);
  Span<uint32_t> vec_storage;
  ASSERT_EQ(arena.persistent_array(256, &vec_storage), Status::kOk);
  BoundedVector<uint32_t> vec(vec_storage);
  FixedRing<uint64_t, 32> ring;

  constexpr int32_t kIn = 256, kOut = 256, kBatch = 4;
  Span<int8_t> x, w, y;
  Span<int32_t> bias, mult, shift;
  Span<float> xf, wf, yf;
  ASSERT_EQ(arena.persistent_array(kIn * kBatch, &x), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kIn * kOut, &w), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kOut * kBatch, &y), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kOut, &bias), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kOut, &mult), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kOut, &shift), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kIn * kBatch, &xf), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kIn * kOut, &wf), Status::kOk);
  ASSERT_EQ(arena.persistent_array(kOut * kBatch, &yf), Status::kOk);
  Pcg32 init_rng(1);
  for (auto& v : x) v = static_cast<int8_t>(init_rng.next_u32());
  for (auto& v : w) v = static_cast<int8_t>(init_rng.next_u32());
  for (size_t i = 0; i < xf.size(); ++i) xf[i] = x[i] * 0.01f;
  for (size_t i = 0; i < wf.size(); ++i) wf[i] = w[i] * 0.01f;
  for (int32_t o = 0; o < kOut; ++o) {
    bias[o] = o;
    mult[o] = 1 << 30;
    shift[o] = -8;
  }
  int8_t table[256];
  nn::build_activation_table_s8(nn::Activation::kSilu, 0.05f, 0, 0.05f, 0, table);
  const char meta[] = "meta";
  const size_t len = sizeof(meta);
  static uint8_t blob[256];
  BlobWriter writer(MutableByteSpan(blob, BlobWriter::required_bytes(&len, 1)), fourcc("TEST"), 1, 1);
  ASSERT_EQ(writer.add_section(fourcc("META"), meta, len), Status::kOk);
  size_t blob_size = 0;
  ASSERT_EQ(writer.finish(&blob_size), Status::kOk);
  arena.seal();
  ManualClock clock;

  // ---- real time: nothing below may allocate
  test::AllocCounter counter;
  const nn::FcDims dims{kBatch, kIn, kOut};
  const nn::FcQuant quant{3, -2, -128, 127, mult.data(), shift.data()};
  for (nn::KernelPath path : {nn::KernelPath::kReference, nn::KernelPath::kAuto}) {
    ASSERT_EQ(nn::fully_connected_s8(dims, quant, x.data(), w.data(), bias.data(), y.data(), path), Status::kOk);
  }
  ASSERT_EQ(nn::fully_connected_f32(dims, xf.data(), wf.data(), nullptr, nn::Activation::kGelu, yf.data()),
            Status::kOk);
  ASSERT_EQ(nn::lookup_s8(y.data(), y.data(), static_cast<int32_t>(y.size()), table), Status::kOk);
  ASSERT_EQ(nn::relu_s8(y.data(), y.data(), static_cast<int32_t>(y.size()), 0), Status::kOk);

  Pcg32 rng(9);
  Gaussian gauss;
  for (uint32_t i = 0; i < 1024; ++i) ASSERT_TRUE(heap.push_or_decrease(i, gauss.next_f(rng)));
  uint32_t id;
  float key;
  while (heap.pop_min(&id, &key) == Status::kOk) (void)vec.push_back(id);
  for (uint64_t i = 0; i < 100; ++i) ring.push_overwrite(i);

  void* scratch = nullptr;
  const ScratchMark mark = arena.scratch_mark();
  ASSERT_EQ(arena.allocate_scratch(4096, 64, &scratch), Status::kOk);
  EXPECT_EQ(arena.allocate_persistent(16, 16, &scratch), Status::kArenaSealed);
  arena.release_scratch(mark);

  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline::after(clock, 1000);
  budget.max_iterations = 50;
  BudgetMeter meter(budget);
  while (meter.poll() == Status::kOk) clock.advance_us(1);

  BlobReader reader;
  ASSERT_EQ(reader.open(ByteSpan(blob, blob_size), fourcc("TEST"), 1), Status::kOk);
  volatile uint32_t sink = crc32(blob, blob_size) ^ fnv1a32(y.data(), y.size());
  (void)sink;

  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(counter.deallocations(), 0u);
  EXPECT_EQ(vec.size(), 256u);  // the heap did its work: 256 smallest keys kept
}

}  // namespace
}  // namespace xd
