// The one way the host programs write an output file: the bytes go to a temporary file beside
// the target (same directory, so the rename cannot cross file systems), are flushed to disk, and
// the temporary is renamed over the target. An interrupt, a full disk or a failed write leaves
// the previous file untouched and no temporary behind (it is removed on every error path; only
// a SIGKILL between create and rename can leave one, named ".NAME.tmp-XXXXXX").
//
// A target that exists and is not a regular file (/dev/stdout, /dev/null, /dev/full, a FIFO) is
// written in place: it cannot be replaced, and its write errors are reported the same way.
// A symbolic link is followed: the file it names is replaced, the link stays.
// AtomicOutputFile splits the same write in two: open() early (the check that the output can be
// written at all, before a long computation), commit() when the bytes are ready.
// Host only. Cost: one extra fsync per file. Not for logs that grow while a program runs.
#pragma once
#include <stddef.h>

#include <string>

namespace xd::host {

// One output file: open() creates its temporary (or, for a device or FIFO, opens it in place),
// commit() writes the bytes, flushes and renames. Each returns "" or the reason naming the path.
// The destructor removes a temporary that was never committed. Not copyable.
class AtomicOutputFile {
 public:
  AtomicOutputFile() = default;
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  std::string open(const std::string& path);
  // Once, after a successful open(); on failure the temporary is gone and the target untouched.
  std::string commit(const void* data, size_t size);
  std::string commit(const std::string& bytes) { return commit(bytes.data(), bytes.size()); }
  const std::string& path() const { return path_; }

 private:
  void discard();
  std::string path_;    // as given, for messages
  std::string target_;  // the file to replace (a link's target)
  std::string temp_;    // "" when written in place
  int fd_ = -1;
};

// Writes `size` bytes as the new content of `path`. "" on success, else the reason naming the
// path, e.g. "out/x.json: cannot create a temporary file beside it: No such file or directory"
// or "/dev/full: cannot write: No space left on device". New files get mode 0666 & ~umask;
// a replaced file keeps its mode.
std::string write_file_atomically(const std::string& path, const void* data, size_t size);
inline std::string write_file_atomically(const std::string& path, const std::string& bytes) {
  return write_file_atomically(path, bytes.data(), bytes.size());
}

}  // namespace xd::host
