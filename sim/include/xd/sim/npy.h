// NumPy .npy arrays (format versions 1.0, 2.0, 3.0): encode little-endian C-order arrays,
// and decode a header into dtype, shape and a view of the data. Host-only.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::sim {

enum class NpyDtype { kFloat32, kFloat64, kBool, kUint8, kInt32, kInt64 };

// "<f4", "<f8", "|b1", "|u1", "<i4", "<i8"; item sizes 4, 8, 1, 1, 4, 8.
const char* npy_descr(NpyDtype t);
size_t npy_item_bytes(NpyDtype t);

struct NpyArray {
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<uint64_t> shape;  // empty for a scalar
  ByteSpan data;                // points into the decoded buffer: keep it alive
  uint64_t elements() const;
};

// A version 1.0 .npy file (header padded to 64 bytes, as NumPy writes it).
std::vector<uint8_t> encode_npy(NpyDtype dtype, const std::vector<uint64_t>& shape, const void* data);

// kBadMagic (not .npy), kUnsupportedVersion, kUnsupported (another dtype, big-endian,
// Fortran order with more than one dimension), kCorrupt (bad header), kTruncated (data
// shorter than the shape says). *error says which.
Status decode_npy(ByteSpan file, NpyArray* out, std::string* error);

}  // namespace xd::sim
