#include "quantizer.h"

#include "byte_writer.h"
#include <algorithm>
#include <cmath>
#include <cstring>

#include "xd/rtcore/byte_reader.h"

namespace xd::learn {
namespace {

using planners::NetSkip;


struct Quant {
  float scale = 1.0f;
  int32_t zero_point = 0;
};

// Asymmetric int8 for a float range; the range always contains 0 so that 0 is exact.
Quant quant_for(FloatNet::Range r) {
  float lo = std::min(0.0f, r.lo), hi = std::max(0.0f, r.hi);
  if (hi - lo < 1e-6f) hi = lo + 1e-6f;
  Quant q;
  q.scale = (hi - lo) / 255.0f;
  const long zp = std::lround(-128.0 - lo / q.scale);
  q.zero_point = static_cast<int32_t>(std::clamp(zp, -128l, 127l));
  return q;
}

}  // namespace

std::string quantize_net(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                         const QuantizeOptions& options, std::vector<uint8_t>* section) {
  const std::string problem = net.check();
  if (!problem.empty()) return "quantize: " + problem;
  if (rows == 0 || calibration.size() != static_cast<size_t>(rows) * net.input_dim()) {
    return "quantize: calibration rows do not match the input dimension";
  }
  FloatNet::Trace trace;
  trace.percentile = options.activation_percentile;
  std::vector<float> out(static_cast<size_t>(rows) * net.output_dim());
  net.forward(calibration.data(), rows, out.data(), &trace);

  std::vector<uint8_t> b;
  const Quant in_q = quant_for(trace.input);
  put_u32(b, planners::kNetFormat);
  put_u32(b, static_cast<uint32_t>(net.layers.size()));
  put_u32(b, net.input_dim());
  put_u32(b, net.output_dim());
  put_u32(b, options.float_weights ? planners::kNetFlagFloatWeights : 0u);
  put_f32(b, in_q.scale);
  put_i32(b, in_q.zero_point);
  put_u32(b, 0);
  float in_scale = in_q.scale;
  for (size_t li = 0; li < net.layers.size(); ++li) {
    const FloatLayer& L = net.layers[li];
    const Quant oq = quant_for(trace.out[li]);
    const bool adds = L.skip == NetSkip::kAdd;
    const Quant sq = adds ? quant_for(trace.sum[li]) : Quant{0.0f, 0};
    put_u32(b, L.in);
    put_u32(b, L.out);
    put_u32(b, static_cast<uint32_t>(L.activation));
    put_u32(b, static_cast<uint32_t>(L.skip));
    put_f32(b, oq.scale);
    put_i32(b, oq.zero_point);
    put_f32(b, sq.scale);
    put_i32(b, sq.zero_point);
    std::vector<float> wscale(L.out);
    std::vector<int8_t> wq(static_cast<size_t>(L.in) * L.out);
    for (uint32_t o = 0; o < L.out; ++o) {
      float m = 0.0f;
      for (uint32_t i = 0; i < L.in; ++i) m = std::max(m, std::fabs(L.weights[static_cast<size_t>(o) * L.in + i]));
      wscale[o] = std::max(m / 127.0f, 1e-7f);  // a floor keeps the multiplier representable
      for (uint32_t i = 0; i < L.in; ++i) {
        const float w = L.weights[static_cast<size_t>(o) * L.in + i] / wscale[o];
        wq[static_cast<size_t>(o) * L.in + i] = static_cast<int8_t>(std::clamp(std::lround(w), -127l, 127l));
      }
    }
    for (int8_t w : wq) b.push_back(static_cast<uint8_t>(w));
    while (b.size() % 4 != 0) b.push_back(0);
    for (uint32_t o = 0; o < L.out; ++o) {
      const double q = std::round(static_cast<double>(L.bias[o]) / (static_cast<double>(in_scale) * wscale[o]));
      put_i32(b, static_cast<int32_t>(std::clamp(q, -1073741824.0, 1073741824.0)));
    }
    for (float s : wscale) put_f32(b, s);
    if (options.float_weights) {
      for (float w : L.weights) put_f32(b, w);
      for (float v : L.bias) put_f32(b, v);
    }
    in_scale = adds ? sq.scale : oq.scale;
  }
  *section = std::move(b);
  return "";
}

std::string dequantize_net(const uint8_t* section, size_t bytes, const std::vector<float>& golden_input,
                           uint32_t golden_rows, FloatNet* net) {
  ByteReader r(ByteSpan(section, bytes));
  if (r.u32() != planners::kNetFormat) return "dequantize: not a network section of this format";
  const uint32_t layer_count = r.u32();
  const uint32_t input_dim = r.u32();
  (void)r.u32();  // output_dim: checked by FloatNet::check through the chain
  const uint32_t flags = r.u32();
  float in_scale = r.f32();
  (void)r.i32();
  (void)r.u32();
  if (r.status() != Status::kOk || layer_count == 0 || layer_count > planners::kMaxNetLayers) {
    return "dequantize: bad network header";
  }
  FloatNet n;
  for (uint32_t li = 0; li < layer_count; ++li) {
    FloatLayer L;
    L.in = r.u32();
    L.out = r.u32();
    L.activation = static_cast<planners::NetActivation>(r.u32());
    L.skip = static_cast<NetSkip>(r.u32());
    const float out_scale = r.f32();
    (void)r.i32();
    const float sum_scale = r.f32();
    (void)r.i32();
    if (r.status() != Status::kOk || L.in == 0 || L.out == 0 || L.in > planners::kMaxNetFeatures ||
        L.out > planners::kMaxNetFeatures) {
      return "dequantize: bad layer header " + std::to_string(li);
    }
    const size_t count = static_cast<size_t>(L.in) * L.out;
    std::vector<int8_t> wq(count);
    for (size_t k = 0; k < count; ++k) wq[k] = static_cast<int8_t>(r.u8());
    for (size_t k = count; k % 4 != 0; ++k) (void)r.u8();
    std::vector<int32_t> bq(L.out);
    for (uint32_t o = 0; o < L.out; ++o) bq[o] = r.i32();
    std::vector<float> wscale(L.out);
    for (uint32_t o = 0; o < L.out; ++o) wscale[o] = r.f32();
    L.weights.resize(count);
    L.bias.resize(L.out);
    if (flags & planners::kNetFlagFloatWeights) {
      for (float& w : L.weights) w = r.f32();
      for (float& b : L.bias) b = r.f32();
    } else {
      for (uint32_t o = 0; o < L.out; ++o) {
        for (uint32_t i = 0; i < L.in; ++i) {
          L.weights[static_cast<size_t>(o) * L.in + i] = wq[static_cast<size_t>(o) * L.in + i] * wscale[o];
        }
        L.bias[o] = static_cast<float>(static_cast<double>(bq[o]) * in_scale * wscale[o]);
      }
    }
    if (r.status() != Status::kOk) return "dequantize: section truncated in layer " + std::to_string(li);
    in_scale = L.skip == NetSkip::kAdd ? sum_scale : out_scale;
    n.layers.push_back(std::move(L));
  }
  const std::string problem = n.check();
  if (!problem.empty()) return "dequantize: " + problem;
  if (n.input_dim() != input_dim || golden_input.size() != static_cast<size_t>(golden_rows) * input_dim) {
    return "dequantize: golden rows do not match the input dimension";
  }
  n.golden_batch = golden_rows;
  n.golden_input = golden_input;
  n.golden_output.resize(static_cast<size_t>(golden_rows) * n.output_dim());
  n.forward(golden_input.data(), golden_rows, n.golden_output.data());
  *net = std::move(n);
  return "";
}

}  // namespace xd::learn
