// Deterministic random numbers, bit-identical on every platform and build type.
//
// Pcg32 is O'Neill's PCG-XSH-RR 64/32 (pcg32_srandom_r / pcg32_random_r). Gaussian uses the
// Marsaglia polar method with the project's own log (det_math.h) and IEEE sqrt, so no libm
// result can differ between x86 and Cortex-M. Random state lives in instances, never globals.
// Cost: a few ns per draw. Nothing allocates.
#pragma once
#include <stdint.h>

namespace xd {

class Pcg32 {
 public:
  // Same seeding as the PCG reference: (seed, stream) = (42, 54) reproduces its demo output.
  explicit Pcg32(uint64_t seed = 0x853c49e6748fea9bULL, uint64_t stream = 0xda3e39cb94b95bdbULL);

  uint32_t next_u32();
  // Uniform in [0, bound) without modulo bias. bound = 0 returns 0.
  uint32_t bounded(uint32_t bound);
  // Uniform in [0, 1) with 53 random bits / 24 random bits.
  double uniform();
  float uniform_f();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  uint64_t state() const { return state_; }

 private:
  uint64_t state_;
  uint64_t increment_;
};

// Standard normal N(0, 1) samples drawn from a caller's Pcg32. Holds the spare value of the
// polar method, so keep one Gaussian per random stream.
class Gaussian {
 public:
  double next(Pcg32& rng);
  float next_f(Pcg32& rng) { return static_cast<float>(next(rng)); }
  void reset() { has_spare_ = false; }

 private:
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace xd
