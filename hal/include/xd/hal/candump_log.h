// CandumpLog: appends frames to a file in `candump -L` format (see candump_format.h), so a HIL
// run can be replayed with canplayer or decoded with the DBC. Host only (stdio). Each write
// formats into a stack buffer and makes one fwrite: no heap after open().
#pragma once
#include <stdint.h>
#include <stdio.h>

#include "xd/hal/can_frame.h"
#include "xd/rtcore/status.h"

namespace xd::hal {

class CandumpLog {
 public:
  CandumpLog() = default;
  ~CandumpLog() { (void)close(); }
  CandumpLog(const CandumpLog&) = delete;
  CandumpLog& operator=(const CandumpLog&) = delete;

  // Creates or truncates `path`; ifname (<= 15 chars) is written on every line. A log still
  // open is closed first. Errors: kInvalidArgument, kIoError (also: closing that log failed).
  Status open(const char* path, const char* ifname);
  // timestamp_us: seconds since the epoch in the usual candump logs; any clock works.
  Status write(const CanFrame& frame, uint64_t timestamp_us);
  // kIoError when the C library reports a failed write (a full disk shows here, not silently).
  Status flush();
  Status close();
  uint32_t lines() const { return lines_; }

 private:
  FILE* file_ = nullptr;
  char ifname_[16] = {};
  uint32_t lines_ = 0;
};

}  // namespace xd::hal
