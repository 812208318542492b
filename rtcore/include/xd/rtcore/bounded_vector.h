// Fixed-capacity vectors, in two layers (as ETL does):
//   BoundedVector<T>    capacity-erased, over caller storage (often from an Arena). APIs take this.
//   FixedVector<T, N>   owns its storage inline; converts to BoundedVector<T>&.
// Capacity checks are always on: push_back on a full vector returns kCapacityExceeded,
// indexing past size() fails an XD_CHECK, in release builds too. T must be trivially
// copyable: elements are plain data, copied by assignment, never destroyed.
// Cost: O(1) per element operation. Nothing allocates.
#pragma once
#include <stddef.h>

#include <type_traits>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd {

template <typename T>
class BoundedVector {
  static_assert(std::is_trivially_copyable<T>::value, "BoundedVector holds plain data");

 public:
  BoundedVector() = default;
  explicit BoundedVector(Span<T> storage) : data_(storage.data()), capacity_(storage.size()) {}
  BoundedVector(const BoundedVector&) = delete;
  BoundedVector& operator=(const BoundedVector&) = delete;

  // Points the vector at new storage and empties it.
  void reset_storage(Span<T> storage) {
    data_ = storage.data();
    capacity_ = storage.size();
    size_ = 0;
  }

  Status push_back(const T& value) {
    if (size_ == capacity_) return Status::kCapacityExceeded;
    data_[size_++] = value;
    return Status::kOk;
  }
  Status pop_back(T* out = nullptr) {
    if (size_ == 0) return Status::kEmpty;
    --size_;
    if (out != nullptr) *out = data_[size_];
    return Status::kOk;
  }
  // Grows (new elements set to `fill`) or shrinks. kCapacityExceeded leaves it unchanged.
  Status resize(size_t count, const T& fill = T()) {
    if (count > capacity_) return Status::kCapacityExceeded;
    for (size_t i = size_; i < count; ++i) data_[i] = fill;
    size_ = count;
    return Status::kOk;
  }
  // Copies all of `values` or nothing.
  Status assign(Span<const T> values) {
    if (values.size() > capacity_) return Status::kCapacityExceeded;
    for (size_t i = 0; i < values.size(); ++i) data_[i] = values[i];
    size_ = values.size();
    return Status::kOk;
  }
  void clear() { size_ = 0; }

  T& operator[](size_t i) {
    XD_CHECK(i < size_);
    return data_[i];
  }
  const T& operator[](size_t i) const {
    XD_CHECK(i < size_);
    return data_[i];
  }
  T& back() {
    XD_CHECK(size_ > 0);
    return data_[size_ - 1];
  }

  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }
  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  Span<T> span() { return Span<T>(data_, size_); }
  Span<const T> span() const { return Span<const T>(data_, size_); }

 protected:
  T* data_ = nullptr;
  size_t capacity_ = 0;
  size_t size_ = 0;
};

template <typename T, size_t N>
class FixedVector : public BoundedVector<T> {
 public:
  FixedVector() : BoundedVector<T>(Span<T>(storage_, N)) {}
  FixedVector(const FixedVector& other) : BoundedVector<T>(Span<T>(storage_, N)) { copy_from(other); }
  FixedVector& operator=(const FixedVector& other) {
    if (this != &other) copy_from(other);
    return *this;
  }

 private:
  void copy_from(const FixedVector& other) {
    for (size_t i = 0; i < other.size_; ++i) storage_[i] = other.storage_[i];
    this->size_ = other.size_;
  }
  T storage_[N];
};

}  // namespace xd
