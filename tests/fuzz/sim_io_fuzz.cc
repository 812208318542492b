// Fuzzes the sim file readers: the xdds and npz dataset readers (zip, deflate, .npy), the
// .npy decoder alone and the JSON problem-file parser. The first byte picks the reader.
// xdds inputs are also re-sealed (valid blob CRCs stamped on) so that the checks behind the
// CRCs are reached. Whatever a reader accepts must pass validate_dataset.
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/npy.h"
#include "xd/sim/problems_json.h"

namespace {

void check_dataset(const uint8_t* data, size_t size) {
  xd::sim::Dataset d;
  std::string error;
  if (xd::sim::decode_dataset(xd::ByteSpan(data, size), &d, &error) == xd::Status::kOk) {
    if (xd::sim::validate_dataset(d, &error) != xd::Status::kOk) __builtin_trap();
  }
}

// Stamps valid section CRCs and a valid blob CRC onto an XDDS-looking input.
void check_resealed_xdds(const uint8_t* data, size_t size) {
  if (size < xd::kBlobHeaderBytes) return;
  std::vector<uint8_t> b(data, data + size);
  xd::store_le32(&b[0], xd::fourcc("XDDS"));
  xd::store_le16(&b[4], 1);
  xd::store_le32(&b[8], static_cast<uint32_t>(size));
  const uint16_t sections = xd::load_le16(&b[6]);
  for (uint32_t k = 0; k < sections && 32 + 16 * (k + 1) <= size; ++k) {
    uint8_t* entry = &b[32 + 16 * k];
    const uint32_t offset = xd::load_le32(entry + 4), length = xd::load_le32(entry + 8);
    if (offset <= size && length <= size - offset) xd::store_le32(entry + 12, xd::crc32(&b[offset], length));
  }
  xd::store_le32(&b[12], xd::blob_crc(b.data(), size));
  check_dataset(b.data(), b.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t* rest = data + 1;
  const size_t n = size - 1;
  switch (data[0] % 4) {
    case 0:
      check_dataset(rest, n);
      break;
    case 1:
      check_resealed_xdds(rest, n);
      break;
    case 2: {
      xd::sim::NpyArray a;
      if (xd::sim::decode_npy(xd::ByteSpan(rest, n), &a, nullptr) == xd::Status::kOk) {
        volatile uint8_t sink = a.data.size() > 0 ? a.data.data()[a.data.size() - 1] : 0;
        (void)sink;
      }
      break;
    }
    default: {
      xd::sim::ProblemFile f;
      std::string error;
      (void)xd::sim::parse_problems_json(reinterpret_cast<const char*>(rest), n, &f, &error);
      break;
    }
  }
  return 0;
}
