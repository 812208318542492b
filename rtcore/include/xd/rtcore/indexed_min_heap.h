// IndexedMinHeap<Key>: a binary min-heap over ids 0..capacity-1 with decrease-key, the
// priority queue of Dijkstra and A*. Storage comes from an Arena at configure time.
//
// Ties on key break by the smaller id, so the pop order depends only on the (id, key)
// pairs in the heap, never on insertion order: searches are deterministic.
// Cost: push, pop_min, decrease_key O(log n); contains, key_of O(1); clear O(size).
// Memory: capacity * (2 * sizeof(uint32_t) + sizeof(Key)) bytes (see required_bytes).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/arena.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd {

template <typename Key>
class IndexedMinHeap {
 public:
  static constexpr uint32_t kAbsent = 0xFFFFFFFFu;

  static size_t required_bytes(uint32_t capacity) {
    return static_cast<size_t>(capacity) * (2 * sizeof(uint32_t) + sizeof(Key)) + 3 * 16;
  }

  IndexedMinHeap() = default;
  IndexedMinHeap(const IndexedMinHeap&) = delete;
  IndexedMinHeap& operator=(const IndexedMinHeap&) = delete;

  // Takes its arrays from `arena` (persistent). Errors: kArenaFull, kArenaSealed.
  Status configure(Arena& arena, uint32_t capacity) {
    XD_RETURN_IF_ERROR(arena.persistent_array(capacity, &heap_));
    XD_RETURN_IF_ERROR(arena.persistent_array(capacity, &position_));
    XD_RETURN_IF_ERROR(arena.persistent_array(capacity, &key_));
    for (uint32_t i = 0; i < capacity; ++i) position_[i] = kAbsent;
    size_ = 0;
    return Status::kOk;
  }

  // Errors: kOutOfRange (id >= capacity), kInvalidArgument (id already queued).
  Status push(uint32_t id, Key key) {
    if (id >= capacity()) return Status::kOutOfRange;
    if (position_[id] != kAbsent) return Status::kInvalidArgument;
    key_[id] = key;
    heap_[size_] = id;
    position_[id] = size_;
    sift_up(size_++);
    return Status::kOk;
  }
  // Lowers the key of a queued id. Errors: kOutOfRange, kNotFound (not queued),
  // kInvalidArgument (new key is larger than the current one).
  Status decrease_key(uint32_t id, Key key) {
    if (id >= capacity()) return Status::kOutOfRange;
    if (position_[id] == kAbsent) return Status::kNotFound;
    if (key_[id] < key) return Status::kInvalidArgument;
    key_[id] = key;
    sift_up(position_[id]);
    return Status::kOk;
  }
  // Inserts, or lowers the key if `key` is smaller; returns true if the heap changed.
  bool push_or_decrease(uint32_t id, Key key) {
    if (id >= capacity()) return false;
    if (position_[id] == kAbsent) return push(id, key) == Status::kOk;
    if (!(key < key_[id])) return false;
    return decrease_key(id, key) == Status::kOk;
  }
  Status pop_min(uint32_t* id, Key* key) {
    if (size_ == 0) return Status::kEmpty;
    const uint32_t top = heap_[0];
    if (id != nullptr) *id = top;
    if (key != nullptr) *key = key_[top];
    position_[top] = kAbsent;
    --size_;
    if (size_ > 0) {
      heap_[0] = heap_[size_];
      position_[heap_[0]] = 0;
      sift_down(0);
    }
    return Status::kOk;
  }
  bool contains(uint32_t id) const { return id < capacity() && position_[id] != kAbsent; }
  // The key of a queued id; XD_CHECK-fails if it is not queued.
  Key key_of(uint32_t id) const {
    XD_CHECK(contains(id));
    return key_[id];
  }
  void clear() {
    for (uint32_t i = 0; i < size_; ++i) position_[heap_[i]] = kAbsent;
    size_ = 0;
  }
  uint32_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  uint32_t capacity() const { return static_cast<uint32_t>(heap_.size()); }

 private:
  bool before(uint32_t a, uint32_t b) const {
    if (key_[a] < key_[b]) return true;
    if (key_[b] < key_[a]) return false;
    return a < b;
  }
  void place(uint32_t slot, uint32_t id) {
    heap_[slot] = id;
    position_[id] = slot;
  }
  void sift_up(uint32_t slot) {
    const uint32_t id = heap_[slot];
    while (slot > 0) {
      const uint32_t parent = (slot - 1) / 2;
      if (!before(id, heap_[parent])) break;
      place(slot, heap_[parent]);
      slot = parent;
    }
    place(slot, id);
  }
  void sift_down(uint32_t slot) {
    const uint32_t id = heap_[slot];
    for (;;) {
      const uint32_t left = 2 * slot + 1;
      if (left >= size_) break;
      const uint32_t right = left + 1;
      const uint32_t child = (right < size_ && before(heap_[right], heap_[left])) ? right : left;
      if (!before(heap_[child], id)) break;
      place(slot, heap_[child]);
      slot = child;
    }
    place(slot, id);
  }

  Span<uint32_t> heap_;
  Span<uint32_t> position_;
  Span<Key> key_;
  uint32_t size_ = 0;
};

}  // namespace xd
