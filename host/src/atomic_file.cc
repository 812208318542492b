#include "xd/host/atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

namespace xd::host {
namespace {

std::string reason(const std::string& path, const char* what, int error) {
  return path + ": " + what + ": " + strerror(error);
}

// Writes all bytes to fd; 0 or the errno of the failed write.
int write_all(int fd, const void* data, size_t size) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  size_t done = 0;
  while (done < size) {
    const ssize_t n = write(fd, p + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    if (n == 0) return EIO;  // no progress and no errno: do not spin
    done += static_cast<size_t>(n);
  }
  return 0;
}

mode_t new_file_mode() {
  const mode_t mask = umask(0);  // the only way to read it; set back at once
  umask(mask);
  return 0666 & ~mask;
}

}  // namespace

AtomicOutputFile::~AtomicOutputFile() { discard(); }

void AtomicOutputFile::discard() {
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  if (!temp_.empty()) unlink(temp_.c_str());
  temp_.clear();
}

std::string AtomicOutputFile::open(const std::string& path) {
  discard();
  path_ = path;
  target_ = path;
  if (path.empty()) return "cannot write a file with an empty name";
  struct stat st;
  const bool exists = stat(path.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) return path + ": is a directory";
    // A device, FIFO or socket: it cannot be replaced, so it is written where it is.
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    return fd_ < 0 ? reason(path, "cannot open", errno) : "";
  }
  // The file a symbolic link names is the one to replace.
  struct stat link_st;
  if (exists && lstat(path.c_str(), &link_st) == 0 && S_ISLNK(link_st.st_mode)) {
    char resolved[PATH_MAX];
    if (realpath(path.c_str(), resolved) == nullptr) return reason(path, "cannot resolve the link", errno);
    target_ = resolved;
  }
  const size_t slash = target_.rfind('/');
  const std::string dir = slash == std::string::npos ? "" : target_.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? target_ : target_.substr(slash + 1);
  if (name.empty()) return "'" + path + "': not a file name";
  std::string temp = dir + "." + name + ".tmp-XXXXXX";
  const int fd = mkostemp(&temp[0], O_CLOEXEC);
  if (fd < 0) return reason(path, "cannot create a temporary file beside it", errno);
  fd_ = fd;
  temp_ = temp;
  if (fchmod(fd_, exists ? (st.st_mode & 07777) : new_file_mode()) != 0) {
    const int error = errno;
    discard();
    return reason(path, "cannot set the mode of its temporary file", error);
  }
  return "";
}

std::string AtomicOutputFile::commit(const void* data, size_t size) {
  if (fd_ < 0) return path_ + ": not open";
  const bool in_place = temp_.empty();
  int error = write_all(fd_, data, size);
  const char* what = "cannot write";
  if (error == 0 && !in_place && fsync(fd_) != 0) error = errno;  // a full disk may only show here
  const int fd = fd_;
  fd_ = -1;
  if (close(fd) != 0 && error == 0) {
    error = errno;
    what = "cannot close";
  }
  if (error == 0 && !in_place && rename(temp_.c_str(), target_.c_str()) != 0) {
    error = errno;
    what = "cannot rename its temporary file over it";
  }
  if (error != 0) {
    discard();
    return reason(path_, what, error);
  }
  temp_.clear();  // renamed: nothing to remove
  return "";
}

std::string write_file_atomically(const std::string& path, const void* data, size_t size) {
  AtomicOutputFile file;
  std::string why = file.open(path);
  if (why.empty()) why = file.commit(data, size);
  return why;
}

}  // namespace xd::host
