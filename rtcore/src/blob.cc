#include "xd/rtcore/blob.h"

#include <string.h>

#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

namespace xd {
namespace {

size_t align_up(size_t x) { return (x + kBlobAlignment - 1) & ~(kBlobAlignment - 1); }

}  // namespace

uint32_t blob_crc(const uint8_t* blob, size_t total_size) {
  return crc32_update(crc32(blob, 12), blob + 16, total_size - 16);
}

Status BlobReader::fail(Status status, int32_t section, const char* message) {
  error_ = BlobError{status, section, message};
  open_ = false;
  count_ = 0;
  return status;
}

Status BlobReader::open(ByteSpan blob, uint32_t magic, uint16_t version) {
  open_ = false;
  count_ = 0;
  if (blob.data() == nullptr && blob.size() != 0) return fail(Status::kInvalidArgument, -1, "null buffer");
  if (blob.size() < kBlobHeaderBytes) return fail(Status::kTruncated, -1, "shorter than the 32-byte header");
  ByteReader header(blob.first(kBlobHeaderBytes));
  const uint32_t file_magic = header.u32();
  const uint16_t file_version = header.u16();
  const uint16_t section_count = header.u16();
  const uint32_t total_size = header.u32();
  const uint32_t file_crc = header.u32();
  if (file_magic != magic) return fail(Status::kBadMagic, -1, "wrong magic: not this kind of file");
  if (file_version != version) return fail(Status::kUnsupportedVersion, -1, "format version not supported by this build");
  if (total_size > blob.size()) return fail(Status::kTruncated, -1, "file is shorter than its declared total size");
  if (total_size < blob.size()) return fail(Status::kCorrupt, -1, "file is longer than its declared total size");
  if (section_count > kMaxBlobSections) return fail(Status::kCorrupt, -1, "too many sections");
  const size_t table_end = kBlobHeaderBytes + size_t{section_count} * kBlobSectionEntryBytes;
  if (table_end > total_size) return fail(Status::kTruncated, -1, "section table runs past the end");
  for (size_t i = 16; i < kBlobHeaderBytes; ++i) {
    if (blob.data()[i] != 0) return fail(Status::kCorrupt, -1, "reserved header bytes are not zero");
  }
  if (blob_crc(blob.data(), total_size) != file_crc) {
    return fail(Status::kCorrupt, -1, "blob CRC mismatch");
  }

  ByteReader table(blob.subspan(kBlobHeaderBytes, table_end - kBlobHeaderBytes));
  size_t previous_end = table_end;
  for (uint16_t i = 0; i < section_count; ++i) {
    const uint32_t type = table.u32();
    const uint32_t offset = table.u32();
    const uint32_t length = table.u32();
    const uint32_t crc = table.u32();
    const int32_t index = i;
    if (offset % kBlobAlignment != 0) return fail(Status::kCorrupt, index, "section offset is not 16-byte aligned");
    if (offset < previous_end) return fail(Status::kCorrupt, index, "section overlaps the table or the previous section");
    if (offset > total_size || length > total_size - offset) {
      return fail(Status::kCorrupt, index, "section runs past the end of the blob");
    }
    for (uint16_t j = 0; j < i; ++j) {
      if (sections_[j].type == type) return fail(Status::kCorrupt, index, "duplicate section type");
    }
    const ByteSpan bytes = blob.subspan(offset, length);
    if (crc32(bytes.data(), bytes.size()) != crc) return fail(Status::kCorrupt, index, "section CRC mismatch");
    sections_[i] = BlobSection{type, bytes};
    previous_end = size_t{offset} + length;
  }
  count_ = section_count;
  open_ = true;
  error_ = BlobError{};
  return Status::kOk;
}

BlobSection BlobReader::section(uint16_t index) const {
  XD_CHECK(index < count_);
  return sections_[index];
}

Status BlobReader::find(uint32_t type, ByteSpan* out) const {
  if (out == nullptr) return Status::kInvalidArgument;
  for (uint16_t i = 0; i < count_; ++i) {
    if (sections_[i].type == type) {
      *out = sections_[i].bytes;
      return Status::kOk;
    }
  }
  return Status::kNotFound;
}

size_t BlobWriter::required_bytes(const size_t* section_lengths, uint16_t section_count) {
  size_t total = kBlobHeaderBytes + size_t{section_count} * kBlobSectionEntryBytes;
  for (uint16_t i = 0; i < section_count; ++i) total = align_up(total) + section_lengths[i];
  return total;
}

BlobWriter::BlobWriter(MutableByteSpan out, uint32_t magic, uint16_t version, uint16_t section_count)
    : out_(out), magic_(magic), version_(version), declared_(section_count),
      cursor_(kBlobHeaderBytes + size_t{section_count} * kBlobSectionEntryBytes) {
  if (out.data() == nullptr || section_count > kMaxBlobSections || cursor_ > out.size()) {
    broken_ = true;
    return;
  }
  memset(out_.data(), 0, cursor_);
}

Status BlobWriter::add_section(uint32_t type, const void* data, size_t length) {
  if (broken_ || added_ >= declared_) return Status::kCapacityExceeded;
  if (data == nullptr && length > 0) return Status::kInvalidArgument;
  uint8_t* table = out_.data() + kBlobHeaderBytes;
  for (uint16_t j = 0; j < added_; ++j) {
    if (load_le32(table + j * kBlobSectionEntryBytes) == type) return Status::kInvalidArgument;
  }
  const size_t offset = align_up(cursor_);
  if (offset > out_.size() || length > out_.size() - offset || offset + length > UINT32_MAX) {
    return Status::kCapacityExceeded;
  }
  memset(out_.data() + cursor_, 0, offset - cursor_);
  if (length > 0) memcpy(out_.data() + offset, data, length);
  uint8_t* entry = table + added_ * kBlobSectionEntryBytes;
  store_le32(entry + 0, type);
  store_le32(entry + 4, static_cast<uint32_t>(offset));
  store_le32(entry + 8, static_cast<uint32_t>(length));
  store_le32(entry + 12, crc32(out_.data() + offset, length));
  cursor_ = offset + length;
  ++added_;
  return Status::kOk;
}

Status BlobWriter::finish(size_t* total_size) {
  if (broken_) return Status::kCapacityExceeded;
  if (added_ != declared_ || total_size == nullptr) return Status::kInvalidArgument;
  uint8_t* h = out_.data();
  store_le32(h + 0, magic_);
  store_le16(h + 4, version_);
  store_le16(h + 6, declared_);
  store_le32(h + 8, static_cast<uint32_t>(cursor_));
  store_le32(h + 12, blob_crc(h, cursor_));
  *total_size = cursor_;
  return Status::kOk;
}

}  // namespace xd
