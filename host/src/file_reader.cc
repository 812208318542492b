#include "xd/host/file_reader.h"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

namespace xd::host {
namespace {

std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "is a directory";
  if (S_ISCHR(mode)) return "is a character device";
  if (S_ISBLK(mode)) return "is a block device";
  if (S_ISFIFO(mode)) return "is a FIFO";
  if (S_ISSOCK(mode)) return "is a socket";
  return "is not a regular file";
}

std::string errno_reason(const std::string& path, const char* what) {
  return path + ": " + what + ": " + strerror(errno);
}

}  // namespace

std::string read_whole_file(const std::string& path, size_t max_bytes, std::vector<uint8_t>* out) {
  out->clear();
  const int fd = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return errno_reason(path, "cannot open");
  struct stat st;
  if (fstat(fd, &st) != 0) {
    std::string why = errno_reason(path, "cannot stat");
    close(fd);
    return why;
  }
  if (!S_ISREG(st.st_mode)) {
    close(fd);
    return path + ": " + kind_of(st.st_mode) + ", not a regular file";
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    close(fd);
    return path + ": " + std::to_string(size) + " bytes, over the limit of " + std::to_string(max_bytes) +
           " bytes";
  }
  out->resize(static_cast<size_t>(size));
  size_t done = 0;
  while (done < out->size()) {
    const ssize_t n = read(fd, out->data() + done, out->size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      std::string why = errno_reason(path, "cannot read");
      close(fd);
      out->clear();
      return why;
    }
    if (n == 0) break;  // shrank meanwhile: keep what is there
    done += static_cast<size_t>(n);
  }
  out->resize(done);
  close(fd);
  return "";
}

}  // namespace xd::host
