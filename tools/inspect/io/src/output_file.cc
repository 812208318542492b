#include "xd/inspect/output_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <vector>

namespace xd::inspect {
namespace {

std::string reason(const std::string& path, const char* what) {
  return path + ": " + what + ": " + strerror(errno);
}

}  // namespace

AtomicOutputFile::~AtomicOutputFile() { discard(); }

void AtomicOutputFile::discard() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  if (!temp_path_.empty()) unlink(temp_path_.c_str());
  temp_path_.clear();
}

bool AtomicOutputFile::open(const std::string& path, std::string* error) {
  discard();
  path_ = path;
  struct stat st;
  if (path.empty() || path.back() == '/') {
    *error = "'" + path + "': not a file name";
    return false;
  }
  if (stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    // rename() would replace a device node or a FIFO with a file, or fail on a directory.
    *error = path + ": exists and is not a regular file";
    return false;
  }
  std::vector<char> name(path.begin(), path.end());
  const char kSuffix[] = ".tmp-XXXXXX";
  name.insert(name.end(), kSuffix, kSuffix + sizeof kSuffix);  // with the NUL
  const int fd = mkstemp(name.data());
  if (fd < 0) {
    *error = reason(path, "cannot create a file beside it");
    return false;
  }
  fd_ = fd;
  temp_path_ = name.data();
  // mkstemp creates 0600; an output file is as readable as any other the tools write.
  if (fchmod(fd_, 0644) != 0) {
    *error = reason(temp_path_, "cannot set its mode");
    discard();
    return false;
  }
  return true;
}

bool AtomicOutputFile::commit(const void* data, size_t size, std::string* error) {
  if (fd_ < 0) {
    *error = path_ + ": not open";
    return false;
  }
  const char* p = static_cast<const char*>(data);
  for (size_t done = 0; done < size;) {
    const ssize_t n = write(fd_, p + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *error = reason(path_, "cannot write");
      discard();
      return false;
    }
    done += static_cast<size_t>(n);
  }
  // On disk before the rename: after a crash the name holds the old file or the whole new one.
  if (fsync(fd_) != 0) {
    *error = reason(path_, "cannot flush");
    discard();
    return false;
  }
  const int fd = fd_;
  fd_ = -1;
  if (close(fd) != 0) {
    *error = reason(path_, "cannot close");
    discard();
    return false;
  }
  if (rename(temp_path_.c_str(), path_.c_str()) != 0) {
    *error = reason(path_, "cannot rename the written file to it");
    discard();
    return false;
  }
  temp_path_.clear();
  return true;
}

bool write_file_atomically(const std::string& path, const void* data, size_t size, std::string* error) {
  AtomicOutputFile file;
  return file.open(path, error) && file.commit(data, size, error);
}

}  // namespace xd::inspect
