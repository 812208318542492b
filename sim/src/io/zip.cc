#include "xd/sim/zip.h"

#include <zlib.h>

#include <cstring>

#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

namespace xd::sim {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50;
constexpr uint32_t kCentralSig = 0x02014b50;
constexpr uint32_t kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50;
constexpr uint32_t kZip64LocatorSig = 0x07064b50;
constexpr uint16_t kDosDate1980 = (0 << 9) | (1 << 5) | 1;
constexpr size_t kMaxMembers = 1000;
constexpr uint64_t kMaxMemberBytes = 4ull << 30;

Status fail(std::string* error, Status s, const std::string& message) {
  if (error != nullptr) *error = message;
  return s;
}

void put16(std::vector<uint8_t>* out, uint16_t v) {
  out->push_back(static_cast<uint8_t>(v));
  out->push_back(static_cast<uint8_t>(v >> 8));
}
void put32(std::vector<uint8_t>* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

// Reads the zip64 extra field (id 1): the 64-bit values replace, in this order, those of
// the 32-bit fields that hold 0xFFFFFFFF.
bool apply_zip64_extra(ByteSpan extra, uint64_t* uncompressed, uint64_t* compressed, uint64_t* offset) {
  ByteReader r(extra);
  while (r.remaining() >= 4) {
    const uint16_t id = r.u16();
    const uint16_t len = r.u16();
    ByteReader field(r.bytes(len));
    if (r.status() != Status::kOk) return false;
    if (id != 1) continue;
    if (uncompressed != nullptr && *uncompressed == 0xFFFFFFFFu) *uncompressed = field.u64();
    if (compressed != nullptr && *compressed == 0xFFFFFFFFu) *compressed = field.u64();
    if (offset != nullptr && *offset == 0xFFFFFFFFu) *offset = field.u64();
    return field.status() == Status::kOk;
  }
  return true;
}

Status inflate_raw(ByteSpan in, uint64_t expected_bytes, std::vector<uint8_t>* out, std::string* error,
                   const std::string& name) {
  z_stream z;
  std::memset(&z, 0, sizeof(z));
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return fail(error, Status::kCorrupt, name + ": cannot start inflate");
  // Grow with the real output (deflate expands at most ~1032x), never by the declared size
  // alone, so that a lying header cannot make us allocate gigabytes.
  out->clear();
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = static_cast<uInt>(in.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    const size_t have = out->size();
    if (have >= expected_bytes) {
      out->resize(have + 1);  // room to detect output beyond the declared size
    } else {
      const uint64_t want = expected_bytes - have;
      out->resize(have + static_cast<size_t>(want < (1u << 20) ? want : (1u << 20)));
    }
    z.next_out = out->data() + have;
    z.avail_out = static_cast<uInt>(out->size() - have);
    rc = inflate(&z, Z_NO_FLUSH);
    out->resize(out->size() - z.avail_out);
    if (out->size() > expected_bytes) rc = Z_DATA_ERROR;
    if (rc == Z_BUF_ERROR && z.avail_in == 0) rc = Z_DATA_ERROR;  // input ended mid-stream
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END || out->size() != expected_bytes) {
    return fail(error, Status::kCorrupt, name + ": damaged deflate data or wrong uncompressed size");
  }
  return Status::kOk;
}

}  // namespace

Status write_stored_zip(const std::vector<ZipMemberView>& members, std::vector<uint8_t>* out, std::string* error) {
  out->clear();
  uint64_t total = 22;
  for (const ZipMemberView& m : members) total += 30 + 46 + 2 * m.name.size() + m.data.size();
  if (total >= 0xFFFFFFFFull || members.size() >= 0xFFFF) {
    return fail(error, Status::kOutOfRange, "archive larger than 4 GiB (zip64 is not written)");
  }
  out->reserve(static_cast<size_t>(total));
  std::vector<uint32_t> offsets, crcs;
  for (const ZipMemberView& m : members) {
    offsets.push_back(static_cast<uint32_t>(out->size()));
    crcs.push_back(xd::crc32(m.data.data(), m.data.size()));
    put32(out, kLocalSig);
    put16(out, 20);  // version needed: 2.0
    put16(out, 0);   // flags
    put16(out, 0);   // stored
    put16(out, 0);   // time 00:00
    put16(out, kDosDate1980);
    put32(out, crcs.back());
    put32(out, static_cast<uint32_t>(m.data.size()));
    put32(out, static_cast<uint32_t>(m.data.size()));
    put16(out, static_cast<uint16_t>(m.name.size()));
    put16(out, 0);
    out->insert(out->end(), m.name.begin(), m.name.end());
    out->insert(out->end(), m.data.begin(), m.data.end());
  }
  const uint32_t central_offset = static_cast<uint32_t>(out->size());
  for (size_t k = 0; k < members.size(); ++k) {
    const ZipMemberView& m = members[k];
    put32(out, kCentralSig);
    put16(out, 20);  // made by
    put16(out, 20);  // needed
    put16(out, 0);
    put16(out, 0);
    put16(out, 0);
    put16(out, kDosDate1980);
    put32(out, crcs[k]);
    put32(out, static_cast<uint32_t>(m.data.size()));
    put32(out, static_cast<uint32_t>(m.data.size()));
    put16(out, static_cast<uint16_t>(m.name.size()));
    put16(out, 0);  // extra
    put16(out, 0);  // comment
    put16(out, 0);  // disk
    put16(out, 0);  // internal attributes
    put32(out, 0);  // external attributes
    put32(out, offsets[k]);
    out->insert(out->end(), m.name.begin(), m.name.end());
  }
  const uint32_t central_size = static_cast<uint32_t>(out->size()) - central_offset;
  put32(out, kEndSig);
  put16(out, 0);
  put16(out, 0);
  put16(out, static_cast<uint16_t>(members.size()));
  put16(out, static_cast<uint16_t>(members.size()));
  put32(out, central_size);
  put32(out, central_offset);
  put16(out, 0);
  return Status::kOk;
}

Status read_zip(ByteSpan archive, std::vector<ZipMember>* out, std::string* error) {
  out->clear();
  const size_t n = archive.size();
  const uint8_t* base = archive.data();
  if (n < 22) return fail(error, Status::kTruncated, "shorter than a zip end record (22 bytes)");
  // The end record sits in the last 22 + 65535 bytes (its comment is at most 64 KiB).
  size_t end_at = SIZE_MAX;
  const size_t lowest = n - 22 > 65535 ? n - 22 - 65535 : 0;
  for (size_t p = n - 22 + 1; p-- > lowest;) {
    if (load_le32(base + p) == kEndSig) {
      end_at = p;
      break;
    }
  }
  if (end_at == SIZE_MAX) return fail(error, Status::kBadMagic, "not a zip archive (no end-of-central-directory record)");
  ByteReader end(archive.subspan(end_at + 4, n - end_at - 4));
  const uint16_t disk = end.u16(), central_disk = end.u16();
  uint64_t entries_on_disk = end.u16(), entries = end.u16();
  uint64_t central_size = end.u32(), central_offset = end.u32();
  if (disk != 0 || central_disk != 0 || entries_on_disk != entries) {
    return fail(error, Status::kUnsupported, "multi-disk zip archives are not supported");
  }
  if (entries == 0xFFFF || central_size == 0xFFFFFFFFu || central_offset == 0xFFFFFFFFu) {
    if (end_at < 20 || load_le32(base + end_at - 20) != kZip64LocatorSig) {
      return fail(error, Status::kCorrupt, "zip64 end record expected but its locator is missing");
    }
    ByteReader loc(archive.subspan(end_at - 16, 16));
    loc.u32();
    const uint64_t z64_at = loc.u64();
    if (z64_at > n || n - z64_at < 56 || load_le32(base + z64_at) != kZip64EndSig) {
      return fail(error, Status::kCorrupt, "zip64 end record out of bounds");
    }
    ByteReader z(archive.subspan(static_cast<size_t>(z64_at) + 4, 52));
    z.u64();  // record size
    z.u16();  // made by
    z.u16();  // needed
    z.u32();  // disk
    z.u32();  // central disk
    z.u64();  // entries on this disk
    entries = z.u64();
    central_size = z.u64();
    central_offset = z.u64();
  }
  if (entries > kMaxMembers) return fail(error, Status::kUnsupported, "more than 1000 zip members");
  if (central_offset > n || central_size > n - central_offset) {
    return fail(error, Status::kTruncated, "central directory lies outside the file");
  }
  ByteReader central(archive.subspan(static_cast<size_t>(central_offset), static_cast<size_t>(central_size)));
  for (uint64_t k = 0; k < entries; ++k) {
    if (central.u32() != kCentralSig) return fail(error, Status::kCorrupt, "bad central directory entry");
    central.u16();  // made by
    central.u16();  // needed
    const uint16_t flags = central.u16();
    const uint16_t method = central.u16();
    central.u16();  // time
    central.u16();  // date
    const uint32_t crc = central.u32();
    uint64_t compressed = central.u32();
    uint64_t uncompressed = central.u32();
    const uint16_t name_len = central.u16(), extra_len = central.u16(), comment_len = central.u16();
    central.u16();  // disk
    central.u16();  // internal attributes
    central.u32();  // external attributes
    uint64_t local_offset = central.u32();
    const ByteSpan name_bytes = central.bytes(name_len);
    const ByteSpan extra = central.bytes(extra_len);
    central.skip(comment_len);
    if (central.status() != Status::kOk) return fail(error, Status::kTruncated, "central directory is truncated");
    std::string name(reinterpret_cast<const char*>(name_bytes.data()), name_bytes.size());
    if (!apply_zip64_extra(extra, &uncompressed, &compressed, &local_offset)) {
      return fail(error, Status::kCorrupt, name + ": bad zip64 extra field");
    }
    if (flags & 1u) return fail(error, Status::kUnsupported, name + ": encrypted zip members are not supported");
    if (method != 0 && method != 8) {
      return fail(error, Status::kUnsupported,
                  name + ": compression method " + std::to_string(method) + " (only stored and deflate are read)");
    }
    if (uncompressed > kMaxMemberBytes) return fail(error, Status::kUnsupported, name + ": member larger than 4 GiB");
    if (local_offset > n || n - local_offset < 30 || load_le32(base + local_offset) != kLocalSig) {
      return fail(error, Status::kCorrupt, name + ": local header missing or out of bounds");
    }
    const uint16_t local_name_len = load_le16(base + local_offset + 26);
    const uint16_t local_extra_len = load_le16(base + local_offset + 28);
    const uint64_t data_at = local_offset + 30 + local_name_len + local_extra_len;
    if (data_at > n || compressed > n - data_at) {
      return fail(error, Status::kTruncated, name + ": member data runs past the end of the file");
    }
    const ByteSpan data = archive.subspan(static_cast<size_t>(data_at), static_cast<size_t>(compressed));
    ZipMember member;
    member.name = std::move(name);
    if (method == 0) {
      if (compressed != uncompressed) return fail(error, Status::kCorrupt, member.name + ": stored sizes differ");
      member.data.assign(data.begin(), data.end());
    } else {
      XD_RETURN_IF_ERROR(inflate_raw(data, uncompressed, &member.data, error, member.name));
    }
    if (xd::crc32(member.data.data(), member.data.size()) != crc) {
      return fail(error, Status::kCorrupt, member.name + ": CRC32 mismatch (damaged archive)");
    }
    out->push_back(std::move(member));
  }
  return Status::kOk;
}

}  // namespace xd::sim
