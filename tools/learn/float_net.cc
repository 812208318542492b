#include "float_net.h"

#include "byte_writer.h"
#include <algorithm>
#include <cmath>
#include <cstring>

#include "xd/host/atomic_file.h"
#include "xd/host/file_reader.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::learn {
namespace {

using planners::NetActivation;
using planners::NetSkip;

constexpr uint32_t kFileMagic = fourcc("XDFN");
constexpr uint16_t kFileVersion = 1;
constexpr uint32_t kSectionLayers = fourcc("LAYR");
constexpr uint32_t kSectionGolden = fourcc("GOLD");


}  // namespace

std::string FloatNet::check() const {
  if (layers.empty()) return "no layers";
  bool pending = false;
  uint32_t skip_dim = 0;
  for (size_t i = 0; i < layers.size(); ++i) {
    const FloatLayer& L = layers[i];
    if (i > 0 && L.in != layers[i - 1].out) return "layer " + std::to_string(i) + ": input does not chain";
    if (L.weights.size() != static_cast<size_t>(L.in) * L.out || L.bias.size() != L.out) {
      return "layer " + std::to_string(i) + ": weight or bias size";
    }
    if (L.skip == NetSkip::kSave) {
      if (pending) return "nested skip";
      pending = true;
      skip_dim = L.in;
    } else if (L.skip == NetSkip::kAdd) {
      if (!pending || skip_dim != L.out) return "skip add without matching save";
      pending = false;
    }
  }
  if (pending) return "unclosed skip";
  return "";
}

void FloatNet::forward(const float* input, uint32_t rows, float* output, Trace* trace) const {
  const uint32_t in_dim = input_dim();
  std::vector<float> cur(input, input + static_cast<size_t>(rows) * in_dim), next, skip;
  auto widen = [](Range& r, const std::vector<float>& v, bool first) {
    for (size_t k = 0; k < v.size(); ++k) {
      if (first && k == 0) r.lo = r.hi = v[0];
      r.lo = std::min(r.lo, v[k]);
      r.hi = std::max(r.hi, v[k]);
    }
  };
  const double p = trace != nullptr ? std::clamp(trace->percentile, 50.0, 100.0) : 100.0;
  auto percentile_range = [p](Range& r, std::vector<float> v) {  // by value: nth_element reorders
    if (v.empty()) return;
    const size_t last = v.size() - 1;
    const size_t lo_i = static_cast<size_t>(std::floor((100.0 - p) / 100.0 * static_cast<double>(last)));
    const size_t hi_i = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(last)));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo_i), v.end());
    r.lo = v[lo_i];
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(hi_i), v.end());
    r.hi = v[hi_i];
  };
  auto calibrate = [&](Range& r, const std::vector<float>& v, bool is_last) {
    if (p >= 100.0 || is_last) widen(r, v, true);
    else percentile_range(r, v);
  };
  if (trace != nullptr) {
    trace->out.assign(layers.size(), Range());
    trace->sum.assign(layers.size(), Range());
    widen(trace->input, cur, true);
  }
  for (size_t li = 0; li < layers.size(); ++li) {
    const FloatLayer& L = layers[li];
    if (L.skip == NetSkip::kSave) skip = cur;
    next.assign(static_cast<size_t>(rows) * L.out, 0.0f);
    for (uint32_t r = 0; r < rows; ++r) {
      const float* x = cur.data() + static_cast<size_t>(r) * L.in;
      for (uint32_t o = 0; o < L.out; ++o) {
        const float* w = L.weights.data() + static_cast<size_t>(o) * L.in;
        double acc = L.bias[o];
        for (uint32_t i = 0; i < L.in; ++i) acc += static_cast<double>(w[i]) * x[i];
        float y = static_cast<float>(acc);
        if (L.activation == NetActivation::kRelu && y < 0.0f) y = 0.0f;
        next[static_cast<size_t>(r) * L.out + o] = y;
      }
    }
    const bool is_last = li + 1 == layers.size();
    if (trace != nullptr) calibrate(trace->out[li], next, is_last);
    if (L.skip == NetSkip::kAdd) {
      for (size_t k = 0; k < next.size(); ++k) next[k] += skip[k];
      if (trace != nullptr) calibrate(trace->sum[li], next, is_last);
    }
    cur.swap(next);
  }
  std::copy(cur.begin(), cur.end(), output);
}

FloatNet make_residual_mlp_shape(uint32_t in, uint32_t width, uint32_t blocks, uint32_t out) {
  FloatNet net;
  auto add = [&](uint32_t a, uint32_t b, NetActivation act, NetSkip skip) {
    FloatLayer L;
    L.in = a;
    L.out = b;
    L.activation = act;
    L.skip = skip;
    L.weights.assign(static_cast<size_t>(a) * b, 0.0f);
    L.bias.assign(b, 0.0f);
    net.layers.push_back(std::move(L));
  };
  add(in, width, NetActivation::kRelu, NetSkip::kNone);
  for (uint32_t k = 0; k < blocks; ++k) {
    add(width, width, NetActivation::kRelu, NetSkip::kSave);
    add(width, width, NetActivation::kNone, NetSkip::kAdd);
  }
  add(width, out, NetActivation::kNone, NetSkip::kNone);
  return net;
}

FloatNet make_plain_mlp_shape(uint32_t in, const std::vector<uint32_t>& hidden, uint32_t out) {
  FloatNet net;
  uint32_t prev = in;
  std::vector<uint32_t> dims = hidden;
  dims.push_back(out);
  for (size_t k = 0; k < dims.size(); ++k) {
    FloatLayer L;
    L.in = prev;
    L.out = dims[k];
    L.activation = k + 1 < dims.size() ? NetActivation::kRelu : NetActivation::kNone;
    L.weights.assign(static_cast<size_t>(L.in) * L.out, 0.0f);
    L.bias.assign(L.out, 0.0f);
    net.layers.push_back(std::move(L));
    prev = dims[k];
  }
  return net;
}

std::string save_float_net(const std::string& path, const FloatNet& net) {
  const std::string problem = net.check();
  if (!problem.empty()) return "save_float_net: " + problem;
  std::vector<uint8_t> layers, golden;
  put_u32(layers, static_cast<uint32_t>(net.layers.size()));
  put_u32(layers, net.train_steps);
  for (const FloatLayer& L : net.layers) {
    put_u32(layers, L.in);
    put_u32(layers, L.out);
    put_u32(layers, static_cast<uint32_t>(L.activation));
    put_u32(layers, static_cast<uint32_t>(L.skip));
    for (float w : L.weights) put_f32(layers, w);
    for (float b : L.bias) put_f32(layers, b);
  }
  put_u32(golden, net.golden_batch);
  for (float v : net.golden_input) put_f32(golden, v);
  for (float v : net.golden_output) put_f32(golden, v);
  const size_t lengths[2] = {layers.size(), golden.size()};
  std::vector<uint8_t> out(BlobWriter::required_bytes(lengths, 2));
  BlobWriter w(MutableByteSpan(out.data(), out.size()), kFileMagic, kFileVersion, 2);
  size_t total = 0;
  if (w.add_section(kSectionLayers, layers.data(), layers.size()) != Status::kOk ||
      w.add_section(kSectionGolden, golden.data(), golden.size()) != Status::kOk || w.finish(&total) != Status::kOk) {
    return "save_float_net: blob writer failed";
  }
  const std::string write_error = host::write_file_atomically(path, out.data(), total);
  return write_error.empty() ? "" : "save_float_net: " + write_error;
}

std::string load_float_net(const std::string& path, FloatNet* net) {
  std::vector<uint8_t> bytes;
  const std::string read_error = host::read_whole_file(path, host::kMaxPackFileBytes, &bytes);
  if (!read_error.empty()) return read_error;
  BlobReader blob;
  if (blob.open(ByteSpan(bytes.data(), bytes.size()), kFileMagic, kFileVersion) != Status::kOk) {
    return path + ": not a valid float net file: " + blob.error().message;
  }
  ByteSpan ls, gs;
  if (blob.find(kSectionLayers, &ls) != Status::kOk || blob.find(kSectionGolden, &gs) != Status::kOk) {
    return path + ": missing section";
  }
  FloatNet n;
  ByteReader r(ls);
  const uint32_t count = r.u32();
  n.train_steps = r.u32();
  if (count > planners::kMaxNetLayers) return path + ": too many layers";
  for (uint32_t i = 0; i < count && r.status() == Status::kOk; ++i) {
    FloatLayer L;
    L.in = r.u32();
    L.out = r.u32();
    L.activation = static_cast<NetActivation>(r.u32());
    L.skip = static_cast<NetSkip>(r.u32());
    if (L.in > planners::kMaxNetFeatures || L.out > planners::kMaxNetFeatures) return path + ": layer too wide";
    L.weights.resize(static_cast<size_t>(L.in) * L.out);
    L.bias.resize(L.out);
    for (float& w : L.weights) w = r.f32();
    for (float& b : L.bias) b = r.f32();
    n.layers.push_back(std::move(L));
  }
  if (r.status() != Status::kOk || r.remaining() != 0) return path + ": layer section malformed";
  const std::string problem = n.check();
  if (!problem.empty()) return path + ": " + problem;
  ByteReader g(gs);
  n.golden_batch = g.u32();
  const size_t in_n = static_cast<size_t>(n.golden_batch) * n.input_dim();
  const size_t out_n = static_cast<size_t>(n.golden_batch) * n.output_dim();
  if (n.golden_batch > 1024 || g.remaining() != 4 * (in_n + out_n)) return path + ": golden section malformed";
  n.golden_input.resize(in_n);
  n.golden_output.resize(out_n);
  for (float& v : n.golden_input) v = g.f32();
  for (float& v : n.golden_output) v = g.f32();
  *net = std::move(n);
  return "";
}

}  // namespace xd::learn
