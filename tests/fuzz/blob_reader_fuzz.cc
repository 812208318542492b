// Fuzzes BlobReader::open with arbitrary bytes. The fuzzer input is used two ways: as a blob
// as-is, and re-sealed (a valid CRC stamped on), so that the structural checks behind the CRC
// are reached too. Whatever open() accepts must be safe to read in full.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <vector>

#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

namespace {

constexpr uint32_t kMagic = xd::fourcc("FUZZ");

void read_everything(const xd::BlobReader& reader) {
  uint32_t sum = 0;
  for (uint16_t i = 0; i < reader.section_count(); ++i) {
    const xd::BlobSection s = reader.section(i);
    sum ^= xd::crc32(s.bytes.data(), s.bytes.size());
  }
  volatile uint32_t sink = sum;
  (void)sink;
}

void try_open(const uint8_t* data, size_t size) {
  xd::BlobReader reader;
  if (reader.open(xd::ByteSpan(data, size), kMagic, 1) == xd::Status::kOk) read_everything(reader);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try_open(data, size);
  if (size >= xd::kBlobHeaderBytes) {
    std::vector<uint8_t> sealed(data, data + size);
    xd::store_le32(&sealed[0], kMagic);
    xd::store_le16(&sealed[4], 1);
    xd::store_le32(&sealed[8], static_cast<uint32_t>(size));  // section count stays fuzzed
    memset(&sealed[16], 0, 16);
    xd::store_le32(&sealed[12], xd::blob_crc(sealed.data(), size));
    try_open(sealed.data(), sealed.size());
  }
  return 0;
}
