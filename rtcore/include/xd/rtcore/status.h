// Status: the one error type of xdiffuser. Zero is success; every error is negative.
// Outcomes that are not errors (a plan that timed out with a best-so-far answer, say) are
// reported by the caller's own outcome enums, never by a Status.
// [[nodiscard]]: a call whose Status is dropped does not compile (-Werror). Check it, or cast it
// to void with a comment saying why ignoring it is right.
#pragma once
#include <stdint.h>

namespace xd {

// clang-format 14 takes the attribute for a brace initializer and breaks the enum:
// clang-format off
enum class [[nodiscard]] Status : int32_t {
  kOk = 0,
  kInvalidArgument = -1,     // a parameter outside its documented range, NaN, null
  kOutOfRange = -2,          // an index or value past a bound
  kArenaFull = -3,           // the arena cannot satisfy a request (see Arena::last_shortfall)
  kArenaSealed = -4,         // a persistent allocation after Arena::seal()
  kCapacityExceeded = -5,    // a fixed-capacity container is full
  kEmpty = -6,               // pop from an empty container
  kCorrupt = -7,             // a checksum or structural check failed
  kTruncated = -8,           // the input ends before its declared size
  kBadMagic = -9,            // not the expected file or frame type
  kUnsupportedVersion = -10, // a format version this build does not read
  kNotFound = -11,           // a section, key or id that is not present
  kDeadlineExceeded = -12,   // a Budget's deadline passed
  kIterationLimit = -13,     // a Budget's iteration cap was reached
  kCancelled = -14,          // a Budget's cancel flag was raised
  kNotConfigured = -15,      // a real-time call before configure()
  kIoError = -16,            // a platform I/O call failed (hal/ only)
  kUnsupported = -17,        // a feature this build or this CPU does not have
};
// clang-format on

// A static, human-readable name such as "kArenaFull". Never null.
const char* status_name(Status status);

inline constexpr bool is_ok(Status status) { return status == Status::kOk; }

}  // namespace xd

// Propagates a non-ok Status to the caller. The one propagation macro of the project.
#define XD_RETURN_IF_ERROR(expr)                               \
  do {                                                         \
    const ::xd::Status xd_status_tmp_ = (expr);                \
    if (xd_status_tmp_ != ::xd::Status::kOk) return xd_status_tmp_; \
  } while (0)
