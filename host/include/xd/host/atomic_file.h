// The one way the host programs write an output file: the bytes go to a temporary file beside
// the target (same directory, so the rename cannot cross file systems), are flushed to disk, and
// the temporary is renamed over the target. An interrupt, a full disk or a failed write leaves
// the previous file untouched and no temporary behind (it is removed on every error path; only
// a SIGKILL between create and rename can leave one, named ".NAME.tmp-XXXXXX").
//
// A target that exists and is not a regular file (/dev/stdout, /dev/null, /dev/full, a FIFO) is
// written in place: it cannot be replaced, and its write errors are reported the same way.
// A symbolic link is followed: the file it names is replaced, the link stays.
// Host only. Cost: one extra fsync per file. Not for logs that grow while a program runs.
#pragma once
#include <stddef.h>

#include <string>

namespace xd::host {

// Writes `size` bytes as the new content of `path`. "" on success, else the reason naming the
// path, e.g. "out/x.json: cannot create a temporary file beside it: No such file or directory"
// or "/dev/full: cannot write: No space left on device". New files get mode 0666 & ~umask;
// a replaced file keeps its mode.
std::string write_file_atomically(const std::string& path, const void* data, size_t size);
inline std::string write_file_atomically(const std::string& path, const std::string& bytes) {
  return write_file_atomically(path, bytes.data(), bytes.size());
}

}  // namespace xd::host
