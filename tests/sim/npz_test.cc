// The OGBench-compatible npz format, .npy headers and the zip reader.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>

#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"
#include "xd/sim/dataset_gen.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/npy.h"
#include "xd/sim/zip.h"

namespace xd::sim {
namespace {

Dataset small_dataset() {
  DatasetRecipe r = ogbench_recipe(MazeKind::kLarge, DatasetKind::kNavigate);
  r.episodes = 3;
  r.rows_per_episode = 40;
  Dataset d;
  EXPECT_EQ(generate_dataset(MazeKind::kLarge, r, 5, &d), Status::kOk);
  return d;
}

// A raw-deflate copy of `in` (what np.savez_compressed stores).
std::vector<uint8_t> deflate_raw(const std::vector<uint8_t>& in) {
  z_stream z;
  std::memset(&z, 0, sizeof(z));
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::vector<uint8_t> out(deflateBound(&z, in.size()));
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

// A one-member zip with method 8, written by hand as a real deflating archiver would.
std::vector<uint8_t> deflated_zip(const std::vector<ZipMemberView>& members) {
  std::vector<uint8_t> out, central;
  auto put16 = [](std::vector<uint8_t>* v, uint16_t x) { v->push_back(x & 0xff); v->push_back(x >> 8); };
  auto put32 = [&](std::vector<uint8_t>* v, uint32_t x) { put16(v, x & 0xffff); put16(v, x >> 16); };
  for (const ZipMemberView& m : members) {
    const std::vector<uint8_t> raw(m.data.begin(), m.data.end());
    const std::vector<uint8_t> packed = deflate_raw(raw);
    const uint32_t crc = xd::crc32(raw.data(), raw.size());
    const uint32_t offset = static_cast<uint32_t>(out.size());
    put32(&out, 0x04034b50); put16(&out, 20); put16(&out, 0); put16(&out, 8); put16(&out, 0); put16(&out, 33);
    put32(&out, crc); put32(&out, static_cast<uint32_t>(packed.size())); put32(&out, static_cast<uint32_t>(raw.size()));
    put16(&out, static_cast<uint16_t>(m.name.size())); put16(&out, 0);
    out.insert(out.end(), m.name.begin(), m.name.end());
    out.insert(out.end(), packed.begin(), packed.end());
    put32(&central, 0x02014b50); put16(&central, 20); put16(&central, 20); put16(&central, 0); put16(&central, 8);
    put16(&central, 0); put16(&central, 33); put32(&central, crc); put32(&central, static_cast<uint32_t>(packed.size()));
    put32(&central, static_cast<uint32_t>(raw.size())); put16(&central, static_cast<uint16_t>(m.name.size()));
    put16(&central, 0); put16(&central, 0); put16(&central, 0); put16(&central, 0); put32(&central, 0);
    put32(&central, offset);
    central.insert(central.end(), m.name.begin(), m.name.end());
  }
  const uint32_t central_at = static_cast<uint32_t>(out.size());
  out.insert(out.end(), central.begin(), central.end());
  put32(&out, 0x06054b50); put16(&out, 0); put16(&out, 0);
  put16(&out, static_cast<uint16_t>(members.size())); put16(&out, static_cast<uint16_t>(members.size()));
  put32(&out, static_cast<uint32_t>(central.size())); put32(&out, central_at); put16(&out, 0);
  return out;
}

TEST(Npy, HeaderIsWhatNumpyWrites) {
  const float data[6] = {1, 2, 3, 4, 5, 6};
  const std::vector<uint8_t> npy = encode_npy(NpyDtype::kFloat32, {3, 2}, data);
  const size_t header_len = load_le16(npy.data() + 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  const std::string header(reinterpret_cast<const char*>(npy.data() + 10), header_len);
  EXPECT_EQ(header.rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 2), }", 0), 0u);
  EXPECT_EQ(header.back(), '\n');
  NpyArray a;
  ASSERT_EQ(decode_npy(ByteSpan(npy.data(), npy.size()), &a, nullptr), Status::kOk);
  EXPECT_EQ(a.shape, (std::vector<uint64_t>{3, 2}));
  EXPECT_EQ(std::memcmp(a.data.data(), data, sizeof(data)), 0);
  // 1-D shapes carry the trailing comma: (5,)
  const uint8_t flags[5] = {0, 1, 0, 0, 1};
  const std::vector<uint8_t> b = encode_npy(NpyDtype::kBool, {5}, flags);
  EXPECT_NE(std::string(b.begin(), b.end()).find("'shape': (5,)"), std::string::npos);
}

TEST(Npy, RejectsBadHeaders) {
  const float data[2] = {1, 2};
  std::vector<uint8_t> npy = encode_npy(NpyDtype::kFloat32, {2}, data);
  NpyArray a;
  std::string error;
  std::vector<uint8_t> big_endian = npy;
  big_endian[10 + std::string(npy.begin() + 10, npy.end()).find("<f4")] = '>';
  EXPECT_EQ(decode_npy(ByteSpan(big_endian.data(), big_endian.size()), &a, &error), Status::kUnsupported);
  EXPECT_EQ(decode_npy(ByteSpan(npy.data(), npy.size() - 1), &a, &error), Status::kTruncated);
  std::vector<uint8_t> v9 = npy;
  v9[6] = 9;
  EXPECT_EQ(decode_npy(ByteSpan(v9.data(), v9.size()), &a, &error), Status::kUnsupportedVersion);
  std::vector<uint8_t> magic = npy;
  magic[1] = 'X';
  EXPECT_EQ(decode_npy(ByteSpan(magic.data(), magic.size()), &a, &error), Status::kBadMagic);
}

TEST(Npz, RoundTripKeysAndTerminals) {
  const Dataset d = small_dataset();
  std::vector<uint8_t> bytes;
  ASSERT_EQ(encode_npz(d, &bytes, nullptr), Status::kOk);
  std::vector<ZipMember> members;
  ASSERT_EQ(read_zip(ByteSpan(bytes.data(), bytes.size()), UINT64_MAX, &members, nullptr), Status::kOk);
  ASSERT_EQ(members.size(), 3u);
  EXPECT_EQ(members[0].name, "observations.npy");
  EXPECT_EQ(members[1].name, "actions.npy");
  EXPECT_EQ(members[2].name, "terminals.npy");
  NpyArray t;
  ASSERT_EQ(decode_npy(ByteSpan(members[2].data.data(), members[2].data.size()), &t, nullptr), Status::kOk);
  EXPECT_EQ(t.dtype, NpyDtype::kBool);
  for (uint64_t r = 0; r < t.shape[0]; ++r) {
    const bool last = r == 39 || r == 79 || r == 119;
    EXPECT_EQ(t.data.data()[r] != 0, last) << "row " << r;
  }
  Dataset back;
  std::string error;
  ASSERT_EQ(decode_npz(ByteSpan(bytes.data(), bytes.size()), &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.observations, d.observations);
  EXPECT_EQ(back.actions, d.actions);
  EXPECT_EQ(back.episode_ends, d.episode_ends);
}

TEST(Npz, ReadsDeflatedArchivesLikeSavezCompressed) {
  const Dataset d = small_dataset();
  std::vector<uint8_t> terminals(d.rows(), 0);
  for (uint32_t e : d.episode_ends) terminals[e - 1] = 1;
  const std::vector<uint8_t> obs = encode_npy(NpyDtype::kFloat32, {d.rows(), 2}, d.observations.data());
  // float64 actions, as some tools save them: converted on import.
  std::vector<double> actions64(d.actions.begin(), d.actions.end());
  const std::vector<uint8_t> act = encode_npy(NpyDtype::kFloat64, {d.rows(), 2}, actions64.data());
  const std::vector<uint8_t> term = encode_npy(NpyDtype::kBool, {d.rows()}, terminals.data());
  const std::vector<float> qpos(d.rows() * 2, 0.5f);
  const std::vector<uint8_t> extra = encode_npy(NpyDtype::kFloat32, {d.rows(), 2}, qpos.data());
  const std::vector<uint8_t> zip = deflated_zip({{"qpos.npy", ByteSpan(extra.data(), extra.size())},
                                                 {"observations.npy", ByteSpan(obs.data(), obs.size())},
                                                 {"actions.npy", ByteSpan(act.data(), act.size())},
                                                 {"terminals.npy", ByteSpan(term.data(), term.size())}});
  Dataset back;
  std::string error;
  ASSERT_EQ(decode_npz(ByteSpan(zip.data(), zip.size()), &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.observations, d.observations);
  EXPECT_EQ(back.actions, d.actions);
  EXPECT_EQ(back.episode_ends, d.episode_ends);
}

TEST(Npz, RejectsCorruptTruncatedAndUnsupportedArchives) {
  const Dataset d = small_dataset();
  std::vector<uint8_t> bytes;
  ASSERT_EQ(encode_npz(d, &bytes, nullptr), Status::kOk);
  Dataset out;
  std::string error;
  for (size_t n = 0; n < bytes.size(); n += 97) {
    ASSERT_NE(decode_npz(ByteSpan(bytes.data(), n), &out, &error), Status::kOk) << "truncated to " << n;
  }
  // A flipped data byte fails the member's CRC.
  std::vector<uint8_t> flipped = bytes;
  flipped[400] ^= 1;
  EXPECT_EQ(decode_npz(ByteSpan(flipped.data(), flipped.size()), &out, &error), Status::kCorrupt);
  EXPECT_NE(error.find("CRC"), std::string::npos);
  // An unknown compression method (12 = bzip2) in the central directory.
  std::vector<uint8_t> bzip = bytes;
  const size_t central = load_le32(bzip.data() + bzip.size() - 6);
  store_le16(&bzip[central + 10], 12);
  EXPECT_EQ(decode_npz(ByteSpan(bzip.data(), bzip.size()), &out, &error), Status::kUnsupported);
  EXPECT_NE(error.find("method 12"), std::string::npos);
  // Terminals that do not close the last episode.
  std::vector<uint8_t> terminals(d.rows(), 0);
  ASSERT_GT(terminals.size(), 10u);
  terminals.at(10) = 1;
  const std::vector<uint8_t> obs = encode_npy(NpyDtype::kFloat32, {d.rows(), 2}, d.observations.data());
  const std::vector<uint8_t> act = encode_npy(NpyDtype::kFloat32, {d.rows(), 2}, d.actions.data());
  const std::vector<uint8_t> term = encode_npy(NpyDtype::kBool, {d.rows()}, terminals.data());
  std::vector<uint8_t> zip;
  ASSERT_EQ(write_stored_zip({{"observations.npy", ByteSpan(obs.data(), obs.size())},
                              {"actions.npy", ByteSpan(act.data(), act.size())},
                              {"terminals.npy", ByteSpan(term.data(), term.size())}},
                             &zip, nullptr),
            Status::kOk);
  EXPECT_EQ(decode_npz(ByteSpan(zip.data(), zip.size()), &out, &error), Status::kCorrupt);
  EXPECT_NE(error.find("last row"), std::string::npos);
  // Missing member.
  ASSERT_EQ(write_stored_zip({{"observations.npy", ByteSpan(obs.data(), obs.size())}}, &zip, nullptr), Status::kOk);
  EXPECT_EQ(decode_npz(ByteSpan(zip.data(), zip.size()), &out, &error), Status::kNotFound);
  EXPECT_NE(error.find("actions.npy"), std::string::npos);
}

// (Found by fuzz_sim_io after the move to libzip: an 885-byte archive declaring a 3.5 GB member
// made the reader allocate it.) A member larger than its compressed bytes can hold is corrupt,
// refused before any allocation.
TEST(Npz, AMemberDeclaringMoreThanItCanHoldIsRefusedUnallocated) {
  const std::vector<uint8_t> payload(100, 7);
  std::vector<uint8_t> zip;
  ASSERT_EQ(write_stored_zip({{"observations.npy", ByteSpan(payload.data(), payload.size())}}, &zip, nullptr),
            Status::kOk);
  const size_t central = load_le32(zip.data() + zip.size() - 6);
  store_le32(&zip[central + 24], 0xD0000000u);  // uncompressed size in the central directory
  store_le32(&zip[22], 0xD0000000u);            // and in the local header
  std::vector<ZipMember> members;
  std::string error;
  EXPECT_EQ(read_zip(ByteSpan(zip.data(), zip.size()), UINT64_MAX, &members, &error), Status::kCorrupt);
  EXPECT_NE(error.find("declares 3489660928 bytes"), std::string::npos) << error;
}

// A deflate bomb: every member within deflate's ratio, their sum over the caller's limit. It is
// refused before the member that crosses the limit is allocated (a 2 MB archive took 4.5 GB).
TEST(Npz, ADeflateBombIsRefusedAgainstTheTotalLimit) {
  const std::vector<uint8_t> zeros(3u << 20, 0);  // 3 MiB each, deflated to a few KB
  const std::vector<uint8_t> zip = deflated_zip(
      {{"a.npy", ByteSpan(zeros.data(), zeros.size())}, {"b.npy", ByteSpan(zeros.data(), zeros.size())}});
  ASSERT_LT(zip.size(), 64u << 10);
  std::vector<ZipMember> members;
  std::string error;
  EXPECT_EQ(read_zip(ByteSpan(zip.data(), zip.size()), 4u << 20, &members, &error), Status::kOutOfRange);
  EXPECT_NE(error.find("member b.npy: the members decompress to more than the limit of 4194304 bytes"),
            std::string::npos)
      << error;
  EXPECT_EQ(read_zip(ByteSpan(zip.data(), zip.size()), 6u << 20, &members, &error),
            Status::kOk);  // exactly fits
}

}  // namespace
}  // namespace xd::sim
