// .npz archives through libzip (Debian libzip-dev): it does the ZIP format, zip64, inflate and
// the CRC check; this file keeps the project's contract (zip.h): members in order, stored and
// deflated only, a fixed timestamp when writing, limits, and an error that says what and where.
#include "xd/sim/zip.h"

#include <zip.h>

#include <memory>

namespace xd::sim {
namespace {

constexpr uint64_t kMaxMembers = 1000;
constexpr uint64_t kMaxMemberBytes = uint64_t{4} << 30;
constexpr size_t kEndRecordBytes = 22;  // the smallest archive: an end-of-central-directory record
constexpr uint64_t kMaxDeflateRatio = 1032;                 // deflate's largest expansion (RFC 1951 blocks)
constexpr uint16_t kDosDate1980 = (0 << 9) | (1 << 5) | 1;  // 1980-01-01

Status fail(std::string* error, Status s, const std::string& why) {
  if (error != nullptr) *error = why;
  return s;
}

struct ArchiveCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
using Archive = std::unique_ptr<zip_t, ArchiveCloser>;

Status status_of(int zip_error_code) {
  switch (zip_error_code) {
    case ZIP_ER_NOZIP: return Status::kBadMagic;
    case ZIP_ER_COMPNOTSUPP:
    case ZIP_ER_ENCRNOTSUPP:
    case ZIP_ER_MULTIDISK: return Status::kUnsupported;
    case ZIP_ER_EOF: return Status::kTruncated;
    default: return Status::kCorrupt;
  }
}

std::string message_of(zip_error_t* e) { return zip_error_strerror(e); }

}  // namespace

Status write_stored_zip(const std::vector<ZipMemberView>& members, std::vector<uint8_t>* out, std::string* error) {
  out->clear();
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &err);
  if (buffer == nullptr) return fail(error, Status::kIoError, "zip: " + message_of(&err));
  zip_source_keep(buffer);  // the bytes are read back after zip_close
  zip_t* za = zip_open_from_source(buffer, ZIP_TRUNCATE, &err);
  if (za == nullptr) {
    zip_source_free(buffer);
    return fail(error, Status::kIoError, "zip: " + message_of(&err));
  }
  Status result = Status::kOk;
  std::string why;
  for (const ZipMemberView& m : members) {
    if (m.data.size() >= (uint64_t{1} << 32)) {
      result = Status::kOutOfRange;
      why = "member " + m.name + " is 4 GiB or more (zip64 is not written)";
      break;
    }
    zip_source_t* s = zip_source_buffer(za, m.data.data(), m.data.size(), 0);
    const zip_int64_t index = s == nullptr ? -1 : zip_file_add(za, m.name.c_str(), s, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      if (s != nullptr) zip_source_free(s);
      result = Status::kIoError;
      why = "zip: cannot add " + m.name + ": " + zip_strerror(za);
      break;
    }
    // Stored, and 1980-01-01 00:00: equal inputs give equal bytes.
    if (zip_set_file_compression(za, static_cast<zip_uint64_t>(index), ZIP_CM_STORE, 0) != 0 ||
        zip_file_set_dostime(za, static_cast<zip_uint64_t>(index), 0, kDosDate1980, 0) != 0) {
      result = Status::kIoError;
      why = "zip: " + std::string(zip_strerror(za));
      break;
    }
  }
  if (result != Status::kOk) {
    zip_discard(za);
    zip_source_free(buffer);
    return fail(error, result, why);
  }
  if (zip_close(za) != 0) {
    why = "zip: " + std::string(zip_strerror(za));
    zip_discard(za);
    zip_source_free(buffer);
    return fail(error, Status::kIoError, why);
  }
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_source_stat(buffer, &st) == 0 && zip_source_open(buffer) == 0) {
    out->resize(static_cast<size_t>(st.size));
    const zip_int64_t n = zip_source_read(buffer, out->data(), out->size());
    zip_source_close(buffer);
    if (n != static_cast<zip_int64_t>(out->size())) result = Status::kIoError;
  } else {
    result = Status::kIoError;
  }
  zip_source_free(buffer);
  return result == Status::kOk ? Status::kOk : fail(error, result, "zip: cannot read the archive back");
}

Status read_zip(ByteSpan archive, uint64_t max_total_bytes, std::vector<ZipMember>* out, std::string* error) {
  out->clear();
  if (archive.size() < kEndRecordBytes) {
    return fail(error, Status::kTruncated,
                std::to_string(archive.size()) + " bytes: shorter than a ZIP end-of-central-directory record");
  }
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(archive.data(), archive.size(), 0, &err);
  if (src == nullptr) return fail(error, Status::kIoError, "zip: " + message_of(&err));
  Archive za(zip_open_from_source(src, ZIP_RDONLY, &err));
  if (za == nullptr) {
    const int code = zip_error_code_zip(&err);
    const std::string why = "not a readable ZIP archive: " + message_of(&err);
    zip_source_free(src);
    zip_error_fini(&err);
    return fail(error, status_of(code), why);
  }
  const zip_int64_t count = zip_get_num_entries(za.get(), 0);
  if (count < 0 || static_cast<uint64_t>(count) > kMaxMembers) {
    return fail(error, Status::kUnsupported, "more than 1000 members");
  }
  uint64_t total_bytes = 0;  // decompressed, over the members so far
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    if (zip_stat_index(za.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0) {
      return fail(error, Status::kCorrupt, "member " + std::to_string(i) + ": " + zip_strerror(za.get()));
    }
    const std::string name = (st.valid & ZIP_STAT_NAME) != 0 && st.name != nullptr ? st.name : "?";
    if ((st.valid & ZIP_STAT_ENCRYPTION_METHOD) != 0 && st.encryption_method != ZIP_EM_NONE) {
      return fail(error, Status::kUnsupported, "member " + name + " is encrypted");
    }
    if ((st.valid & ZIP_STAT_COMP_METHOD) != 0 && st.comp_method != ZIP_CM_STORE && st.comp_method != ZIP_CM_DEFLATE) {
      return fail(error, Status::kUnsupported,
                  "member " + name + ": compression method " + std::to_string(st.comp_method) +
                      " (only 0 stored and 8 deflated)");
    }
    if ((st.valid & ZIP_STAT_SIZE) == 0 || (st.valid & ZIP_STAT_COMP_SIZE) == 0 ||
        st.size > kMaxMemberBytes) {
      return fail(error, Status::kUnsupported, "member " + name + ": size unknown or over 4 GiB");
    }
    // What the member can really hold, before anything is allocated: a stored member is its
    // compressed bytes, and deflate expands at most 1032:1. (Found by fuzz_sim_io: an 885-byte
    // archive declaring a 3.5 GB member.)
    const uint64_t comp = st.comp_size <= archive.size() ? st.comp_size : archive.size();
    const uint64_t can_hold = st.comp_method == ZIP_CM_STORE ? comp : comp * kMaxDeflateRatio + 64;
    if (st.size > can_hold) {
      return fail(error, Status::kCorrupt,
                  "member " + name + " declares " + std::to_string(st.size) + " bytes, more than its " +
                      std::to_string(st.comp_size) + " compressed bytes can hold");
    }
    // A deflate bomb within the ratio: each member plausible, their sum not.
    total_bytes += st.size;
    if (total_bytes > max_total_bytes) {
      return fail(error, Status::kOutOfRange,
                  "member " + name + ": the members decompress to more than the limit of " +
                      std::to_string(max_total_bytes) + " bytes");
    }
    zip_file_t* f = zip_fopen_index(za.get(), static_cast<zip_uint64_t>(i), 0);
    if (f == nullptr) {
      zip_error_t* e = zip_get_error(za.get());
      return fail(error, status_of(zip_error_code_zip(e)), "member " + name + ": " + zip_error_strerror(e));
    }
    ZipMember m;
    m.name = name;
    m.data.resize(static_cast<size_t>(st.size));
    // Read to the end and one byte past it: libzip checks the CRC when the member ends.
    zip_int64_t got = m.data.empty() ? 0 : zip_fread(f, m.data.data(), m.data.size());
    uint8_t extra = 0;
    const zip_int64_t past = got == static_cast<zip_int64_t>(m.data.size()) ? zip_fread(f, &extra, 1) : 0;
    if (got != static_cast<zip_int64_t>(m.data.size()) || past != 0) {
      zip_error_t* e = zip_file_get_error(f);
      const int code = zip_error_code_zip(e);
      const std::string why = code == ZIP_ER_CRC ? "member " + name + ": CRC mismatch"
                                                 : "member " + name + ": " + zip_error_strerror(e);
      zip_fclose(f);
      return fail(error, code == ZIP_ER_COMPNOTSUPP ? Status::kUnsupported : Status::kCorrupt, why);
    }
    zip_fclose(f);
    out->push_back(std::move(m));
  }
  return Status::kOk;
}

}  // namespace xd::sim
