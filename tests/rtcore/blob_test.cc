#include "xd/rtcore/blob.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

namespace xd {
namespace {

constexpr uint32_t kMagic = fourcc("TEST");
constexpr uint16_t kVersion = 3;

std::vector<uint8_t> make_blob() {
  const char meta[] = "hello";
  const uint8_t weights[40] = {1, 2, 3};
  const size_t lengths[2] = {sizeof(meta), sizeof(weights)};
  std::vector<uint8_t> out(BlobWriter::required_bytes(lengths, 2));
  BlobWriter writer(MutableByteSpan(out.data(), out.size()), kMagic, kVersion, 2);
  EXPECT_EQ(writer.add_section(fourcc("META"), meta, sizeof(meta)), Status::kOk);
  EXPECT_EQ(writer.add_section(fourcc("WGHT"), weights, sizeof(weights)), Status::kOk);
  size_t total = 0;
  EXPECT_EQ(writer.finish(&total), Status::kOk);
  EXPECT_EQ(total, out.size());
  return out;
}

Status open(const std::vector<uint8_t>& b, BlobReader* reader) {
  return reader->open(ByteSpan(b.data(), b.size()), kMagic, kVersion);
}

// Recomputes the blob CRC, so that a structural defect is what the reader meets.
void reseal(std::vector<uint8_t>& b) { store_le32(&b[12], blob_crc(b.data(), b.size())); }

TEST(Blob, RoundTripFindsSections) {
  const std::vector<uint8_t> b = make_blob();
  BlobReader reader;
  ASSERT_EQ(open(b, &reader), Status::kOk);
  EXPECT_EQ(reader.section_count(), 2);
  ByteSpan meta;
  ASSERT_EQ(reader.find(fourcc("META"), &meta), Status::kOk);
  EXPECT_STREQ(reinterpret_cast<const char*>(meta.data()), "hello");
  ByteSpan w;
  ASSERT_EQ(reader.find(fourcc("WGHT"), &w), Status::kOk);
  EXPECT_EQ(w.size(), 40u);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(w.data()) % kBlobAlignment,
            reinterpret_cast<uintptr_t>(b.data()) % kBlobAlignment);
  EXPECT_EQ(reader.find(fourcc("NONE"), &w), Status::kNotFound);
}

TEST(Blob, EveryTruncationIsRejected) {
  const std::vector<uint8_t> b = make_blob();
  for (size_t n = 0; n < b.size(); ++n) {
    BlobReader reader;
    std::vector<uint8_t> cut(b.begin(), b.begin() + static_cast<long>(n));
    const Status s = open(cut, &reader);
    EXPECT_EQ(s, Status::kTruncated) << "length " << n;
    EXPECT_FALSE(reader.is_open());
  }
}

TEST(Blob, EverySingleBitFlipIsRejected) {
  const std::vector<uint8_t> b = make_blob();
  for (size_t i = 0; i < b.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> d = b;
      d[i] ^= static_cast<uint8_t>(1u << bit);
      BlobReader reader;
      EXPECT_NE(open(d, &reader), Status::kOk) << "byte " << i << " bit " << bit;
    }
  }
}

TEST(Blob, WrongMagicAndVersionAreNamed) {
  const std::vector<uint8_t> b = make_blob();
  BlobReader reader;
  EXPECT_EQ(reader.open(ByteSpan(b.data(), b.size()), fourcc("XXXX"), kVersion), Status::kBadMagic);
  EXPECT_EQ(reader.open(ByteSpan(b.data(), b.size()), kMagic, kVersion + 1), Status::kUnsupportedVersion);
  EXPECT_STREQ(reader.error().message, "format version not supported by this build");
}

TEST(Blob, StructuralDefectsBehindAValidCrcAreRejected) {
  BlobReader reader;
  {  // a section that points past the end
    std::vector<uint8_t> d = make_blob();
    store_le32(&d[32 + 16 + 8], 4096);
    reseal(d);
    EXPECT_EQ(open(d, &reader), Status::kCorrupt);
    EXPECT_EQ(reader.error().section, 1);
  }
  {  // overlapping sections
    std::vector<uint8_t> d = make_blob();
    store_le32(&d[32 + 16 + 4], load_le32(&d[32 + 4]));
    reseal(d);
    EXPECT_EQ(open(d, &reader), Status::kCorrupt);
  }
  {  // misaligned offset
    std::vector<uint8_t> d = make_blob();
    store_le32(&d[32 + 4], load_le32(&d[32 + 4]) + 1);
    reseal(d);
    EXPECT_EQ(open(d, &reader), Status::kCorrupt);
  }
  {  // a section count that does not fit
    std::vector<uint8_t> d = make_blob();
    store_le16(&d[6], 200);
    reseal(d);
    EXPECT_EQ(open(d, &reader), Status::kCorrupt);
  }
  {  // trailing garbage
    std::vector<uint8_t> d = make_blob();
    d.push_back(0);
    EXPECT_EQ(open(d, &reader), Status::kCorrupt);
  }
}

TEST(BlobWriter, RefusesMisuse) {
  std::vector<uint8_t> small(40);
  BlobWriter tiny(MutableByteSpan(small.data(), small.size()), kMagic, kVersion, 2);  // table does not fit
  EXPECT_EQ(tiny.add_section(1, "x", 1), Status::kCapacityExceeded);
  std::vector<uint8_t> out(256);
  BlobWriter w(MutableByteSpan(out.data(), out.size()), kMagic, kVersion, 2);
  ASSERT_EQ(w.add_section(1, "x", 1), Status::kOk);
  EXPECT_EQ(w.add_section(1, "y", 1), Status::kInvalidArgument);  // duplicate type
  size_t total = 0;
  EXPECT_EQ(w.finish(&total), Status::kInvalidArgument);  // one section missing
  ASSERT_EQ(w.add_section(2, "y", 1), Status::kOk);
  EXPECT_EQ(w.add_section(3, "z", 1), Status::kCapacityExceeded);
  EXPECT_EQ(w.finish(&total), Status::kOk);
}

TEST(ByteReader, ReadsLittleEndianAndFailsOnceShort) {
  const uint8_t data[7] = {0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07};
  ByteReader r(ByteSpan(data, sizeof(data)));
  EXPECT_EQ(r.u16(), 0x0201u);
  EXPECT_EQ(r.u32(), 0x06050403u);
  EXPECT_EQ(r.status(), Status::kOk);
  EXPECT_EQ(r.u32(), 0u);
  EXPECT_EQ(r.status(), Status::kTruncated);
  EXPECT_EQ(r.u8(), 0u);  // stays failed
  EXPECT_EQ(r.remaining(), 0u);
}

}  // namespace
}  // namespace xd
