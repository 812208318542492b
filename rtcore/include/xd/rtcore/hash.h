// Checksums and hashes. CRC32 is IEEE 802.3 (reflected, poly 0xEDB88320, as zlib): it guards
// files and frames. FNV-1a (32/64) hashes outputs in determinism tests.
// Cost: O(n), table-driven CRC (1 KiB const table). Nothing allocates.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace xd {

// crc32("123456789") == 0xCBF43926. Chain calls with crc32_update(previous, ...).
uint32_t crc32(const void* data, size_t size);
uint32_t crc32_update(uint32_t crc, const void* data, size_t size);

constexpr uint32_t kFnv1a32Offset = 0x811c9dc5u;
constexpr uint64_t kFnv1a64Offset = 0xcbf29ce484222325ull;
uint32_t fnv1a32(const void* data, size_t size, uint32_t hash = kFnv1a32Offset);
uint64_t fnv1a64(const void* data, size_t size, uint64_t hash = kFnv1a64Offset);

}  // namespace xd
