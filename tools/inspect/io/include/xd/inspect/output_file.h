// An output file of the inspect commands, written atomically: open() creates a temporary file
// beside the target (PATH.tmp-XXXXXX, same directory, so that rename() is atomic), which is
// also the early check that the output can be written at all (a missing directory or a
// read-only one fails before any computation). commit() writes the bytes, flushes them to
// disk and renames the temporary over PATH: a reader sees the previous file or the new one,
// never a truncated one. A target that exists and is not a regular file (/dev/full, a FIFO, a
// directory) is refused at open(). The destructor removes an uncommitted temporary.
// Host-only (POSIX); errors come back as a message naming the path and the reason.
#pragma once
#include <stddef.h>

#include <string>

namespace xd::inspect {

class AtomicOutputFile {
 public:
  AtomicOutputFile() = default;
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  bool open(const std::string& path, std::string* error);
  // Once, after open(); false with *error (and the temporary removed) on a failed write.
  bool commit(const void* data, size_t size, std::string* error);
  bool commit(const std::string& text, std::string* error) { return commit(text.data(), text.size(), error); }
  const std::string& path() const { return path_; }

 private:
  void discard();
  std::string path_, temp_path_;
  int fd_ = -1;
};

// open() then commit() in one call.
bool write_file_atomically(const std::string& path, const void* data, size_t size, std::string* error);

}  // namespace xd::inspect
