// An output file of the inspect commands, written atomically: the host writer
// (xd/host/atomic_file.h) behind the bool-and-message style of the inspect code. open() creates
// the temporary beside the target, which is also the early check that the output can be
// written at all (a missing or read-only directory fails before any computation); commit()
// writes, flushes and renames. A device or FIFO is written in place and its write errors
// reported; a directory is refused at open(). The destructor removes an uncommitted temporary.
// Host only (POSIX); errors come back as a message naming the path and the reason.
#pragma once
#include <stddef.h>

#include <string>

#include "xd/host/atomic_file.h"

namespace xd::inspect {

class AtomicOutputFile {
 public:
  bool open(const std::string& path, std::string* error) { return ok(file_.open(path), error); }
  // Once, after open(); false with *error (and the temporary removed) on a failed write.
  bool commit(const void* data, size_t size, std::string* error) {
    return ok(file_.commit(data, size), error);
  }
  bool commit(const std::string& text, std::string* error) { return commit(text.data(), text.size(), error); }
  const std::string& path() const { return file_.path(); }

 private:
  static bool ok(std::string why, std::string* error) {
    if (why.empty()) return true;
    *error = std::move(why);
    return false;
  }
  host::AtomicOutputFile file_;
};

// open() then commit() in one call.
inline bool write_file_atomically(const std::string& path, const void* data, size_t size,
                                  std::string* error) {
  AtomicOutputFile file;
  return file.open(path, error) && file.commit(data, size, error);
}

}  // namespace xd::inspect
