#include "xd/rtcore/det_math.h"

#include "xd/rtcore/finite.h"

#include <stdint.h>
#include <string.h>

namespace xd {
namespace {

constexpr double kLn2 = 0.6931471805599453094;
// ln 2 split (Cody-Waite, as fdlibm): k * kLn2Hi is exact for |k| < 2^11.
constexpr double kLn2Hi = 6.93147180369123816490e-01;
constexpr double kLn2Lo = 1.90821492927058770002e-10;

uint64_t bits_of(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof(b));
  return b;
}
double from_bits(uint64_t b) {
  double x;
  memcpy(&x, &b, sizeof(x));
  return x;
}

}  // namespace

double det_sqrt(double x) { return __builtin_sqrt(x); }  // IEEE-754 sqrt is correctly rounded

double det_log(double x) {
  if (is_nan(x) || x < 0.0) return __builtin_nan("");
  if (x == 0.0) return -__builtin_inf();
  if (x > 1.7976931348623157e308) return x;  // +inf
  // x = m * 2^e with m in [sqrt(1/2), sqrt(2)); subnormals are scaled up first.
  int32_t e = 0;
  if (x < 2.2250738585072014e-308) {
    x *= 18014398509481984.0;  // 2^54
    e -= 54;
  }
  uint64_t b = bits_of(x);
  e += static_cast<int32_t>((b >> 52) & 0x7ff) - 1023;
  double m = from_bits((b & 0x000fffffffffffffull) | 0x3ff0000000000000ull);  // [1, 2)
  if (m > 1.4142135623730951) {
    m *= 0.5;
    ++e;
  }
  // log(m) = 2 atanh(t), t = (m - 1) / (m + 1), |t| < 0.1716: the odd series converges fast.
  const double t = (m - 1.0) / (m + 1.0);
  const double t2 = t * t;
  double sum = 0.0;
  for (int k = 25; k >= 1; k -= 2) sum = sum * t2 + 1.0 / k;
  return 2.0 * t * sum + e * kLn2;
}

double det_exp(double x) {
  if (is_nan(x)) return x;
  if (x > 709.0) return __builtin_inf();
  if (x < -745.0) return 0.0;
  // x = k ln2 + r, |r| <= ln2 / 2; e^r by Taylor series; scale by 2^k in two steps.
  const double kd = x >= 0 ? static_cast<double>(static_cast<int64_t>(x / kLn2 + 0.5))
                           : -static_cast<double>(static_cast<int64_t>(-x / kLn2 + 0.5));
  const double r = (x - kd * kLn2Hi) - kd * kLn2Lo;
  // Horner form of the Taylor series, innermost term first: fewer roundings than summing up.
  double sum = 1.0;
  for (int n = 18; n >= 1; --n) sum = 1.0 + sum * r / n;
  int64_t k = static_cast<int64_t>(kd);
  const int64_t half = k / 2;
  k -= half;
  const double scale_a = from_bits(static_cast<uint64_t>(half + 1023) << 52);
  const double scale_b = from_bits(static_cast<uint64_t>(k + 1023) << 52);
  return sum * scale_a * scale_b;
}

}  // namespace xd
