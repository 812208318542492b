#include "xd/rtcore/nn/quantization.h"

#include "xd/rtcore/finite.h"

namespace xd::nn {

Status quantize_multiplier(double real, int32_t* multiplier, int32_t* shift) {
  if (multiplier == nullptr || shift == nullptr) return Status::kInvalidArgument;
  if (!(real >= 0.0) || real >= 2147483648.0) return Status::kInvalidArgument;  // also NaN
  if (real == 0.0) {
    *multiplier = 0;
    *shift = 0;
    return Status::kOk;
  }
  // real = q * 2^e with q in [0.5, 1); scaling by 2 is exact, so this needs no frexp.
  double q = real;
  int32_t e = 0;
  while (q >= 1.0) {
    q *= 0.5;
    ++e;
  }
  while (q < 0.5) {
    q *= 2.0;
    --e;
    if (e < -40) return Status::kInvalidArgument;
  }
  int64_t m = static_cast<int64_t>(q * 2147483648.0 + 0.5);
  if (m == (1ll << 31)) {
    m /= 2;
    ++e;
  }
  if (e < -31 || e > 30) return Status::kInvalidArgument;
  *multiplier = static_cast<int32_t>(m);
  *shift = e;
  return Status::kOk;
}

void quantize_f32_s8(const float* in, int8_t* out, int32_t count, float scale, int32_t zero_point) {
  for (int32_t i = 0; i < count; ++i) {
    const float x = in[i] / scale;
    int32_t q;
    if (is_nan(x)) {
      q = 0;
    } else if (x >= 256.0f) {
      q = 256;
    } else if (x <= -256.0f) {
      q = -256;
    } else {
      q = x >= 0.0f ? static_cast<int32_t>(x + 0.5f) : -static_cast<int32_t>(-x + 0.5f);
    }
    q += zero_point;
    out[i] = static_cast<int8_t>(q < -128 ? -128 : q > 127 ? 127 : q);
  }
}

void dequantize_s8_f32(const int8_t* in, float* out, int32_t count, float scale, int32_t zero_point) {
  for (int32_t i = 0; i < count; ++i) out[i] = static_cast<float>(in[i] - zero_point) * scale;
}

}  // namespace xd::nn
