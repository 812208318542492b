#include "quantizer.h"

#include "byte_writer.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "xd/planners/quantized_mlp.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::learn {
namespace {

using planners::NetSkip;
using planners::QuantizedMlp;

using Quant = ActivationQuant;
Quant quant_for(FloatNet::Range r) { return activation_quant(r); }

// Symmetric int8 per output channel: scale max |w| / 127 (floored), levels -127 .. 127.
void quantize_weights(const FloatLayer& L, std::vector<float>* wscale, std::vector<int8_t>* wq) {
  wscale->assign(L.out, 0.0f);
  wq->assign(static_cast<size_t>(L.in) * L.out, 0);
  for (uint32_t o = 0; o < L.out; ++o) {
    float m = 0.0f;
    for (uint32_t i = 0; i < L.in; ++i)
      m = std::max(m, std::fabs(L.weights[static_cast<size_t>(o) * L.in + i]));
    (*wscale)[o] = std::max(m / 127.0f, 1e-7f);  // a floor keeps the multiplier representable
    for (uint32_t i = 0; i < L.in; ++i) {
      const float w = L.weights[static_cast<size_t>(o) * L.in + i] / (*wscale)[o];
      (*wq)[static_cast<size_t>(o) * L.in + i] = static_cast<int8_t>(std::clamp(std::lround(w), -127l, 127l));
    }
  }
}

// The section bytes for these calibration ranges (trace: input, per-layer output and sum).
void write_section(const FloatNet& net, const FloatNet::Trace& trace, const QuantizeOptions& options,
                   std::vector<uint8_t>* section) {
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
    std::vector<float> wscale;
    std::vector<int8_t> wq;
    quantize_weights(L, &wscale, &wq);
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
}

std::string check_rows(const FloatNet& net, const std::vector<float>& rows_data, uint32_t rows,
                       const char* what) {
  const std::string problem = net.check();
  if (!problem.empty()) return "quantize: " + problem;
  if (rows == 0 || rows_data.size() != static_cast<size_t>(rows) * net.input_dim()) {
    return std::string("quantize: ") + what + " rows do not match the input dimension";
  }
  return "";
}

}  // namespace

FloatNet::Trace calibration_trace(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                                  double percentile) {
  FloatNet::Trace trace;
  trace.percentile = percentile;
  std::vector<float> out(static_cast<size_t>(rows) * net.output_dim());
  net.forward(calibration.data(), rows, out.data(), &trace);
  return trace;
}

ActivationQuant activation_quant(FloatNet::Range r) {
  float lo = std::min(0.0f, r.lo), hi = std::max(0.0f, r.hi);
  if (hi - lo < 1e-6f) hi = lo + 1e-6f;
  ActivationQuant q;
  q.scale = (hi - lo) / 255.0f;
  const long zp = std::lround(-128.0 - lo / q.scale);
  q.zero_point = static_cast<int32_t>(std::clamp(zp, -128l, 127l));
  return q;
}

void snap_weights_to_int8_grid(FloatNet* net) {
  std::vector<float> wscale;
  std::vector<int8_t> wq;
  for (FloatLayer& L : net->layers) {
    quantize_weights(L, &wscale, &wq);
    for (uint32_t o = 0; o < L.out; ++o) {
      for (uint32_t i = 0; i < L.in; ++i) {
        const size_t k = static_cast<size_t>(o) * L.in + i;
        L.weights[k] = static_cast<float>(wq[k]) * wscale[o];
      }
    }
  }
}

std::string int8_row_errors(const std::vector<uint8_t>& section, const std::vector<float>& input,
                            uint32_t rows, const std::vector<float>& expected,
                            std::vector<float>* row_errors) {
  std::vector<uint32_t> aligned((section.size() + 3) / 4);  // QuantizedMlp needs 4-byte alignment
  std::memcpy(aligned.data(), section.data(), section.size());
  const ByteSpan view(reinterpret_cast<const uint8_t*>(aligned.data()), section.size());
  // The executor's batch is capped (1024 rows): run the rows in chunks of at most that.
  const uint32_t batch = std::min<uint32_t>(rows, 1024);
  size_t need = 0;
  if (rows == 0 || QuantizedMlp::arena_bytes(view, batch, &need) != Status::kOk) {
    return "int8 check: network section invalid";
  }
  std::vector<uint8_t> arena_buf(need);
  Arena arena(arena_buf.data(), arena_buf.size());
  QuantizedMlp mlp;
  const Status s = mlp.configure(view, arena, batch);
  if (s != Status::kOk) return std::string("int8 check: configure failed: ") + status_name(s);
  std::vector<float> out(static_cast<size_t>(rows) * mlp.output_dim());
  if (input.size() != static_cast<size_t>(rows) * mlp.input_dim() || expected.size() != out.size()) {
    return "int8 check: row sizes do not match the network";
  }
  for (uint32_t first = 0; first < rows; first += batch) {
    const uint32_t n = std::min(batch, rows - first);
    if (mlp.run(input.data() + static_cast<size_t>(first) * mlp.input_dim(),
                out.data() + static_cast<size_t>(first) * mlp.output_dim(), n) != Status::kOk) {
      return "int8 check: run failed";
    }
  }
  const uint32_t width = mlp.output_dim();
  row_errors->assign(rows, 0.0f);
  for (size_t i = 0; i < out.size(); ++i) {
    float& e = (*row_errors)[i / width];
    e = std::fmax(e, std::fabs(out[i] - expected[i]));
  }
  return "";
}

std::string int8_max_abs_error(const std::vector<uint8_t>& section, const std::vector<float>& input,
                               uint32_t rows, const std::vector<float>& expected, float* error) {
  std::vector<float> row_errors;
  const std::string err = int8_row_errors(section, input, rows, expected, &row_errors);
  if (!err.empty()) return err;
  *error = row_errors.empty() ? 0.0f : *std::max_element(row_errors.begin(), row_errors.end());
  return "";
}

std::string quantize_net(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                         const QuantizeOptions& options, std::vector<uint8_t>* section) {
  const std::string problem = check_rows(net, calibration, rows, "calibration");
  if (!problem.empty()) return problem;
  write_section(net, calibration_trace(net, calibration, rows, options.activation_percentile), options,
                section);
  return "";
}

std::string quantize_net_searched(const FloatNet& net, const std::vector<float>& calibration, uint32_t rows,
                                  const std::vector<float>& holdout, uint32_t holdout_rows,
                                  const QuantizeOptions& options, std::vector<uint8_t>* section,
                                  CalibrationReport* report) {
  std::string err = check_rows(net, calibration, rows, "calibration");
  if (err.empty()) err = check_rows(net, holdout, holdout_rows, "held-out");
  if (!err.empty()) return err;
  constexpr size_t kCandidates = sizeof(kSearchPercentiles) / sizeof(kSearchPercentiles[0]);
  std::vector<FloatNet::Trace> traces;
  for (double p : kSearchPercentiles) traces.push_back(calibration_trace(net, calibration, rows, p));
  std::vector<float> reference(static_cast<size_t>(holdout_rows) * net.output_dim());
  net.forward(holdout.data(), holdout_rows, reference.data());
  // The objective: the 95th percentile of the rows' max |int8 - float|. The parity bound is a
  // max over the pack's 16 golden rows, which is about this quantile of the row distribution;
  // the max over 2048 held-out rows would chase a single row instead.
  float held_out_max = 0.0f;
  auto error_of = [&](const FloatNet::Trace& trace, float* error) {
    std::vector<uint8_t> bytes;
    write_section(net, trace, options, &bytes);
    std::vector<float> row_errors;
    const std::string e = int8_row_errors(bytes, holdout, holdout_rows, reference, &row_errors);
    if (!e.empty()) return e;
    held_out_max = *std::max_element(row_errors.begin(), row_errors.end());
    const size_t q = (row_errors.size() - 1) * 95 / 100;
    std::nth_element(row_errors.begin(), row_errors.begin() + static_cast<std::ptrdiff_t>(q),
                     row_errors.end());
    *error = row_errors[q];
    return std::string();
  };

  const size_t layers = net.layers.size();
  CalibrationReport rep;
  rep.out_percentile.assign(layers, 0.0);
  rep.sum_percentile.assign(layers, 0.0);
  FloatNet::Trace chosen = calibration_trace(net, calibration, rows, options.activation_percentile);
  float best = 0.0f;
  err = error_of(chosen, &best);
  if (!err.empty()) return err;
  rep.holdout_error_start = best;
  // The last layer keeps its min/max in every trace (the x0 range): only hidden tensors vary.
  for (size_t li = 0; li + 1 < layers; ++li) {
    for (int sum = 0; sum < 2; ++sum) {
      if (sum == 1 && net.layers[li].skip != planners::NetSkip::kAdd) continue;
      double& picked = sum == 0 ? rep.out_percentile[li] : rep.sum_percentile[li];
      picked = options.activation_percentile;
      for (size_t c = 0; c < kCandidates; ++c) {
        FloatNet::Trace candidate = chosen;
        (sum == 0 ? candidate.out : candidate.sum)[li] = (sum == 0 ? traces[c].out : traces[c].sum)[li];
        float e = 0.0f;
        err = error_of(candidate, &e);
        if (!err.empty()) return err;
        if (e < best) {
          best = e;
          chosen = candidate;
          picked = kSearchPercentiles[c];
        }
      }
    }
  }
  rep.holdout_error = best;
  err = error_of(chosen, &best);  // the chosen trace's max, for the report
  if (!err.empty()) return err;
  rep.holdout_max_error = held_out_max;
  write_section(net, chosen, options, section);
  if (report != nullptr) *report = rep;
  return "";
}

std::string describe_calibration(const CalibrationReport& report) {
  std::string s;
  char item[48];
  for (size_t li = 0; li < report.out_percentile.size(); ++li) {
    for (int sum = 0; sum < 2; ++sum) {
      const double p = sum == 0 ? report.out_percentile[li] : report.sum_percentile[li];
      if (p <= 0.0) continue;
      std::snprintf(item, sizeof(item), "%s%s%zu=%g", s.empty() ? "" : " ", sum == 0 ? "out" : "sum", li, p);
      s += item;
    }
  }
  char tail[96];
  std::snprintf(tail, sizeof(tail), " (held-out p95 row error %.4f -> %.4f, max %.4f)",
                report.holdout_error_start, report.holdout_error, report.holdout_max_error);
  return s + tail;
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
