#include "xd/rtcore/status.h"

namespace xd {

const char* status_name(Status status) {
  switch (status) {
    case Status::kOk: return "kOk";
    case Status::kInvalidArgument: return "kInvalidArgument";
    case Status::kOutOfRange: return "kOutOfRange";
    case Status::kArenaFull: return "kArenaFull";
    case Status::kArenaSealed: return "kArenaSealed";
    case Status::kCapacityExceeded: return "kCapacityExceeded";
    case Status::kEmpty: return "kEmpty";
    case Status::kCorrupt: return "kCorrupt";
    case Status::kTruncated: return "kTruncated";
    case Status::kBadMagic: return "kBadMagic";
    case Status::kUnsupportedVersion: return "kUnsupportedVersion";
    case Status::kNotFound: return "kNotFound";
    case Status::kDeadlineExceeded: return "kDeadlineExceeded";
    case Status::kIterationLimit: return "kIterationLimit";
    case Status::kCancelled: return "kCancelled";
    case Status::kNotConfigured: return "kNotConfigured";
    case Status::kIoError: return "kIoError";
    case Status::kUnsupported: return "kUnsupported";
  }
  return "kUnknownStatus";
}

}  // namespace xd
