// Fixed-capacity FIFO ring buffers, in the same two layers as BoundedVector:
//   RingBuffer<T>      over caller storage;   FixedRing<T, N>   with inline storage.
// push() on a full ring returns kCapacityExceeded and keeps the ring unchanged;
// push_overwrite() drops the oldest element instead (for logs and telemetry) and reports it.
// Cost: O(1). Nothing allocates. T must be trivially copyable.
#pragma once
#include <stddef.h>

#include <type_traits>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd {

template <typename T>
class RingBuffer {
  static_assert(std::is_trivially_copyable<T>::value, "RingBuffer holds plain data");

 public:
  RingBuffer() = default;
  explicit RingBuffer(Span<T> storage) : data_(storage.data()), capacity_(storage.size()) {}
  RingBuffer(const RingBuffer&) = delete;
  RingBuffer& operator=(const RingBuffer&) = delete;

  Status push(const T& value) {
    if (capacity_ == 0 || size_ == capacity_) return Status::kCapacityExceeded;
    data_[wrap(head_ + size_)] = value;
    ++size_;
    return Status::kOk;
  }
  // Always stores `value` (unless capacity is 0). Returns true if the oldest element was dropped.
  bool push_overwrite(const T& value) {
    if (capacity_ == 0) return true;
    if (size_ < capacity_) {
      data_[wrap(head_ + size_)] = value;
      ++size_;
      return false;
    }
    data_[head_] = value;
    head_ = wrap(head_ + 1);
    return true;
  }
  Status pop(T* out = nullptr) {
    if (size_ == 0) return Status::kEmpty;
    if (out != nullptr) *out = data_[head_];
    head_ = wrap(head_ + 1);
    --size_;
    return Status::kOk;
  }
  // i = 0 is the oldest element.
  const T& operator[](size_t i) const {
    XD_CHECK(i < size_);
    return data_[wrap(head_ + i)];
  }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size_ - 1]; }
  void clear() {
    head_ = 0;
    size_ = 0;
  }

  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }

 protected:
  size_t wrap(size_t i) const { return i >= capacity_ ? i - capacity_ : i; }

  T* data_ = nullptr;
  size_t capacity_ = 0;
  size_t head_ = 0;
  size_t size_ = 0;
};

template <typename T, size_t N>
class FixedRing : public RingBuffer<T> {
  static_assert(N > 0, "a ring needs room for one element");

 public:
  FixedRing() : RingBuffer<T>(Span<T>(storage_, N)) {}
  FixedRing(const FixedRing&) = delete;
  FixedRing& operator=(const FixedRing&) = delete;

 private:
  T storage_[N];
};

}  // namespace xd
