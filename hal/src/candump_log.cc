#include "xd/hal/candump_log.h"

#include <string.h>

#include "xd/hal/candump_format.h"

namespace xd::hal {

Status CandumpLog::open(const char* path, const char* ifname) {
  XD_RETURN_IF_ERROR(close());  // a log still open: its failed close would lose its tail silently
  if (path == nullptr || ifname == nullptr || ifname[0] == '\0' || strlen(ifname) >= sizeof(ifname_)) {
    return Status::kInvalidArgument;
  }
  file_ = fopen(path, "w");
  if (file_ == nullptr) return Status::kIoError;
  memcpy(ifname_, ifname, strlen(ifname) + 1);
  lines_ = 0;
  return Status::kOk;
}

Status CandumpLog::write(const CanFrame& frame, uint64_t timestamp_us) {
  if (file_ == nullptr) return Status::kNotConfigured;
  char line[kCandumpLineMaxBytes];
  const size_t n = format_candump_line(frame, ifname_, timestamp_us, line, sizeof(line));
  if (n == 0) return Status::kInvalidArgument;
  if (fwrite(line, 1, n, file_) != n) return Status::kIoError;
  ++lines_;
  return Status::kOk;
}

Status CandumpLog::flush() {
  if (file_ == nullptr) return Status::kNotConfigured;
  return fflush(file_) == 0 ? Status::kOk : Status::kIoError;
}

Status CandumpLog::close() {
  if (file_ == nullptr) return Status::kOk;
  const int rc = fclose(file_);
  file_ = nullptr;
  return rc == 0 ? Status::kOk : Status::kIoError;
}

}  // namespace xd::hal
