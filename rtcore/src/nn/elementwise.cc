#include "xd/rtcore/nn/elementwise.h"

#include "xd/rtcore/nn/quantization.h"

namespace xd::nn {

Status lookup_s8(const int8_t* in, int8_t* out, int32_t count, const int8_t* table256) {
  if (in == nullptr || out == nullptr || table256 == nullptr || count < 0) return Status::kInvalidArgument;
  for (int32_t i = 0; i < count; ++i) out[i] = table256[in[i] + 128];
  return Status::kOk;
}

Status relu_s8(const int8_t* in, int8_t* out, int32_t count, int32_t zero_point) {
  if (in == nullptr || out == nullptr || count < 0 || zero_point < -128 || zero_point > 127) {
    return Status::kInvalidArgument;
  }
  const int8_t floor = static_cast<int8_t>(zero_point);
  for (int32_t i = 0; i < count; ++i) out[i] = in[i] < floor ? floor : in[i];
  return Status::kOk;
}

Status add_s8(const int8_t* a, const int8_t* b, int8_t* out, int32_t count, const AddQuant& q) {
  if (a == nullptr || b == nullptr || out == nullptr || count < 0) return Status::kInvalidArgument;
  if (q.left_shift < 0 || q.left_shift > 20 || q.activation_min > q.activation_max ||
      q.activation_min < -128 || q.activation_max > 127) {
    return Status::kInvalidArgument;
  }
  for (int32_t i = 0; i < count; ++i) {
    const int32_t av = (a[i] + q.a_offset) * (1 << q.left_shift);
    const int32_t bv = (b[i] + q.b_offset) * (1 << q.left_shift);
    const int32_t sum = requantize(av, q.a_multiplier, q.a_shift) + requantize(bv, q.b_multiplier, q.b_shift);
    int32_t y = requantize(sum, q.output_multiplier, q.output_shift) + q.output_offset;
    y = y < q.activation_min ? q.activation_min : y > q.activation_max ? q.activation_max : y;
    out[i] = static_cast<int8_t>(y);
  }
  return Status::kOk;
}

}  // namespace xd::nn
