// Little-endian appends to a host-side byte buffer, for the files and pack sections the
// learning tools write (the readers are rtcore's ByteReader and BlobReader). Host only.
#pragma once
#include <cstdint>
#include <cstring>
#include <vector>

#include "xd/rtcore/byte_reader.h"

namespace xd::learn {

inline void put_u32(std::vector<uint8_t>& b, uint32_t v) {
  uint8_t t[4];
  store_le32(t, v);
  b.insert(b.end(), t, t + 4);
}
inline void put_i32(std::vector<uint8_t>& b, int32_t v) { put_u32(b, static_cast<uint32_t>(v)); }
inline void put_f32(std::vector<uint8_t>& b, float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  put_u32(b, bits);
}

}  // namespace xd::learn
