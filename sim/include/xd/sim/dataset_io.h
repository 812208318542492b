// Dataset files in two formats.
//
// xdds (the project's own): an rtcore blob (blob.h: header with magic "XDDS", version 1,
// total size and CRC32; a CRC per section) with four sections, all little-endian:
//   META  u32 observation_dim, u32 action_dim, u32 rows, u32 episodes, u32 env_bytes,
//         env_bytes of ASCII env name (<= 255)
//   OBSV  rows x observation_dim float32, row-major
//   ACTN  rows x action_dim float32, row-major
//   ENDS  episodes x u32: exclusive end row of each episode, strictly ascending, last = rows
// Trajectory e is rows [ENDS[e-1], ENDS[e]) of OBSV and ACTN.
//
// npz (OGBench-compatible): a zip of observations.npy (float32, rows x observation_dim),
// actions.npy (float32, rows x action_dim) and terminals.npy (bool, rows; true on each
// episode's last row). Written stored (uncompressed); reads stored or deflated archives,
// so real OGBench files load as they are. float64 members are converted to float32;
// other members (qpos, qvel, ...) are ignored. The env name is not stored in npz.
//
// Every reader validates all sizes before copying and rejects non-finite values, so a
// damaged or hostile file gives a Status and a message, never a crash. Host-only.
#pragma once
#include <string>
#include <vector>

#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"
#include "xd/sim/dataset.h"

namespace xd::sim {

enum class DatasetFormat { kXdds, kNpz };

// "xdds" or "npz".
bool parse_dataset_format(const char* name, DatasetFormat* out);

// Structural checks shared by writers and readers: dims 1..4096, at least one row, sizes
// consistent, episode ends strictly ascending and ending at rows(), values finite.
Status validate_dataset(const Dataset& d, std::string* error);

Status encode_xdds(const Dataset& d, std::vector<uint8_t>* out, std::string* error);
Status decode_xdds(ByteSpan bytes, Dataset* out, std::string* error);
Status encode_npz(const Dataset& d, std::vector<uint8_t>* out, std::string* error);
Status decode_npz(ByteSpan bytes, Dataset* out, std::string* error);
// Picks the reader by the first bytes ("XDDS" or a zip's "PK").
Status decode_dataset(ByteSpan bytes, Dataset* out, std::string* error);

// Whole-file helpers; kIoError when the file cannot be opened, read or written.
Status write_dataset_file(const std::string& path, const Dataset& d, DatasetFormat format, std::string* error);
Status read_dataset_file(const std::string& path, Dataset* out, std::string* error);
// The same as a bool, for callers that only report the message (tools/learn uses it).
inline bool load_dataset_file(const std::string& path, Dataset* out, std::string* error) {
  return read_dataset_file(path, out, error) == Status::kOk;
}

// Reads (xd/host/file_reader.h) or writes (xd/host/atomic_file.h: temporary file, then rename) a
// whole file; false on any I/O failure.
bool read_file_bytes(const std::string& path, std::vector<uint8_t>* out);
bool write_file_bytes(const std::string& path, const void* data, size_t size);

}  // namespace xd::sim
