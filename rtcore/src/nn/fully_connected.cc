#include "xd/rtcore/nn/fully_connected.h"

#include "fully_connected_internal.h"
#include "xd/rtcore/nn/quantization.h"

namespace xd::nn {
namespace detail {

void fully_connected_s8_reference(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                                  const int8_t* weights, const int32_t* bias, int8_t* output) {
  const int32_t in = dims.in_features;
  const int32_t out = dims.out_features;
  for (int32_t b = 0; b < dims.batches; ++b) {
    const int8_t* x = input + static_cast<size_t>(b) * in;
    int8_t* y = output + static_cast<size_t>(b) * out;
    for (int32_t o = 0; o < out; ++o) {
      const int8_t* w = weights + static_cast<size_t>(o) * in;
      int32_t acc = bias != nullptr ? bias[o] : 0;
      for (int32_t i = 0; i < in; ++i) acc += static_cast<int32_t>(w[i]) * (x[i] + quant.input_offset);
      y[o] = finish_output(acc, quant.multiplier[o], quant.shift[o], quant);
    }
  }
}

}  // namespace detail

namespace {

Status validate(const FcDims& dims, const FcQuant& quant, const int8_t* input, const int8_t* weights,
                const int8_t* output) {
  if (input == nullptr || weights == nullptr || output == nullptr) return Status::kInvalidArgument;
  if (quant.multiplier == nullptr || quant.shift == nullptr) return Status::kInvalidArgument;
  if (dims.batches < 1 || dims.in_features < 1 || dims.in_features > kMaxFcFeatures ||
      dims.out_features < 1 || dims.out_features > kMaxFcFeatures) {
    return Status::kInvalidArgument;
  }
  if (quant.input_offset < -127 || quant.input_offset > 128) return Status::kInvalidArgument;
  if (quant.output_offset < -128 || quant.output_offset > 127) return Status::kInvalidArgument;
  if (quant.activation_min < -128 || quant.activation_max > 127 ||
      quant.activation_min > quant.activation_max) {
    return Status::kInvalidArgument;
  }
  // Branch-free: this runs on every call, once per output channel.
  uint32_t bad = 0;
  for (int32_t o = 0; o < dims.out_features; ++o) {
    const uint32_t shift = static_cast<uint32_t>(quant.shift[o]);  // in [-31, 30]: both sign bits clear
    bad |= (shift + 31u) | (30u - shift) | static_cast<uint32_t>(quant.multiplier[o]);
  }
  return (bad >> 31) != 0 ? Status::kInvalidArgument : Status::kOk;
}

}  // namespace

bool kernel_path_available(KernelPath path) {
  switch (path) {
    case KernelPath::kAuto:
    case KernelPath::kReference:
      return true;
    case KernelPath::kAvx2:
      return detail::cpu_has_avx2();
    case KernelPath::kAvxVnni:
      return detail::cpu_has_avx_vnni();
    case KernelPath::kArmDsp:
      return detail::cpu_has_arm_dsp();
  }
  return false;
}

KernelPath best_kernel_path() {
  if (kernel_path_available(KernelPath::kArmDsp)) return KernelPath::kArmDsp;
  if (kernel_path_available(KernelPath::kAvxVnni)) return KernelPath::kAvxVnni;
  return kernel_path_available(KernelPath::kAvx2) ? KernelPath::kAvx2 : KernelPath::kReference;
}

const char* kernel_path_name(KernelPath path) {
  switch (path) {
    case KernelPath::kAuto: return "auto";
    case KernelPath::kReference: return "reference";
    case KernelPath::kAvx2: return "avx2";
    case KernelPath::kAvxVnni: return "avx_vnni";
    case KernelPath::kArmDsp: return "arm_dsp";
  }
  return "unknown";
}

size_t fully_connected_s8_get_buffer_size(const FcDims&) { return 0; }

void weight_sums_s8(const int8_t* weights, int32_t out_features, int32_t in_features, int32_t* sums) {
  for (int32_t o = 0; o < out_features; ++o) {
    int32_t s = 0;
    for (int32_t i = 0; i < in_features; ++i) s += weights[static_cast<size_t>(o) * in_features + i];
    sums[o] = s;
  }
}

size_t fc_packed_weights_bytes(int32_t out_features, int32_t in_features) {
  return detail::fc_packed_weights_bytes_arm_dsp(out_features, in_features);
}

Status fc_pack_weights_s8(const int8_t* weights, int32_t out_features, int32_t in_features, int16_t* dst,
                          size_t dst_bytes) {
  if (weights == nullptr || dst == nullptr || reinterpret_cast<uintptr_t>(dst) % 8 != 0) {
    return Status::kInvalidArgument;
  }
  const size_t need = fc_packed_weights_bytes(out_features, in_features);
  if (need == 0) return Status::kUnsupported;
  if (dst_bytes < need) return Status::kInvalidArgument;
  detail::fc_pack_weights_arm_dsp(weights, out_features, in_features, dst);
  return Status::kOk;
}

Status fully_connected_s8(const FcDims& dims, const FcQuant& quant, const int8_t* input,
                          const int8_t* weights, const int32_t* bias, int8_t* output, KernelPath path) {
  XD_RETURN_IF_ERROR(validate(dims, quant, input, weights, output));
  if (quant.packed_weights != nullptr &&
      (dims.in_features > kMaxPackedFcFeatures || dims.out_features > kMaxPackedFcFeatures)) {
    return Status::kInvalidArgument;
  }
  if (path == KernelPath::kAuto) path = best_kernel_path();
  if (!kernel_path_available(path)) return Status::kUnsupported;
  if (path == KernelPath::kAvxVnni) {
    detail::fully_connected_s8_avx_vnni(dims, quant, input, weights, bias, output);
  } else if (path == KernelPath::kArmDsp) {
    detail::fully_connected_s8_arm_dsp(dims, quant, input, weights, bias, output);
  } else if (path == KernelPath::kAvx2) {
    detail::fully_connected_s8_avx2(dims, quant, input, weights, bias, output);
  } else {
    detail::fully_connected_s8_reference(dims, quant, input, weights, bias, output);
  }
  return Status::kOk;
}

}  // namespace xd::nn
