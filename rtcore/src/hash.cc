#include "xd/rtcore/hash.h"

namespace xd {
namespace {

struct Crc32Table {
  uint32_t entry[256];
  constexpr Crc32Table() : entry() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      entry[i] = c;
    }
  }
};
constexpr Crc32Table kCrcTable;  // computed at compile time, lives in flash

}  // namespace

uint32_t crc32_update(uint32_t crc, const void* data, size_t size) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  uint32_t c = ~crc;
  for (size_t i = 0; i < size; ++i) c = kCrcTable.entry[(c ^ p[i]) & 0xffu] ^ (c >> 8);
  return ~c;
}

uint32_t crc32(const void* data, size_t size) { return crc32_update(0, data, size); }

uint32_t fnv1a32(const void* data, size_t size, uint32_t hash) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ p[i]) * 0x01000193u;
  return hash;
}

uint64_t fnv1a64(const void* data, size_t size, uint64_t hash) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ p[i]) * 0x00000100000001b3ull;
  return hash;
}

}  // namespace xd
