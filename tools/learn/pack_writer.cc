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

std::vector<uint8_t> sampler_bytes(const std::vector<uint32_t>& timesteps, bool folded,
                                   float guidance_scale) {
  std::vector<uint8_t> b;
  put_u32(b, kSamplerFormat);
  put_u32(b, folded ? kSamplerFlagGuidanceFolded : 0u);
  put_u32(b, static_cast<uint32_t>(timesteps.size()));
  put_f32(b, guidance_scale);
  put_all(b, timesteps);
  return b;
}

void put_golden(std::vector<uint8_t>& gold, uint32_t type, uint32_t batch, uint32_t in_dim, uint32_t out_dim,
                const float* input, const float* output, float error) {
  put_u32(gold, type);
  put_u32(gold, batch);
  put_u32(gold, in_dim);
  put_u32(gold, out_dim);
  for (size_t i = 0; i < size_t{batch} * in_dim; ++i) put_f32(gold, input[i]);
  for (size_t i = 0; i < size_t{batch} * out_dim; ++i) put_f32(gold, output[i]);
  put_f32(gold, error);
}

// Seals the sections (META, TDRN, GRPH, DNSN, SCHD, GOLD, SMPL) into a version-2 pack and
// checks that the onboard reader accepts it.
std::string seal_pack(const std::vector<const std::vector<uint8_t>*>& parts, std::vector<uint8_t>* pack,
                      size_t* total_out) {
  const uint32_t kinds[7] = {kSectionMeta,     kSectionTdr,    kSectionGraph,  kSectionDenoiser,
                             kSectionSchedule, kSectionGolden, kSectionSampler};
  size_t lengths[7];
  for (int k = 0; k < 7; ++k) lengths[k] = parts[k]->size();
  std::vector<uint8_t> out(BlobWriter::required_bytes(lengths, 7));
  BlobWriter w(MutableByteSpan(out.data(), out.size()), kPackMagic, kPackVersion, 7);
  for (int k = 0; k < 7; ++k) {
    if (w.add_section(kinds[k], parts[k]->data(), parts[k]->size()) != Status::kOk)
      return "export: blob writer failed";
  }
  size_t total = 0;
  if (w.finish(&total) != Status::kOk) return "export: blob writer failed";
  out.resize(total);
  std::vector<uint32_t> aligned((total + 3) / 4);
  std::memcpy(aligned.data(), out.data(), total);
  PlannerPack check;
  if (check.open(ByteSpan(reinterpret_cast<const uint8_t*>(aligned.data()), total)) != Status::kOk) {
    return std::string("export: the written pack does not validate: ") + check.error();
  }
  *pack = std::move(out);
  *total_out = total;
  return "";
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
    put_golden(gold, types[k], nets[k]->golden_batch, nets[k]->input_dim(), nets[k]->output_dim(),
               nets[k]->golden_input.data(), nets[k]->golden_output.data(), errors[k]);
  }

  const std::vector<uint8_t> meta = meta_bytes(in.meta);
  const std::vector<uint8_t> sampler = sampler_bytes({}, false, 0.0f);  // a teacher: the free schedule
  size_t total = 0;
  const std::string sealed = seal_pack({&meta, &tdr, &graph, &den, &sched, &gold, &sampler}, pack, &total);
  if (!sealed.empty()) return sealed;
  rep.total_bytes = total;
  rep.tdr_bytes = tdr.size();
  rep.graph_bytes = graph.size();
  rep.denoiser_bytes = den.size();
  rep.schedule_bytes = sched.size();
  rep.golden_bytes = gold.size();
  if (report != nullptr) *report = rep;
  return "";
}

}  // namespace xd::learn

namespace xd::learn {

std::string build_student_pack(const StudentPackInputs& in, std::vector<uint8_t>* pack, PackReport* report) {
  using namespace planners;
  PlannerPack source;
  if (in.source == nullptr || source.open(ByteSpan(in.source->data(), in.source->size())) != Status::kOk) {
    return std::string("distill: the source pack does not open: ") + (in.source ? source.error() : "none");
  }
  if (!(in.guidance_scale >= 0.0f && in.guidance_scale <= 1.0f)) {
    return "distill: the guidance scale must be in [0, 1]";
  }
  if (in.timesteps.empty() || in.timesteps.size() > kMaxSamplerSteps)
    return "distill: schedule length out of range";
  BlobReader blob;
  if (blob.open(ByteSpan(in.source->data(), in.source->size()), kPackMagic, source.format_version()) !=
      Status::kOk) {
    return "distill: the source pack's envelope";
  }
  auto section = [&](uint32_t type) {
    ByteSpan s;
    if (blob.find(type, &s) != Status::kOk) return std::vector<uint8_t>();  // open() checked them all
    return std::vector<uint8_t>(s.data(), s.data() + s.size());
  };
  const std::vector<uint8_t> tdr = section(kSectionTdr), graph = section(kSectionGraph),
                             sched = section(kSectionSchedule);
  PackReport rep;
  QuantizeOptions qo;
  qo.activation_percentile = in.activation_percentile;
  std::vector<uint8_t> den;
  const uint32_t dim = std::max(1u, in.student.input_dim());
  const uint32_t rows = static_cast<uint32_t>(in.calibration.size() / dim);
  std::string err;
  if (in.holdout.empty()) {
    err = quantize_net(in.student, in.calibration, rows, qo, &den);
  } else {
    CalibrationReport cal;
    err = quantize_net_searched(in.student, in.calibration, rows, in.holdout,
                                static_cast<uint32_t>(in.holdout.size() / dim), qo, &den, &cal);
    if (err.empty()) rep.denoiser_calibration = describe_calibration(cal);
  }
  if (!err.empty()) return "denoiser " + err;
  if (in.student.golden_batch == 0) return "distill: the student has no golden rows";
  err = int8_max_abs_error(den, in.student.golden_input, in.student.golden_batch, in.student.golden_output,
                           &rep.denoiser_max_abs_error);
  if (!err.empty()) return "denoiser " + err;

  // GOLD: the source's TDR records as they are, the student's denoiser rows.
  std::vector<uint8_t> gold;
  uint32_t records = 1;
  for (uint32_t i = 0; i < source.golden_count(); ++i) {
    GoldenRecord g;
    if (source.golden(i, &g) == Status::kOk && g.network == kSectionTdr) ++records;
  }
  put_u32(gold, records);
  for (uint32_t i = 0; i < source.golden_count(); ++i) {
    GoldenRecord g;
    if (source.golden(i, &g) != Status::kOk || g.network != kSectionTdr) continue;
    put_golden(gold, g.network, g.batch, g.in_dim, g.out_dim, g.input.data(), g.float_output.data(),
               g.int8_max_abs_error);
    rep.tdr_max_abs_error = std::max(rep.tdr_max_abs_error, g.int8_max_abs_error);
  }
  put_golden(gold, kSectionDenoiser, in.student.golden_batch, in.student.input_dim(), in.student.output_dim(),
             in.student.golden_input.data(), in.student.golden_output.data(), rep.denoiser_max_abs_error);

  PackMeta m = source.meta();
  m.default_ddim_steps = static_cast<uint32_t>(in.timesteps.size());
  m.denoiser_train_steps = in.student.train_steps;
  const std::vector<uint8_t> meta = meta_bytes(m);
  const std::vector<uint8_t> sampler = sampler_bytes(in.timesteps, true, in.guidance_scale);
  size_t total = 0;
  err = seal_pack({&meta, &tdr, &graph, &den, &sched, &gold, &sampler}, pack, &total);
  if (!err.empty()) return err;
  rep.total_bytes = total;
  rep.tdr_bytes = tdr.size();
  rep.graph_bytes = graph.size();
  rep.denoiser_bytes = den.size();
  rep.schedule_bytes = sched.size();
  rep.golden_bytes = gold.size();
  if (report != nullptr) *report = rep;
  return "";
}

}  // namespace xd::learn
