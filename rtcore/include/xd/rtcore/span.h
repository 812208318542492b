// Span<T>: a non-owning, bounds-checked view over contiguous memory (pointer + count).
// Cost: O(1) for everything. Indexing past the end fails an always-on XD_CHECK.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/check.h"

namespace xd {

template <typename T>
class Span {
 public:
  constexpr Span() = default;
  constexpr Span(T* data, size_t size) : data_(data), size_(size) {}
  template <size_t N>
  constexpr Span(T (&array)[N]) : data_(array), size_(N) {}  // NOLINT: implicit from arrays
  // Span<T> converts to Span<const T>.
  template <typename U>
  constexpr Span(const Span<U>& other) : data_(other.data()), size_(other.size()) {}  // NOLINT

  constexpr T* data() const { return data_; }
  constexpr size_t size() const { return size_; }
  constexpr size_t size_bytes() const { return size_ * sizeof(T); }
  constexpr bool empty() const { return size_ == 0; }
  T* begin() const { return data_; }
  T* end() const { return data_ + size_; }

  T& operator[](size_t i) const {
    XD_CHECK(i < size_);
    return data_[i];
  }
  // The view [offset, offset + count). Fails an XD_CHECK if it does not fit.
  Span subspan(size_t offset, size_t count) const {
    XD_CHECK(offset <= size_ && count <= size_ - offset);
    return Span(data_ + offset, count);
  }
  Span first(size_t count) const { return subspan(0, count); }

 private:
  T* data_ = nullptr;
  size_t size_ = 0;
};

using ByteSpan = Span<const uint8_t>;
using MutableByteSpan = Span<uint8_t>;

}  // namespace xd
