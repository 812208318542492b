#include "xd/planners/quantized_mlp.h"

#include <string.h>

#include <new>

#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/nn/float_reference.h"
#include "xd/rtcore/nn/quantization.h"
#include "xd/rtcore/stage_profile.h"

namespace xd::planners {
namespace {

constexpr uint32_t kMaxBatch = 1024;
constexpr int32_t kMaxBias = 1 << 30;  // fully_connected_s8's accumulator headroom contract
constexpr int32_t kAddLeftShift = 20;

bool finite(float v) { return v == v && v - v == 0.0f; }
bool valid_scale(float s) { return finite(s) && s > 1e-20f && s < 1e20f; }
bool valid_zero_point(int32_t zp) { return zp >= -128 && zp <= 127; }
// The section is checked 4-byte aligned; through void* for strict-alignment targets (Arm).
template <typename T>
const T* as(const uint8_t* p) {
  return static_cast<const T*>(static_cast<const void*>(p));
}
size_t padded4(size_t n) { return (n + 3) & ~static_cast<size_t>(3); }

bool all_finite(ByteSpan bytes) {
  for (size_t i = 0; i + 4 <= bytes.size(); i += 4) {
    if ((load_le32(bytes.data() + i) & 0x7f800000u) == 0x7f800000u) return false;  // inf or NaN
  }
  return true;
}

// A requantization multiplier the int8 kernels accept.
bool representable(double real, int32_t* multiplier, int32_t* shift) {
  int32_t m = 0, s = 0;
  if (nn::quantize_multiplier(real, &m, &s) != Status::kOk) return false;
  if (m <= 0 || s < -31 || s > 30) return false;
  if (multiplier != nullptr) *multiplier = m;
  if (shift != nullptr) *shift = s;
  return true;
}

// The add_s8 parameters for out = a + b (TFLite's scheme, see rtcore/nn/elementwise.h).
bool make_add_quant(float a_scale, int32_t a_zp, float b_scale, int32_t b_zp, float out_scale, int32_t out_zp,
                    nn::AddQuant* q) {
  const double twice_max = 2.0 * (a_scale > b_scale ? a_scale : b_scale);
  nn::AddQuant r;
  r.a_offset = -a_zp;
  r.b_offset = -b_zp;
  r.left_shift = kAddLeftShift;
  r.output_offset = out_zp;
  if (!representable(a_scale / twice_max, &r.a_multiplier, &r.a_shift)) return false;
  if (!representable(b_scale / twice_max, &r.b_multiplier, &r.b_shift)) return false;
  if (!representable(twice_max / (static_cast<double>(1 << kAddLeftShift) * out_scale), &r.output_multiplier,
                     &r.output_shift)) {
    return false;
  }
  if (q != nullptr) *q = r;
  return true;
}

}  // namespace

Status QuantizedMlp::parse(ByteSpan section, NetworkInfo* info, Layer* layers) {
  ByteReader r(section);
  const uint32_t format = r.u32();
  const uint32_t layer_count = r.u32();
  const uint32_t input_dim = r.u32();
  const uint32_t output_dim = r.u32();
  const uint32_t flags = r.u32();
  const float input_scale = r.f32();
  const int32_t input_zp = r.i32();
  (void)r.u32();
  XD_RETURN_IF_ERROR(r.status());
  if (format != kNetFormat) return Status::kUnsupportedVersion;
  if (layer_count < 1 || layer_count > kMaxNetLayers) return Status::kCorrupt;
  if ((flags & ~kNetFlagFloatWeights) != 0) return Status::kCorrupt;
  if (!valid_scale(input_scale) || !valid_zero_point(input_zp)) return Status::kCorrupt;
  const bool has_float = (flags & kNetFlagFloatWeights) != 0;

  NetworkInfo out;
  out.layer_count = layer_count;
  out.input_dim = input_dim;
  out.output_dim = output_dim;
  out.has_float_weights = has_float;
  uint32_t dim = input_dim;  // the width flowing into the next layer
  float scale = input_scale;
  int32_t zp = input_zp;
  bool skip_pending = false;
  uint32_t skip_dim = 0;
  float skip_scale = 1.0f;
  int32_t skip_zp = 0;
  uint64_t params = 0;
  for (uint32_t i = 0; i < layer_count; ++i) {
    Layer L;
    L.in = r.u32();
    L.out = r.u32();
    const uint32_t activation = r.u32();
    const uint32_t skip = r.u32();
    L.out_scale = r.f32();
    L.out_zero_point = r.i32();
    L.sum_scale = r.f32();
    L.sum_zero_point = r.i32();
    XD_RETURN_IF_ERROR(r.status());
    if (L.in != dim || L.in < 1 || L.in > kMaxNetFeatures || L.out < 1 || L.out > kMaxNetFeatures) {
      return Status::kCorrupt;  // shapes must chain
    }
    if (activation > static_cast<uint32_t>(NetActivation::kRelu) ||
        skip > static_cast<uint32_t>(NetSkip::kAdd)) {
      return Status::kCorrupt;
    }
    L.activation = static_cast<NetActivation>(activation);
    L.skip = static_cast<NetSkip>(skip);
    if (!valid_scale(L.out_scale) || !valid_zero_point(L.out_zero_point)) return Status::kCorrupt;
    L.in_scale = scale;
    L.in_zero_point = zp;
    if (L.skip == NetSkip::kSave) {
      if (skip_pending) return Status::kCorrupt;
      skip_pending = true;
      skip_dim = L.in;
      skip_scale = scale;
      skip_zp = zp;
    }
    if (L.skip == NetSkip::kAdd) {
      if (!skip_pending || skip_dim != L.out) return Status::kCorrupt;
      if (!valid_scale(L.sum_scale) || !valid_zero_point(L.sum_zero_point)) return Status::kCorrupt;
      if (!make_add_quant(L.out_scale, L.out_zero_point, skip_scale, skip_zp, L.sum_scale, L.sum_zero_point,
                          &L.add)) {
        return Status::kCorrupt;
      }
      skip_pending = false;
    } else if (L.sum_scale != 0.0f || L.sum_zero_point != 0) {
      return Status::kCorrupt;
    }
    const size_t weight_count = static_cast<size_t>(L.in) * L.out;
    const ByteSpan weights = r.bytes(padded4(weight_count));
    const ByteSpan bias = r.bytes(4u * L.out);
    const ByteSpan weight_scale = r.bytes(4u * L.out);
    ByteSpan float_weights, float_bias;
    if (has_float) {
      float_weights = r.bytes(4u * weight_count);
      float_bias = r.bytes(4u * L.out);
    }
    XD_RETURN_IF_ERROR(r.status());
    for (size_t k = weight_count; k < weights.size(); ++k) {
      if (weights[k] != 0) return Status::kCorrupt;  // padding is zero
    }
    for (uint32_t o = 0; o < L.out; ++o) {
      const int32_t b = static_cast<int32_t>(load_le32(bias.data() + 4 * o));
      if (b > kMaxBias || b < -kMaxBias) return Status::kCorrupt;
      uint32_t bits = load_le32(weight_scale.data() + 4 * o);
      float ws;
      memcpy(&ws, &bits, sizeof(ws));
      if (!valid_scale(ws)) return Status::kCorrupt;
      if (!representable(static_cast<double>(L.in_scale) * ws / L.out_scale, nullptr, nullptr)) {
        return Status::kCorrupt;
      }
    }
    if (!all_finite(float_weights) || !all_finite(float_bias)) return Status::kCorrupt;
    if (layers != nullptr) {
      L.weights = reinterpret_cast<const int8_t*>(weights.data());
      L.bias = as<int32_t>(bias.data());
      L.weight_scale = as<float>(weight_scale.data());
      L.float_weights = has_float ? as<float>(float_weights.data()) : nullptr;
      L.float_bias = has_float ? as<float>(float_bias.data()) : nullptr;
      layers[i] = L;
    }
    if (L.in > out.max_width) out.max_width = L.in;
    if (L.out > out.max_width) out.max_width = L.out;
    params += weight_count + L.out;
    dim = L.out;
    scale = L.skip == NetSkip::kAdd ? L.sum_scale : L.out_scale;
    zp = L.skip == NetSkip::kAdd ? L.sum_zero_point : L.out_zero_point;
  }
  if (skip_pending || dim != output_dim) return Status::kCorrupt;
  if (r.remaining() != 0) return Status::kCorrupt;  // trailing bytes
  out.parameter_count = static_cast<uint32_t>(params);
  out.output_scale = scale;
  out.output_zero_point = zp;
  if (info != nullptr) *info = out;
  return Status::kOk;
}

Status QuantizedMlp::validate(ByteSpan section, NetworkInfo* info) {
  if (section.data() == nullptr) return Status::kInvalidArgument;
  return parse(section, info, nullptr);
}

size_t QuantizedMlp::packed_bytes_for(uint32_t in, uint32_t out, size_t used, size_t cap) {
  const size_t bytes = nn::fc_packed_weights_bytes(static_cast<int32_t>(out), static_cast<int32_t>(in));
  if (bytes == 0) return 0;
  const size_t with_alignment = bytes + 16;  // the arena's worst-case padding for 8-byte alignment
  return used + with_alignment <= cap ? with_alignment : 0;
}

Status QuantizedMlp::arena_bytes(ByteSpan section, uint32_t max_batch, size_t* bytes, bool dequantize_float,
                                 size_t packed_weight_bytes_max) {
  if (bytes == nullptr || max_batch < 1 || max_batch > kMaxBatch) return Status::kInvalidArgument;
  NetworkInfo info;
  XD_RETURN_IF_ERROR(validate(section, &info));
  const size_t rows = static_cast<size_t>(max_batch) * info.max_width;
  size_t total = sizeof(Layer) * info.layer_count + alignof(Layer);
  total += 3 * (rows + 16) + 3 * (rows * sizeof(float) + 16);
  // per-channel multiplier, shift and weight sum: at most max_width outputs per layer
  total += static_cast<size_t>(info.layer_count) * 3 * (info.max_width * sizeof(int32_t) + 16);
  if (dequantize_float && !info.has_float_weights) {
    total += sizeof(float) * info.parameter_count + static_cast<size_t>(info.layer_count) * 2 * 16;
  }
  if (packed_weight_bytes_max > 0) {
    Layer layers[kMaxNetLayers];
    XD_RETURN_IF_ERROR(parse(section, nullptr, layers));
    size_t packed = 0;
    for (uint32_t i = 0; i < info.layer_count; ++i) {
      packed += packed_bytes_for(layers[i].in, layers[i].out, packed, packed_weight_bytes_max);
    }
    total += packed;
  }
  *bytes = total;
  return Status::kOk;
}

Status QuantizedMlp::configure(ByteSpan section, Arena& arena, uint32_t max_batch, bool dequantize_float,
                               size_t packed_weight_bytes_max) {
  configured_ = false;
  packed_layers_ = 0;
  packed_bytes_ = 0;
  if (max_batch < 1 || max_batch > kMaxBatch) return Status::kInvalidArgument;
  if (section.data() == nullptr || reinterpret_cast<uintptr_t>(section.data()) % 4 != 0) {
    return Status::kInvalidArgument;  // zero-copy float/int32 views need 4-byte alignment
  }
  NetworkInfo info;
  XD_RETURN_IF_ERROR(parse(section, &info, nullptr));
  Span<Layer> layers;
  XD_RETURN_IF_ERROR(arena.persistent_array<Layer>(info.layer_count, &layers));
  for (Layer& L : layers) new (&L) Layer();
  XD_RETURN_IF_ERROR(parse(section, nullptr, layers.data()));
  for (Layer& L : layers) {
    Span<int32_t> mult, shift, sums;
    XD_RETURN_IF_ERROR(arena.persistent_array<int32_t>(L.out, &mult));
    XD_RETURN_IF_ERROR(arena.persistent_array<int32_t>(L.out, &shift));
    XD_RETURN_IF_ERROR(arena.persistent_array<int32_t>(L.out, &sums));
    // The weights are constant: their row sums are computed once here for the VNNI kernel.
    nn::weight_sums_s8(L.weights, static_cast<int32_t>(L.out), static_cast<int32_t>(L.in), sums.data());
    L.weight_sums = sums.data();
    for (uint32_t o = 0; o < L.out; ++o) {
      const double real = static_cast<double>(L.in_scale) * L.weight_scale[o] / L.out_scale;
      if (!representable(real, &mult[o], &shift[o])) return Status::kCorrupt;  // checked by parse
    }
    L.multiplier = mult.data();
    L.shift = shift.data();
    if (packed_bytes_for(L.in, L.out, packed_bytes_, packed_weight_bytes_max) != 0) {
      const size_t bytes =
          nn::fc_packed_weights_bytes(static_cast<int32_t>(L.out), static_cast<int32_t>(L.in));
      void* packed = nullptr;
      XD_RETURN_IF_ERROR(arena.allocate_persistent(bytes, 8, &packed));
      int16_t* const packed16 = static_cast<int16_t*>(packed);
      XD_RETURN_IF_ERROR(nn::fc_pack_weights_s8(L.weights, static_cast<int32_t>(L.out),
                                                static_cast<int32_t>(L.in), packed16, bytes));
      L.packed_weights = packed16;
      packed_bytes_ += bytes + 16;
      ++packed_layers_;
    }
    if (dequantize_float && !info.has_float_weights) {
      Span<float> w, b;
      XD_RETURN_IF_ERROR(arena.persistent_array<float>(static_cast<size_t>(L.in) * L.out, &w));
      XD_RETURN_IF_ERROR(arena.persistent_array<float>(L.out, &b));
      for (uint32_t o = 0; o < L.out; ++o) {
        for (uint32_t i = 0; i < L.in; ++i) {
          w[static_cast<size_t>(o) * L.in + i] =
              static_cast<float>(L.weights[static_cast<size_t>(o) * L.in + i]) * L.weight_scale[o];
        }
        b[o] = static_cast<float>(static_cast<double>(L.bias[o]) * L.in_scale * L.weight_scale[o]);
      }
      L.float_weights = w.data();
      L.float_bias = b.data();
    }
  }
  const size_t rows = static_cast<size_t>(max_batch) * info.max_width;
  for (int b = 0; b < 3; ++b) {
    Span<int8_t> q;
    Span<float> f;
    XD_RETURN_IF_ERROR(arena.persistent_array<int8_t>(rows, &q));
    XD_RETURN_IF_ERROR(arena.persistent_array<float>(rows, &f));
    q_buffers_[b] = q.data();
    f_buffers_[b] = f.data();
  }
  ByteReader header(section);
  header.skip(20);
  input_scale_ = header.f32();
  input_zero_point_ = header.i32();
  layers_ = layers.data();
  info_ = info;
  float_path_ = info.has_float_weights || dequantize_float;
  max_batch_ = max_batch;
  configured_ = true;
  return Status::kOk;
}

Status QuantizedMlp::run(const float* input, float* output, uint32_t batch, Precision precision) {
  if (!configured_) return Status::kNotConfigured;
  if (input == nullptr || output == nullptr || batch < 1 || batch > max_batch_)
    return Status::kInvalidArgument;
  if (precision == Precision::kFloat) {
    if (!float_path_) return Status::kUnsupported;
    return run_float(input, output, batch);
  }
  return run_int8(input, output, batch);
}

Status QuantizedMlp::run_int8(const float* input, float* output, uint32_t batch) {
  int8_t* cur = q_buffers_[0];
  int8_t* other = q_buffers_[1];
  int8_t* skip = q_buffers_[2];
  // Timing builds attribute the run to stages (xd/rtcore/stage_profile.h); off: no cost.
  const bool profiled = stage_profiled_ && xd_stage_profile_on() != 0;
  uint64_t mark = profiled ? xd_stage_profile_begin() : 0;
  nn::quantize_f32_s8(input, cur, static_cast<int32_t>(batch * info_.input_dim), input_scale_,
                      input_zero_point_);
  for (uint32_t i = 0; i < info_.layer_count; ++i) {
    const Layer& L = layers_[i];
    if (L.skip == NetSkip::kSave) memcpy(skip, cur, static_cast<size_t>(batch) * L.in);
    uint64_t requantize_before = 0;
    if (profiled) {
      xd_stage_profile_end(XD_PROFILE_ELEMENTWISE, mark);
      xd_stage_profile_add_macs(static_cast<uint64_t>(batch) * L.in * L.out);
      requantize_before = xd_stage_profile_ticks(XD_PROFILE_REQUANTIZE);
      mark = xd_stage_profile_begin();
    }
    const nn::FcDims dims{static_cast<int32_t>(batch), static_cast<int32_t>(L.in),
                          static_cast<int32_t>(L.out)};
    nn::FcQuant q;
    q.input_offset = -L.in_zero_point;
    q.output_offset = L.out_zero_point;
    q.activation_min = L.activation == NetActivation::kRelu ? L.out_zero_point : -128;
    q.activation_max = 127;
    q.multiplier = L.multiplier;
    q.shift = L.shift;
    q.weight_sums = L.weight_sums;
    q.packed_weights = L.packed_weights;
    XD_RETURN_IF_ERROR(nn::fully_connected_s8(dims, q, cur, L.weights, L.bias, other, kernel_path_));
    if (profiled) {  // the kernel books its requantization itself when it separates it
      const uint64_t requantize = xd_stage_profile_ticks(XD_PROFILE_REQUANTIZE) - requantize_before;
      xd_stage_profile_end(XD_PROFILE_LAYERS, mark + requantize);
      mark = xd_stage_profile_begin();
    }
    if (L.skip == NetSkip::kAdd) {
      XD_RETURN_IF_ERROR(nn::add_s8(other, skip, other, static_cast<int32_t>(batch * L.out), L.add));
    }
    int8_t* t = cur;
    cur = other;
    other = t;
  }
  nn::dequantize_s8_f32(cur, output, static_cast<int32_t>(batch * info_.output_dim), info_.output_scale,
                        info_.output_zero_point);
  if (profiled) xd_stage_profile_end(XD_PROFILE_ELEMENTWISE, mark);
  return Status::kOk;
}

Status QuantizedMlp::run_float(const float* input, float* output, uint32_t batch) {
  float* cur = f_buffers_[0];
  float* other = f_buffers_[1];
  float* skip = f_buffers_[2];
  memcpy(cur, input, sizeof(float) * batch * info_.input_dim);
  for (uint32_t i = 0; i < info_.layer_count; ++i) {
    const Layer& L = layers_[i];
    const size_t out_count = static_cast<size_t>(batch) * L.out;
    if (L.skip == NetSkip::kSave) memcpy(skip, cur, sizeof(float) * batch * L.in);
    const nn::FcDims dims{static_cast<int32_t>(batch), static_cast<int32_t>(L.in),
                          static_cast<int32_t>(L.out)};
    const nn::Activation act =
        L.activation == NetActivation::kRelu ? nn::Activation::kRelu : nn::Activation::kNone;
    XD_RETURN_IF_ERROR(nn::fully_connected_f32(dims, cur, L.float_weights, L.float_bias, act, other));
    if (L.skip == NetSkip::kAdd) {
      for (size_t k = 0; k < out_count; ++k) other[k] += skip[k];
    }
    float* t = cur;
    cur = other;
    other = t;
  }
  memcpy(output, cur, sizeof(float) * batch * info_.output_dim);
  return Status::kOk;
}

}  // namespace xd::planners
