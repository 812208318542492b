#include "pack_writer.h"

#include "byte_writer.h"
#include <cmath>
#include <cstring>

#include "quantizer.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::learn {
namespace {

using namespace planners;

template <typename T>
void put_all(std::vector<uint8_t>& b, const std::vector<T>& v) {
  for (T x : v) {
    if constexpr (std::is_same_v<T, float>) {
      put_f32(b, x);
    } else {
      put_u32(b, x);
    }
  }
}

std::vector<uint8_t> meta_bytes(const PackMeta& m) {
  std::vector<uint8_t> b(m.env, m.env + kEnvNameBytes);
  for (uint32_t v : {m.state_dim, m.action_dim, m.tdr_dim, m.segment_env_steps, m.overlap_env_steps,
                     m.knot_stride_env_steps, m.segment_knots, m.overlap_knots, m.default_segments_k,
                     m.diffusion_steps_t, m.default_ddim_steps, m.time_embed_dim, m.graph_k}) {
    put_u32(b, v);
  }
  put_f32(b, m.graph_alpha);
  put_f32(b, m.cfg_weight);
  put_u32(b, m.tdr_train_steps);
  put_u32(b, m.denoiser_train_steps);
  put_f32(b, m.env_steps_per_tdr_unit);
  put_f32(b, m.segment_env_steps_per_tdr_unit);
  put_u32(b, 0);
  for (float v : m.norm_min) put_f32(b, v);
  for (float v : m.norm_max) put_f32(b, v);
  return b;
}

}  // namespace

std::string build_pack(const PackInputs& in, std::vector<uint8_t>* pack, PackReport* report) {
  PackReport rep;
  QuantizeOptions qo;
  qo.float_weights = in.float_weights;
  qo.activation_percentile = in.activation_percentile;
  std::vector<uint8_t> tdr, den;
  auto quantize = [&](const FloatNet& net, const std::vector<float>& calibration,
                      const std::vector<float>& holdout, std::vector<uint8_t>* section,
                      std::string* choices) {
    const uint32_t dim = std::max(1u, net.input_dim());
    const uint32_t rows = static_cast<uint32_t>(calibration.size() / dim);
    if (holdout.empty()) return quantize_net(net, calibration, rows, qo, section);
    CalibrationReport cal;
    const std::string e = quantize_net_searched(
        net, calibration, rows, holdout, static_cast<uint32_t>(holdout.size() / dim), qo, section, &cal);
    if (e.empty()) *choices = describe_calibration(cal);
    return e;
  };
  std::string err = quantize(in.tdr, in.tdr_calibration, in.tdr_holdout, &tdr, &rep.tdr_calibration);
  if (!err.empty()) return "TDR " + err;
  err = quantize(in.denoiser, in.denoiser_calibration, in.denoiser_holdout, &den, &rep.denoiser_calibration);
  if (!err.empty()) return "denoiser " + err;
  if (in.tdr.golden_batch == 0 || in.denoiser.golden_batch == 0) return "export: a network has no golden rows";
  err = int8_max_abs_error(tdr, in.tdr.golden_input, in.tdr.golden_batch, in.tdr.golden_output, &rep.tdr_max_abs_error);
  if (!err.empty()) return "TDR " + err;
  err = int8_max_abs_error(den, in.denoiser.golden_input, in.denoiser.golden_batch, in.denoiser.golden_output,
                           &rep.denoiser_max_abs_error);
  if (!err.empty()) return "denoiser " + err;

  const Graph& g = in.graph;
  std::vector<uint8_t> graph;
  put_u32(graph, g.vertex_count());
  put_u32(graph, g.state_dim);
  put_u32(graph, g.embed_dim);
  put_u32(graph, static_cast<uint32_t>(g.neighbors.size()));
  put_all(graph, g.states);
  put_all(graph, g.embeddings);
  put_all(graph, g.row_offsets);
  put_all(graph, g.neighbors);
  put_all(graph, g.costs);

  std::vector<uint8_t> sched;
  put_u32(sched, static_cast<uint32_t>(in.alphas_cumprod.size()));
  put_u32(sched, in.meta.time_embed_dim);
  put_all(sched, in.alphas_cumprod);
  put_all(sched, in.time_embedding);

  std::vector<uint8_t> gold;
  put_u32(gold, 2);
  const FloatNet* nets[2] = {&in.tdr, &in.denoiser};
  const uint32_t types[2] = {kSectionTdr, kSectionDenoiser};
  const float errors[2] = {rep.tdr_max_abs_error, rep.denoiser_max_abs_error};
  for (int k = 0; k < 2; ++k) {
    put_u32(gold, types[k]);
    put_u32(gold, nets[k]->golden_batch);
    put_u32(gold, nets[k]->input_dim());
    put_u32(gold, nets[k]->output_dim());
    put_all(gold, nets[k]->golden_input);
    put_all(gold, nets[k]->golden_output);
    put_f32(gold, errors[k]);
  }

  const std::vector<uint8_t> meta = meta_bytes(in.meta);
  const std::vector<uint8_t>* parts[6] = {&meta, &tdr, &graph, &den, &sched, &gold};
  const uint32_t kinds[6] = {kSectionMeta, kSectionTdr, kSectionGraph, kSectionDenoiser, kSectionSchedule, kSectionGolden};
  size_t lengths[6];
  for (int k = 0; k < 6; ++k) lengths[k] = parts[k]->size();
  std::vector<uint8_t> out(BlobWriter::required_bytes(lengths, 6));
  BlobWriter w(MutableByteSpan(out.data(), out.size()), kPackMagic, kPackVersion, 6);
  for (int k = 0; k < 6; ++k) {
    if (w.add_section(kinds[k], parts[k]->data(), parts[k]->size()) != Status::kOk) return "export: blob writer failed";
  }
  size_t total = 0;
  if (w.finish(&total) != Status::kOk) return "export: blob writer failed";
  out.resize(total);
  // The writer's own check: the onboard reader must accept what we wrote.
  std::vector<uint32_t> aligned((total + 3) / 4);
  std::memcpy(aligned.data(), out.data(), total);
  PlannerPack check;
  if (check.open(ByteSpan(reinterpret_cast<const uint8_t*>(aligned.data()), total)) != Status::kOk) {
    return std::string("export: the written pack does not validate: ") + check.error();
  }
  rep.total_bytes = total;
  rep.tdr_bytes = tdr.size();
  rep.graph_bytes = graph.size();
  rep.denoiser_bytes = den.size();
  rep.schedule_bytes = sched.size();
  rep.golden_bytes = gold.size();
  *pack = std::move(out);
  if (report != nullptr) *report = rep;
  return "";
}

}  // namespace xd::learn
