// A sectioned, checksummed binary container: the envelope of planner packs and datasets.
// The reader validates everything before anything reads a byte of content.
//
// Layout (all integers little-endian):
//   offset  size  field
//   0       4     magic            chosen by the file type (e.g. 'XDPK' for planner packs)
//   4       2     version          the file type's format version
//   6       2     section_count    <= kMaxBlobSections
//   8       4     total_size       bytes in the whole blob, header included
//   12      4     crc32            CRC32 of the whole blob with this field skipped (blob_crc)
//   16      16    reserved         zero
//   32      16*n  section table: { u32 type, u32 offset, u32 length, u32 crc32 of the section }
//   ...           section bytes; each offset is a multiple of kBlobAlignment, sections in
//                 ascending offset order, never overlapping, with zero padding between.
// Section types must be unique within a blob.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd {

constexpr size_t kBlobHeaderBytes = 32;
constexpr size_t kBlobSectionEntryBytes = 16;
constexpr size_t kBlobAlignment = 16;
constexpr uint16_t kMaxBlobSections = 64;

// Four ASCII characters as a little-endian u32: fourcc("XDPK").
constexpr uint32_t fourcc(const char (&s)[5]) {
  return static_cast<uint32_t>(static_cast<uint8_t>(s[0])) |
         static_cast<uint32_t>(static_cast<uint8_t>(s[1])) << 8 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[2])) << 16 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[3])) << 24;
}

// The blob CRC: CRC32 over bytes [0, 12) then [16, total_size), i.e. everything but the
// CRC field itself. total_size >= kBlobHeaderBytes.
uint32_t blob_crc(const uint8_t* blob, size_t total_size);

struct BlobSection {
  uint32_t type = 0;
  ByteSpan bytes;
};

// Why open() refused a blob: the Status, the section involved (-1 for the header) and a
// static message. Never null.
struct BlobError {
  Status status = Status::kOk;
  int32_t section = -1;
  const char* message = "ok";
};

// Zero-copy view of a validated blob. Holds no memory of its own beyond a table of spans.
class BlobReader {
 public:
  // Validates magic, version, total size, whole-blob CRC and every section's offset, length,
  // alignment, order and CRC, in that order. The buffer must stay alive and unchanged while
  // the reader is used. Errors: kTruncated, kBadMagic, kUnsupportedVersion, kCorrupt,
  // kInvalidArgument (null data); error() tells which check failed.
  // Cost: O(total_size) for the CRCs.
  Status open(ByteSpan blob, uint32_t magic, uint16_t version);

  bool is_open() const { return open_; }
  uint16_t section_count() const { return count_; }
  BlobSection section(uint16_t index) const;
  // kNotFound when no section has that type.
  Status find(uint32_t type, ByteSpan* out) const;
  const BlobError& error() const { return error_; }

 private:
  Status fail(Status status, int32_t section, const char* message);

  BlobSection sections_[kMaxBlobSections];
  uint16_t count_ = 0;
  bool open_ = false;
  BlobError error_;
};

// Writes a blob into a caller buffer, with no heap. Declare the section count up front,
// add each section once, then finish(). required_bytes() sizes the buffer first.
class BlobWriter {
 public:
  // The buffer size a blob with these section lengths needs.
  static size_t required_bytes(const size_t* section_lengths, uint16_t section_count);

  // Errors are reported by add_section()/finish(); an unusable buffer makes every call fail.
  BlobWriter(MutableByteSpan out, uint32_t magic, uint16_t version, uint16_t section_count);

  // Copies `length` bytes as the next section. Errors: kCapacityExceeded (more sections than
  // declared, or no room), kInvalidArgument (duplicate type, null data with length > 0).
  Status add_section(uint32_t type, const void* data, size_t length);
  // Fills in CRCs and the header. *total_size gets the blob's size. kInvalidArgument if fewer
  // sections were added than declared.
  Status finish(size_t* total_size);

 private:
  MutableByteSpan out_;
  uint32_t magic_;
  uint16_t version_;
  uint16_t declared_;
  uint16_t added_ = 0;
  size_t cursor_;
  bool broken_ = false;
};

}  // namespace xd
