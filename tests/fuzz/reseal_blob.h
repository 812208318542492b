// Re-seals arbitrary bytes as a blob of the given magic and version: total size, every
// section CRC that fits and the whole-blob CRC are made valid, so that a fuzzer reaches the
// structural checks behind the CRCs. Inputs shorter than a blob header come back unchanged.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <vector>

#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

namespace xd::fuzz {

inline std::vector<uint8_t> reseal_blob(const uint8_t* data, size_t size, uint32_t magic, uint16_t version) {
  std::vector<uint8_t> b(data, data + size);
  if (size < kBlobHeaderBytes) return b;
  store_le32(&b[0], magic);
  store_le16(&b[4], version);
  store_le32(&b[8], static_cast<uint32_t>(size));
  memset(&b[16], 0, 16);
  const uint16_t count = load_le16(&b[6]);
  for (uint16_t i = 0; i < count && i < kMaxBlobSections; ++i) {
    const size_t e = kBlobHeaderBytes + kBlobSectionEntryBytes * i;
    if (e + 16 > size) break;
    const uint32_t off = load_le32(&b[e + 4]), len = load_le32(&b[e + 8]);
    if (off <= size && len <= size - off) store_le32(&b[e + 12], crc32(&b[off], len));
  }
  store_le32(&b[12], blob_crc(b.data(), size));
  return b;
}

}  // namespace xd::fuzz
