// SHA-256 (FIPS 180-4), the hash MAVLink 2 signing is built on: a small portable streaming
// implementation for the no-heap link (no tables beyond the 64 round constants, no libc calls
// but memcpy). Checked against the FIPS 180-2 test vectors and against the host's sha256
// (tests/hal/mavlink_test.cc). Cost: O(bytes), one 64-round compression per 64 bytes; the
// context is 108 bytes on the caller's stack. Not constant-time: it hashes a shared secret
// with public data, as every MAVLink implementation does.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace xd::hal {

class Sha256 {
 public:
  static constexpr size_t kDigestBytes = 32;

  Sha256() { reset(); }
  void reset();
  void update(const uint8_t* data, size_t bytes);
  // Writes the 32-byte digest; the context must be reset() before it is used again.
  void finish(uint8_t digest[kDigestBytes]);

 private:
  void compress(const uint8_t block[64]);

  uint32_t state_[8];
  uint64_t total_bytes_;
  uint8_t block_[64];
  uint32_t block_used_;
};

}  // namespace xd::hal
