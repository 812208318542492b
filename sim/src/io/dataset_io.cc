#include "xd/sim/dataset_io.h"

#include "xd/host/atomic_file.h"
#include "xd/host/file_reader.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/sim/npy.h"
#include "xd/sim/zip.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "dataset_io copies float32 arrays as little-endian bytes"
#endif

namespace xd::sim {
namespace {

constexpr uint32_t kMagic = fourcc("XDDS");
constexpr uint16_t kVersion = 1;
constexpr uint32_t kMeta = fourcc("META");
constexpr uint32_t kObservations = fourcc("OBSV");
constexpr uint32_t kActions = fourcc("ACTN");
constexpr uint32_t kEnds = fourcc("ENDS");
constexpr uint32_t kMaxDim = 4096;
constexpr uint64_t kMaxRows = 1ull << 31;
constexpr size_t kMaxEnvBytes = 255;

Status fail(std::string* error, Status s, const std::string& message) {
  if (error != nullptr) *error = message;
  return s;
}

bool all_finite(const std::vector<float>& v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

// Episode ends from terminal flags: each true row closes an episode.
Status ends_from_terminals(const NpyArray& t, uint64_t rows, std::vector<uint32_t>* ends, std::string* error) {
  if (t.dtype != NpyDtype::kBool && t.dtype != NpyDtype::kUint8) {
    return fail(error, Status::kUnsupported, "terminals.npy must be bool (|b1) or uint8");
  }
  if (t.shape.size() != 1 || t.shape[0] != rows) {
    return fail(error, Status::kCorrupt, "terminals.npy must have one entry per observation row");
  }
  ends->clear();
  for (uint64_t r = 0; r < rows; ++r) {
    if (t.data.data()[r] != 0) ends->push_back(static_cast<uint32_t>(r + 1));
  }
  if (ends->empty() || ends->back() != rows) {
    return fail(error, Status::kCorrupt, "terminals.npy must be true on the last row (it ends the last episode)");
  }
  return Status::kOk;
}

// A (rows x dim) float32 or float64 array, converted to float32.
Status read_matrix(const NpyArray& a, const char* name, std::vector<float>* out, uint64_t* rows, uint32_t* dim,
                   std::string* error) {
  if (a.dtype != NpyDtype::kFloat32 && a.dtype != NpyDtype::kFloat64) {
    return fail(error, Status::kUnsupported, std::string(name) + " must be float32 or float64");
  }
  if (a.shape.size() != 2 || a.shape[1] == 0 || a.shape[1] > kMaxDim || a.shape[0] == 0 || a.shape[0] > kMaxRows) {
    return fail(error, Status::kCorrupt, std::string(name) + " must be a (rows, dim) array, dim 1..4096");
  }
  *rows = a.shape[0];
  *dim = static_cast<uint32_t>(a.shape[1]);
  const size_t n = static_cast<size_t>(a.elements());
  out->resize(n);
  if (a.dtype == NpyDtype::kFloat32) {
    std::memcpy(out->data(), a.data.data(), n * sizeof(float));
  } else {
    for (size_t k = 0; k < n; ++k) {
      double v;
      std::memcpy(&v, a.data.data() + 8 * k, sizeof(v));
      (*out)[k] = static_cast<float>(v);
    }
  }
  return Status::kOk;
}

}  // namespace

bool parse_dataset_format(const char* name, DatasetFormat* out) {
  if (name == nullptr) return false;
  if (std::strcmp(name, "xdds") == 0) {
    *out = DatasetFormat::kXdds;
  } else if (std::strcmp(name, "npz") == 0) {
    *out = DatasetFormat::kNpz;
  } else {
    return false;
  }
  return true;
}

Status validate_dataset(const Dataset& d, std::string* error) {
  if (d.observation_dim == 0 || d.observation_dim > kMaxDim || d.action_dim == 0 || d.action_dim > kMaxDim) {
    return fail(error, Status::kInvalidArgument, "observation and action dims must be 1..4096");
  }
  if (d.observations.size() % d.observation_dim != 0) {
    return fail(error, Status::kInvalidArgument, "observations are not a whole number of rows");
  }
  const uint64_t rows = d.rows();
  if (rows == 0 || rows > kMaxRows) return fail(error, Status::kInvalidArgument, "a dataset needs 1..2^31 rows");
  if (d.actions.size() != rows * d.action_dim) {
    return fail(error, Status::kInvalidArgument, "actions and observations have different row counts");
  }
  if (d.episode_ends.empty() || d.episode_ends.back() != rows) {
    return fail(error, Status::kInvalidArgument, "the last episode must end at the last row");
  }
  for (size_t e = 0; e < d.episode_ends.size(); ++e) {
    if (d.episode_ends[e] <= d.episode_begin(e)) {
      return fail(error, Status::kInvalidArgument, "episode ends must be strictly ascending (episode " +
                                                       std::to_string(e) + ")");
    }
  }
  if (d.env.size() > kMaxEnvBytes) return fail(error, Status::kInvalidArgument, "env name longer than 255 bytes");
  if (!all_finite(d.observations) || !all_finite(d.actions)) {
    return fail(error, Status::kInvalidArgument, "observations and actions must be finite (no NaN or inf)");
  }
  return Status::kOk;
}

Status encode_xdds(const Dataset& d, std::vector<uint8_t>* out, std::string* error) {
  XD_RETURN_IF_ERROR(validate_dataset(d, error));
  std::vector<uint8_t> meta(20 + d.env.size());
  store_le32(&meta[0], d.observation_dim);
  store_le32(&meta[4], d.action_dim);
  store_le32(&meta[8], static_cast<uint32_t>(d.rows()));
  store_le32(&meta[12], static_cast<uint32_t>(d.episodes()));
  store_le32(&meta[16], static_cast<uint32_t>(d.env.size()));
  std::memcpy(meta.data() + 20, d.env.data(), d.env.size());
  const size_t lengths[4] = {meta.size(), d.observations.size() * 4, d.actions.size() * 4, d.episode_ends.size() * 4};
  const size_t total = BlobWriter::required_bytes(lengths, 4);
  if (total > 0xFFFFFFFFull) return fail(error, Status::kOutOfRange, "dataset larger than 4 GiB: use --format npz");
  out->assign(total, 0);
  BlobWriter w(MutableByteSpan(out->data(), out->size()), kMagic, kVersion, 4);
  XD_RETURN_IF_ERROR(w.add_section(kMeta, meta.data(), meta.size()));
  XD_RETURN_IF_ERROR(w.add_section(kObservations, d.observations.data(), lengths[1]));
  XD_RETURN_IF_ERROR(w.add_section(kActions, d.actions.data(), lengths[2]));
  XD_RETURN_IF_ERROR(w.add_section(kEnds, d.episode_ends.data(), lengths[3]));
  size_t written = 0;
  XD_RETURN_IF_ERROR(w.finish(&written));
  out->resize(written);
  return Status::kOk;
}

Status decode_xdds(ByteSpan bytes, Dataset* out, std::string* error) {
  BlobReader reader;
  const Status opened = reader.open(bytes, kMagic, kVersion);
  if (opened != Status::kOk) return fail(error, opened, std::string("xdds: ") + reader.error().message);
  ByteSpan meta, obs, act, ends;
  if (reader.find(kMeta, &meta) != Status::kOk || reader.find(kObservations, &obs) != Status::kOk ||
      reader.find(kActions, &act) != Status::kOk || reader.find(kEnds, &ends) != Status::kOk) {
    return fail(error, Status::kCorrupt, "xdds: a META, OBSV, ACTN or ENDS section is missing");
  }
  ByteReader m(meta);
  const uint32_t obs_dim = m.u32(), act_dim = m.u32(), rows = m.u32(), episodes = m.u32(), env_bytes = m.u32();
  if (m.status() != Status::kOk || env_bytes > kMaxEnvBytes || m.remaining() != env_bytes) {
    return fail(error, Status::kCorrupt, "xdds: META section has the wrong size");
  }
  const ByteSpan env = m.bytes(env_bytes);
  if (obs_dim == 0 || obs_dim > kMaxDim || act_dim == 0 || act_dim > kMaxDim || rows == 0 || rows > kMaxRows ||
      episodes == 0 || episodes > rows) {
    return fail(error, Status::kCorrupt, "xdds: META has impossible dims or counts");
  }
  if (obs.size() != 4ull * rows * obs_dim || act.size() != 4ull * rows * act_dim || ends.size() != 4ull * episodes) {
    return fail(error, Status::kCorrupt, "xdds: section sizes do not match META's counts");
  }
  Dataset d;
  d.env.assign(reinterpret_cast<const char*>(env.data()), env.size());
  d.observation_dim = obs_dim;
  d.action_dim = act_dim;
  d.observations.resize(static_cast<size_t>(rows) * obs_dim);
  d.actions.resize(static_cast<size_t>(rows) * act_dim);
  d.episode_ends.resize(episodes);
  std::memcpy(d.observations.data(), obs.data(), obs.size());
  std::memcpy(d.actions.data(), act.data(), act.size());
  std::memcpy(d.episode_ends.data(), ends.data(), ends.size());
  std::string why;
  if (validate_dataset(d, &why) != Status::kOk) return fail(error, Status::kCorrupt, "xdds: " + why);
  *out = std::move(d);
  return Status::kOk;
}

Status encode_npz(const Dataset& d, std::vector<uint8_t>* out, std::string* error) {
  XD_RETURN_IF_ERROR(validate_dataset(d, error));
  const uint64_t rows = d.rows();
  std::vector<uint8_t> terminals(static_cast<size_t>(rows), 0);
  for (uint32_t end : d.episode_ends) terminals[end - 1] = 1;
  const std::vector<uint8_t> obs = encode_npy(NpyDtype::kFloat32, {rows, d.observation_dim}, d.observations.data());
  const std::vector<uint8_t> act = encode_npy(NpyDtype::kFloat32, {rows, d.action_dim}, d.actions.data());
  const std::vector<uint8_t> term = encode_npy(NpyDtype::kBool, {rows}, terminals.data());
  const std::vector<ZipMemberView> members = {{"observations.npy", ByteSpan(obs.data(), obs.size())},
                                              {"actions.npy", ByteSpan(act.data(), act.size())},
                                              {"terminals.npy", ByteSpan(term.data(), term.size())}};
  return write_stored_zip(members, out, error);
}

Status decode_npz(ByteSpan bytes, Dataset* out, std::string* error) {
  std::vector<ZipMember> members;
  std::string why;
  const Status zs = read_zip(bytes, host::kMaxDatasetFileBytes, &members, &why);
  if (zs != Status::kOk) return fail(error, zs, "npz: " + why);
  const ZipMember* found[3] = {nullptr, nullptr, nullptr};
  const char* names[3] = {"observations.npy", "actions.npy", "terminals.npy"};
  for (const ZipMember& m : members) {
    for (int k = 0; k < 3; ++k) {
      if (m.name == names[k]) found[k] = &m;
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (found[k] == nullptr) return fail(error, Status::kNotFound, std::string("npz: no ") + names[k] + " member");
  }
  NpyArray arrays[3];
  for (int k = 0; k < 3; ++k) {
    const Status s = decode_npy(ByteSpan(found[k]->data.data(), found[k]->data.size()), &arrays[k], &why);
    if (s != Status::kOk) return fail(error, s, std::string("npz: ") + names[k] + ": " + why);
  }
  Dataset d;
  uint64_t obs_rows = 0, act_rows = 0;
  Status s = read_matrix(arrays[0], "observations", &d.observations, &obs_rows, &d.observation_dim, &why);
  if (s == Status::kOk) s = read_matrix(arrays[1], "actions", &d.actions, &act_rows, &d.action_dim, &why);
  if (s == Status::kOk && obs_rows != act_rows) {
    s = Status::kCorrupt;
    why = "observations and actions have different row counts";
  }
  if (s == Status::kOk) s = ends_from_terminals(arrays[2], obs_rows, &d.episode_ends, &why);
  if (s != Status::kOk) return fail(error, s, "npz: " + why);
  if (validate_dataset(d, &why) != Status::kOk) return fail(error, Status::kCorrupt, "npz: " + why);
  *out = std::move(d);
  return Status::kOk;
}

Status decode_dataset(ByteSpan bytes, Dataset* out, std::string* error) {
  if (bytes.size() >= 4 && load_le32(bytes.data()) == kMagic) return decode_xdds(bytes, out, error);
  if (bytes.size() >= 2 && bytes.data()[0] == 'P' && bytes.data()[1] == 'K') return decode_npz(bytes, out, error);
  return fail(error, Status::kBadMagic, "neither an xdds dataset nor an npz archive");
}

bool read_file_bytes(const std::string& path, std::vector<uint8_t>* out) {
  return host::read_whole_file(path, host::kMaxDatasetFileBytes, out).empty();
}

bool write_file_bytes(const std::string& path, const void* data, size_t size) {
  return host::write_file_atomically(path, data, size).empty();
}

Status write_dataset_file(const std::string& path, const Dataset& d, DatasetFormat format, std::string* error) {
  std::vector<uint8_t> bytes;
  XD_RETURN_IF_ERROR(format == DatasetFormat::kXdds ? encode_xdds(d, &bytes, error) : encode_npz(d, &bytes, error));
  const std::string write_error = host::write_file_atomically(path, bytes.data(), bytes.size());
  if (!write_error.empty()) return fail(error, Status::kIoError, write_error);
  return Status::kOk;
}

Status read_dataset_file(const std::string& path, Dataset* out, std::string* error) {
  std::vector<uint8_t> bytes;
  const std::string read_error = host::read_whole_file(path, host::kMaxDatasetFileBytes, &bytes);
  if (!read_error.empty()) return fail(error, Status::kIoError, read_error);
  std::string why;
  const Status s = decode_dataset(ByteSpan(bytes.data(), bytes.size()), out, &why);
  if (s != Status::kOk) return fail(error, s, path + ": " + why);
  if (out->env.empty()) {
    // npz carries no env name: use the file's stem, as OGBench names files after the env.
    const size_t slash = path.find_last_of('/');
    std::string stem = path.substr(slash == std::string::npos ? 0 : slash + 1);
    const size_t dot = stem.rfind('.');
    out->env = dot == std::string::npos ? stem : stem.substr(0, dot);
  }
  return Status::kOk;
}

}  // namespace xd::sim
