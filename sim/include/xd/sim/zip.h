// ZIP for .npz files, on libzip: write "stored" (uncompressed) archives, and read stored or
// deflated members (np.savez / np.savez_compressed), zip64 included. libzip checks every
// offset and length against the buffer and verifies every member's CRC32. Host-only
// (allocates the member copies). Limits: 1000 members, 4 GiB per member.
#pragma once
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::sim {

struct ZipMemberView {
  std::string name;
  ByteSpan data;
};

struct ZipMember {
  std::string name;
  std::vector<uint8_t> data;
};

// A stored archive of the members in order, with a fixed 1980-01-01 timestamp so that equal
// inputs give equal bytes. kOutOfRange past 4 GiB (zip64 is not written).
Status write_stored_zip(const std::vector<ZipMemberView>& members, std::vector<uint8_t>* out, std::string* error);

// All members, in central-directory order, their decompressed sizes summed against
// max_total_bytes before each is allocated (a deflate bomb is refused, not inflated). Errors
// (with *error saying what and where): kTruncated, kBadMagic (no end-of-central-directory
// record), kCorrupt (bad offsets, CRC mismatch, bad deflate stream), kUnsupported
// (encryption, methods other than 0 and 8, multi-disk archives), kOutOfRange (over
// max_total_bytes).
Status read_zip(ByteSpan archive, uint64_t max_total_bytes, std::vector<ZipMember>* out, std::string* error);

}  // namespace xd::sim
