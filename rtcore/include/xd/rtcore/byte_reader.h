// Bounds-checked little-endian parsing of a byte span, for section and frame decoders.
// Every read checks the remaining length first; after the first failed read the reader is
// "failed", later reads return zeros, and status() says kTruncated. Decoders read a whole
// record, then check status() once. Cost: O(1) per read. Nothing allocates.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd {

class ByteReader {
 public:
  explicit ByteReader(ByteSpan bytes) : bytes_(bytes) {}

  uint8_t u8() { return static_cast<uint8_t>(take_le(1)); }
  uint16_t u16() { return static_cast<uint16_t>(take_le(2)); }
  uint32_t u32() { return static_cast<uint32_t>(take_le(4)); }
  uint64_t u64() { return take_le(8); }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  float f32() {
    const uint32_t bits = u32();
    float value;
    memcpy(&value, &bits, sizeof(value));
    return value;
  }
  // The next `count` bytes as a view (no copy); an empty span on failure.
  ByteSpan bytes(size_t count) {
    if (!ensure(count)) return ByteSpan();
    const ByteSpan view = bytes_.subspan(offset_, count);
    offset_ += count;
    return view;
  }
  void skip(size_t count) { (void)bytes(count); }

  size_t offset() const { return offset_; }
  size_t remaining() const { return failed_ ? 0 : bytes_.size() - offset_; }
  Status status() const { return failed_ ? Status::kTruncated : Status::kOk; }

 private:
  bool ensure(size_t count) {
    if (failed_ || count > bytes_.size() - offset_) {
      failed_ = true;
      return false;
    }
    return true;
  }
  uint64_t take_le(size_t count) {
    if (!ensure(count)) return 0;
    uint64_t value = 0;
    for (size_t i = 0; i < count; ++i) {
      value |= static_cast<uint64_t>(bytes_.data()[offset_ + i]) << (8 * i);
    }
    offset_ += count;
    return value;
  }

  ByteSpan bytes_;
  size_t offset_ = 0;
  bool failed_ = false;
};

// Little-endian stores into a raw buffer the caller has sized.
inline void store_le16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void store_le32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline uint32_t load_le32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}
inline uint16_t load_le16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | p[1] << 8);
}

}  // namespace xd
