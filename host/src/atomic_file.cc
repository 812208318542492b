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

// A device, FIFO or socket that already exists: written where it is.
std::string write_in_place(const std::string& path, const void* data, size_t size) {
  const int fd = open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return reason(path, "cannot open", errno);
  const int write_error = write_all(fd, data, size);
  const int close_error = close(fd) != 0 ? errno : 0;
  if (write_error != 0) return reason(path, "cannot write", write_error);
  if (close_error != 0) return reason(path, "cannot close", close_error);
  return "";
}

mode_t new_file_mode() {
  const mode_t mask = umask(0);  // the only way to read it; set back at once
  umask(mask);
  return 0666 & ~mask;
}

}  // namespace

std::string write_file_atomically(const std::string& path, const void* data, size_t size) {
  if (path.empty()) return "cannot write a file with an empty name";
  // The file a symbolic link names is the one to replace.
  std::string target = path;
  struct stat st;
  const bool exists = stat(path.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) return path + ": is a directory";
    return write_in_place(path, data, size);
  }
  struct stat link_st;
  if (exists && lstat(path.c_str(), &link_st) == 0 && S_ISLNK(link_st.st_mode)) {
    char resolved[PATH_MAX];
    if (realpath(path.c_str(), resolved) == nullptr) return reason(path, "cannot resolve the link", errno);
    target = resolved;
  }
  const size_t slash = target.rfind('/');
  const std::string dir = slash == std::string::npos ? "" : target.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? target : target.substr(slash + 1);
  std::string temp = dir + "." + name + ".tmp-XXXXXX";
  const int fd = mkostemp(&temp[0], O_CLOEXEC);
  if (fd < 0) return reason(path, "cannot create a temporary file beside it", errno);
  int error = 0;
  const char* what = "cannot write";
  if (fchmod(fd, exists ? (st.st_mode & 07777) : new_file_mode()) != 0) {
    error = errno;
    what = "cannot set the mode of its temporary file";
  }
  if (error == 0) error = write_all(fd, data, size);
  if (error == 0 && fsync(fd) != 0) error = errno;  // a full disk may only show here
  if (close(fd) != 0 && error == 0) {
    error = errno;
    what = "cannot close";
  }
  if (error == 0 && rename(temp.c_str(), target.c_str()) != 0) {
    error = errno;
    what = "cannot rename its temporary file over it";
  }
  if (error != 0) {
    unlink(temp.c_str());
    return reason(path, what, error);
  }
  return "";
}

}  // namespace xd::host
