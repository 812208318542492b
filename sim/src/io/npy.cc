#include "xd/sim/npy.h"

#include <cstring>

#include "xd/rtcore/byte_reader.h"

namespace xd::sim {
namespace {

constexpr uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
constexpr size_t kMaxHeaderBytes = 1 << 16;

Status fail(std::string* error, Status s, const std::string& message) {
  if (error != nullptr) *error = message;
  return s;
}

// A cursor over the header's Python dict literal, e.g.
// {'descr': '<f4', 'fortran_order': False, 'shape': (1000, 2), }
class DictCursor {
 public:
  explicit DictCursor(const std::string& text) : s_(text) {}
  void space() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\n' || s_[p_] == '\t')) ++p_;
  }
  bool eat(char c) {
    space();
    if (p_ < s_.size() && s_[p_] == c) {
      ++p_;
      return true;
    }
    return false;
  }
  bool quoted(std::string* out) {
    space();
    if (p_ >= s_.size() || (s_[p_] != '\'' && s_[p_] != '"')) return false;
    const char q = s_[p_++];
    const size_t end = s_.find(q, p_);
    if (end == std::string::npos) return false;
    *out = s_.substr(p_, end - p_);
    p_ = end + 1;
    return true;
  }
  bool word(const char* w) {
    space();
    const size_t n = std::strlen(w);
    if (s_.compare(p_, n, w) != 0) return false;
    p_ += n;
    return true;
  }
  bool integer(uint64_t* out) {
    space();
    if (p_ >= s_.size() || s_[p_] < '0' || s_[p_] > '9') return false;
    uint64_t v = 0;
    while (p_ < s_.size() && s_[p_] >= '0' && s_[p_] <= '9') {
      if (v > (UINT64_MAX - 9) / 10) return false;
      v = v * 10 + static_cast<uint64_t>(s_[p_++] - '0');
    }
    *out = v;
    return true;
  }

 private:
  const std::string& s_;
  size_t p_ = 0;
};

bool dtype_from_descr(const std::string& d, NpyDtype* out) {
  struct Entry {
    const char* descr;
    NpyDtype dtype;
  };
  static const Entry kEntries[] = {{"<f4", NpyDtype::kFloat32}, {"<f8", NpyDtype::kFloat64},
                                   {"|b1", NpyDtype::kBool},    {"|u1", NpyDtype::kUint8},
                                   {"<i4", NpyDtype::kInt32},   {"<i8", NpyDtype::kInt64}};
  for (const Entry& e : kEntries) {
    if (d == e.descr) {
      *out = e.dtype;
      return true;
    }
  }
  return false;
}

}  // namespace

const char* npy_descr(NpyDtype t) {
  switch (t) {
    case NpyDtype::kFloat32: return "<f4";
    case NpyDtype::kFloat64: return "<f8";
    case NpyDtype::kBool: return "|b1";
    case NpyDtype::kUint8: return "|u1";
    case NpyDtype::kInt32: return "<i4";
    case NpyDtype::kInt64: return "<i8";
  }
  return "?";
}

size_t npy_item_bytes(NpyDtype t) {
  switch (t) {
    case NpyDtype::kFloat32: case NpyDtype::kInt32: return 4;
    case NpyDtype::kFloat64: case NpyDtype::kInt64: return 8;
    case NpyDtype::kBool: case NpyDtype::kUint8: return 1;
  }
  return 1;
}

uint64_t NpyArray::elements() const {
  uint64_t n = 1;
  for (uint64_t d : shape) n *= d;
  return n;
}

std::vector<uint8_t> encode_npy(NpyDtype dtype, const std::vector<uint64_t>& shape, const void* data) {
  std::string dict = std::string("{'descr': '") + npy_descr(dtype) + "', 'fortran_order': False, 'shape': (";
  uint64_t elements = 1;
  for (size_t k = 0; k < shape.size(); ++k) {
    dict += std::to_string(shape[k]);
    dict += shape.size() == 1 ? "," : (k + 1 < shape.size() ? ", " : "");
    elements *= shape[k];
  }
  dict += "), }";
  // magic(6) + version(2) + length(2) + dict + spaces + '\n' is a multiple of 64.
  size_t header = 10 + dict.size() + 1;
  dict.append((64 - header % 64) % 64, ' ');
  dict.push_back('\n');
  std::vector<uint8_t> out(kMagic, kMagic + 6);
  out.push_back(1);
  out.push_back(0);
  out.push_back(static_cast<uint8_t>(dict.size()));
  out.push_back(static_cast<uint8_t>(dict.size() >> 8));
  out.insert(out.end(), dict.begin(), dict.end());
  const size_t bytes = static_cast<size_t>(elements * npy_item_bytes(dtype));
  const uint8_t* p = static_cast<const uint8_t*>(data);
  if (bytes > 0) out.insert(out.end(), p, p + bytes);
  return out;
}

Status decode_npy(ByteSpan file, NpyArray* out, std::string* error) {
  if (file.size() < 10 || std::memcmp(file.data(), kMagic, 6) != 0) {
    return fail(error, Status::kBadMagic, "not a .npy array (bad magic)");
  }
  const uint8_t major = file.data()[6];
  size_t header_len = 0, header_at = 0;
  if (major == 1) {
    header_len = load_le16(file.data() + 8);
    header_at = 10;
  } else if (major == 2 || major == 3) {
    if (file.size() < 12) return fail(error, Status::kTruncated, ".npy header is truncated");
    header_len = load_le32(file.data() + 8);
    header_at = 12;
  } else {
    return fail(error, Status::kUnsupportedVersion, ".npy format version " + std::to_string(major) + " is not read");
  }
  if (header_len > kMaxHeaderBytes || header_len > file.size() - header_at) {
    return fail(error, Status::kTruncated, ".npy header runs past the end of the data");
  }
  const std::string dict(reinterpret_cast<const char*>(file.data() + header_at), header_len);
  DictCursor c(dict);
  std::string descr;
  bool have_descr = false, have_order = false, have_shape = false, fortran = false;
  std::vector<uint64_t> shape;
  if (!c.eat('{')) return fail(error, Status::kCorrupt, ".npy header is not a dict");
  while (!c.eat('}')) {
    std::string key;
    if (!c.quoted(&key) || !c.eat(':')) return fail(error, Status::kCorrupt, ".npy header: bad key");
    if (key == "descr") {
      if (!c.quoted(&descr)) return fail(error, Status::kCorrupt, ".npy header: descr is not a string");
      have_descr = true;
    } else if (key == "fortran_order") {
      if (c.word("True")) {
        fortran = true;
      } else if (!c.word("False")) {
        return fail(error, Status::kCorrupt, ".npy header: fortran_order is not True/False");
      }
      have_order = true;
    } else if (key == "shape") {
      if (!c.eat('(')) return fail(error, Status::kCorrupt, ".npy header: shape is not a tuple");
      while (!c.eat(')')) {
        uint64_t d = 0;
        if (!c.integer(&d) || shape.size() >= 8) return fail(error, Status::kCorrupt, ".npy header: bad shape");
        shape.push_back(d);
        if (!c.eat(',')) {
          if (!c.eat(')')) return fail(error, Status::kCorrupt, ".npy header: bad shape");
          break;
        }
      }
      have_shape = true;
    } else {
      return fail(error, Status::kCorrupt, ".npy header: unknown key '" + key + "'");
    }
    if (!c.eat(',')) {
      if (!c.eat('}')) return fail(error, Status::kCorrupt, ".npy header: expected ',' or '}'");
      break;
    }
  }
  if (!have_descr || !have_order || !have_shape) {
    return fail(error, Status::kCorrupt, ".npy header lacks descr, fortran_order or shape");
  }
  NpyArray result;
  if (!dtype_from_descr(descr, &result.dtype)) {
    return fail(error, Status::kUnsupported, ".npy dtype '" + descr + "' is not read (only <f4 <f8 |b1 |u1 <i4 <i8)");
  }
  if (fortran && shape.size() > 1) return fail(error, Status::kUnsupported, ".npy in Fortran order is not read");
  // Element count and byte size, without overflow.
  uint64_t elements = 1;
  for (uint64_t d : shape) {
    if (d != 0 && elements > (1ull << 40) / d) return fail(error, Status::kCorrupt, ".npy shape is absurdly large");
    elements *= d;
  }
  const uint64_t bytes = elements * npy_item_bytes(result.dtype);
  const size_t data_at = header_at + header_len;
  if (bytes > file.size() - data_at) {
    return fail(error, Status::kTruncated, ".npy data is shorter than its shape says");
  }
  result.shape = std::move(shape);
  result.data = file.subspan(data_at, static_cast<size_t>(bytes));
  *out = std::move(result);
  return Status::kOk;
}

}  // namespace xd::sim
