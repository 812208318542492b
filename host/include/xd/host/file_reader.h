// The one way the host programs read a whole file (xdtool, xdiffuserd, xd_vehicle_sim, sim_io).
// Refuses, before reading a byte: a path that is not a regular file (a directory, a device such
// as /dev/zero, a FIFO), and a file larger than the caller's limit. It never blocks on a FIFO
// (opened non-blocking) and never reads more than the limit, even if the file grows meanwhile.
// Host only (std::vector). Errors come back as a message naming the path and the reason.
// Writing: xd/host/atomic_file.h.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <vector>

namespace xd::host {

// Documented limits, generous for what the project writes (docs/hardening.md).
constexpr size_t kMaxPackFileBytes = size_t{256} << 20;    // planner packs: 1.5 MB shipped
constexpr size_t kMaxProblemFileBytes = size_t{16} << 20;  // problem JSON files
constexpr size_t kMaxDatasetFileBytes = size_t{4} << 30;   // xdds / npz datasets (also decompressed)
constexpr size_t kMaxLogFileBytes = size_t{1} << 30;       // candump logs

// Reads all of `path` into *out (replaced). "" on success, else the reason, e.g.
// "/tmp: is a directory, not a regular file" or "big.json: 209715200 bytes, over the limit
// of 16777216 bytes".
std::string read_whole_file(const std::string& path, size_t max_bytes, std::vector<uint8_t>* out);

}  // namespace xd::host
