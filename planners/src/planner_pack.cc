#include "xd/planners/planner_pack.h"
#include "xd/planners/denoiser_layout.h"

#include <string.h>

#include "xd/rtcore/byte_reader.h"

namespace xd::planners {
namespace {

bool finite(float v) { return v == v && v - v == 0.0f; }

bool all_finite(ByteSpan bytes) {
  for (size_t i = 0; i + 4 <= bytes.size(); i += 4) {
    if ((load_le32(bytes.data() + i) & 0x7f800000u) == 0x7f800000u) return false;
  }
  return true;
}

template <typename T>
Span<const T> view(ByteSpan bytes) {
  // Through void*: the pack is checked 4-byte aligned, which strict-alignment targets need to know.
  const void* data = bytes.data();
  return Span<const T>(static_cast<const T*>(data), bytes.size() / sizeof(T));
}

// Checked product of counts; false on overflow past 2^32.
bool mul_ok(uint64_t a, uint64_t b, uint64_t* out) {
  *out = a * b;
  return a == 0 || (*out / a == b && *out <= UINT32_MAX);
}

}  // namespace

Status PlannerPack::fail(Status status, const char* message) {
  open_ = false;
  error_ = message;
  return status;
}

Status PlannerPack::open(ByteSpan bytes) {
  open_ = false;
  meta_ = PackMeta();
  graph_ = GraphView();
  tdr_ = denoiser_ = golden_ = ByteSpan();
  alphas_cumprod_ = time_embedding_ = Span<const float>();
  golden_count_ = 0;
  sampler_ = PackSampler();
  version_ = 0;
  if (bytes.data() == nullptr) return fail(Status::kInvalidArgument, "null buffer");
  if (reinterpret_cast<uintptr_t>(bytes.data()) % 4 != 0) return fail(Status::kInvalidArgument, "buffer not 4-byte aligned");
  // The blob reader takes one version: peek at the header's (offset 4) to pick 1 or 2; any
  // other value, or a short buffer, fails in open() as before.
  const uint16_t version = bytes.size() >= 6 && load_le16(bytes.data() + 4) == kPackVersionNoSampler
                               ? kPackVersionNoSampler
                               : kPackVersion;
  const Status s = blob_.open(bytes, kPackMagic, version);
  if (s != Status::kOk) return fail(s, blob_.error().message);

  ByteSpan meta, graph, schedule;
  if (blob_.find(kSectionMeta, &meta) != Status::kOk) return fail(Status::kNotFound, "no META section");
  if (blob_.find(kSectionTdr, &tdr_) != Status::kOk) return fail(Status::kNotFound, "no TDRN section");
  if (blob_.find(kSectionGraph, &graph) != Status::kOk) return fail(Status::kNotFound, "no GRPH section");
  if (blob_.find(kSectionDenoiser, &denoiser_) != Status::kOk) return fail(Status::kNotFound, "no DNSN section");
  if (blob_.find(kSectionSchedule, &schedule) != Status::kOk) return fail(Status::kNotFound, "no SCHD section");
  if (blob_.find(kSectionGolden, &golden_) != Status::kOk) return fail(Status::kNotFound, "no GOLD section");

  XD_RETURN_IF_ERROR(parse_meta(meta));
  Status net = QuantizedMlp::validate(tdr_, &tdr_info_);
  if (net != Status::kOk) return fail(net, "TDRN: invalid network");
  if (tdr_info_.input_dim != meta_.state_dim || tdr_info_.output_dim != meta_.tdr_dim) {
    return fail(Status::kCorrupt, "TDRN: dims do not match meta (state_dim -> tdr_dim)");
  }
  net = QuantizedMlp::validate(denoiser_, &denoiser_info_);
  if (net != Status::kOk) return fail(net, "DNSN: invalid network");
  // The one place the denoiser layout is checked: the sampler builds its rows from
  // denoiser::layout_for(state_dim) and relies on an open pack matching it.
  const denoiser::Layout layout = denoiser::layout_for(meta_.state_dim);
  if (meta_.segment_knots != denoiser::kSegmentKnots || meta_.overlap_knots != denoiser::kOverlapKnots ||
      meta_.knot_stride_env_steps != denoiser::kKnotStrideEnvSteps ||
      meta_.time_embed_dim != denoiser::kTimeEmbedDim) {
    return fail(Status::kCorrupt,
                "META: segment constants are not the denoiser layout's (40 knots, 14 overlap, 4, 32)");
  }
  if (denoiser_info_.output_dim != layout.output_dim || denoiser_info_.input_dim != layout.input_dim) {
    return fail(Status::kCorrupt, "DNSN: dims do not match denoiser::layout_for(state_dim)");
  }
  XD_RETURN_IF_ERROR(parse_graph(graph));
  XD_RETURN_IF_ERROR(parse_schedule(schedule));
  XD_RETURN_IF_ERROR(parse_golden(golden_));
  if (version == kPackVersion) {
    ByteSpan sampler;
    if (blob_.find(kSectionSampler, &sampler) != Status::kOk)
      return fail(Status::kNotFound, "no SMPL section");
    XD_RETURN_IF_ERROR(parse_sampler(sampler));
  }
  version_ = version;
  open_ = true;
  error_ = "ok";
  return Status::kOk;
}

Status PlannerPack::parse_meta(ByteSpan section) {
  if (section.size() != kMetaBytes) return fail(Status::kCorrupt, "META: wrong size");
  ByteReader r(section);
  const ByteSpan name = r.bytes(kEnvNameBytes);
  bool terminated = false;
  for (size_t i = 0; i < name.size(); ++i) {
    const uint8_t c = name[i];
    if (c == 0) {
      terminated = true;
    } else if (terminated || c < 32 || c > 126) {
      return fail(Status::kCorrupt, "META: env name not printable ASCII, NUL-padded");
    }
  }
  if (!terminated || name[0] == 0) return fail(Status::kCorrupt, "META: env name empty or unterminated");
  memcpy(meta_.env, name.data(), kEnvNameBytes);
  PackMeta& m = meta_;
  m.state_dim = r.u32();
  m.action_dim = r.u32();
  m.tdr_dim = r.u32();
  m.segment_env_steps = r.u32();
  m.overlap_env_steps = r.u32();
  m.knot_stride_env_steps = r.u32();
  m.segment_knots = r.u32();
  m.overlap_knots = r.u32();
  m.default_segments_k = r.u32();
  m.diffusion_steps_t = r.u32();
  m.default_ddim_steps = r.u32();
  m.time_embed_dim = r.u32();
  m.graph_k = r.u32();
  m.graph_alpha = r.f32();
  m.cfg_weight = r.f32();
  m.tdr_train_steps = r.u32();
  m.denoiser_train_steps = r.u32();
  m.env_steps_per_tdr_unit = r.f32();
  m.segment_env_steps_per_tdr_unit = r.f32();
  r.skip(4);
  for (uint32_t i = 0; i < kMaxStateDim; ++i) m.norm_min[i] = r.f32();
  for (uint32_t i = 0; i < kMaxStateDim; ++i) m.norm_max[i] = r.f32();
  if (r.status() != Status::kOk) return fail(Status::kCorrupt, "META: short");
  if (m.state_dim < 1 || m.state_dim > kMaxStateDim || m.action_dim > 64 || m.tdr_dim < 1 || m.tdr_dim > 256) {
    return fail(Status::kCorrupt, "META: dims out of range");
  }
  if (m.knot_stride_env_steps < 1 || m.segment_knots < 2 || m.segment_knots > 1024 ||
      m.overlap_knots >= m.segment_knots || m.segment_env_steps != m.segment_knots * m.knot_stride_env_steps ||
      m.overlap_env_steps != m.overlap_knots * m.knot_stride_env_steps) {
    return fail(Status::kCorrupt, "META: segment constants inconsistent");
  }
  if (!(m.env_steps_per_tdr_unit >= 0.0f && m.env_steps_per_tdr_unit <= 100.0f) ||
      !(m.segment_env_steps_per_tdr_unit >= 0.0f && m.segment_env_steps_per_tdr_unit <= 100.0f)) {
    return fail(Status::kCorrupt, "META: env_steps_per_tdr_unit out of range");
  }
  if (m.default_segments_k < 1 || m.default_segments_k > 64 || m.diffusion_steps_t < 1 ||
      m.diffusion_steps_t > kMaxDiffusionSteps || m.default_ddim_steps < 1 ||
      m.default_ddim_steps > m.diffusion_steps_t || m.time_embed_dim < 1 || m.time_embed_dim > kMaxTimeEmbedDim ||
      m.graph_k < 1) {
    return fail(Status::kCorrupt, "META: sampler constants out of range");
  }
  if (!finite(m.graph_alpha) || m.graph_alpha <= 0.0f || !finite(m.cfg_weight) || m.cfg_weight < 0.0f) {
    return fail(Status::kCorrupt, "META: alpha or cfg weight not finite and positive");
  }
  for (uint32_t i = 0; i < m.state_dim; ++i) {
    if (!finite(m.norm_min[i]) || !finite(m.norm_max[i]) || !(m.norm_min[i] < m.norm_max[i])) {
      return fail(Status::kCorrupt, "META: normalizer needs finite min < max");
    }
  }
  return Status::kOk;
}

Status PlannerPack::parse_graph(ByteSpan section) {
  ByteReader r(section);
  const uint32_t v = r.u32(), sd = r.u32(), ed = r.u32(), e = r.u32();
  if (r.status() != Status::kOk) return fail(Status::kCorrupt, "GRPH: short header");
  if (v < 1 || v > kMaxGraphVertices || e > kMaxGraphEdges) return fail(Status::kCorrupt, "GRPH: counts out of range");
  if (sd != meta_.state_dim || ed != meta_.tdr_dim) return fail(Status::kCorrupt, "GRPH: dims do not match meta");
  uint64_t states_n, emb_n;
  if (!mul_ok(v, sd, &states_n) || !mul_ok(v, ed, &emb_n)) return fail(Status::kCorrupt, "GRPH: size overflow");
  const uint64_t expect = 16 + 4 * (states_n + emb_n + (v + 1ull) + 2ull * e);
  if (section.size() != expect) return fail(Status::kCorrupt, "GRPH: size does not match its counts");
  const ByteSpan states = r.bytes(4 * states_n);
  const ByteSpan emb = r.bytes(4 * emb_n);
  const ByteSpan offsets = r.bytes(4 * (v + 1ull));
  const ByteSpan neighbors = r.bytes(4ull * e);
  const ByteSpan costs = r.bytes(4ull * e);
  if (r.status() != Status::kOk) return fail(Status::kCorrupt, "GRPH: short");
  if (!all_finite(states) || !all_finite(emb)) return fail(Status::kCorrupt, "GRPH: non-finite state or embedding");
  const Span<const uint32_t> off = view<uint32_t>(offsets);
  const Span<const uint32_t> nb = view<uint32_t>(neighbors);
  const Span<const float> cost = view<float>(costs);
  if (off[0] != 0 || off[v] != e) return fail(Status::kCorrupt, "GRPH: row offsets must run from 0 to E");
  for (uint32_t i = 0; i < v; ++i) {
    // Checked before the row is walked: an offset past E would index beyond the edge arrays
    // even if a later offset shows the rows to be out of order.
    if (off[i] > off[i + 1] || off[i + 1] > e)
      return fail(Status::kCorrupt, "GRPH: row offsets not monotonic within 0..E");
    for (uint32_t k = off[i]; k < off[i + 1]; ++k) {
      if (nb[k] >= v || nb[k] == i) return fail(Status::kCorrupt, "GRPH: neighbor index out of range or self loop");
      if (!finite(cost[k]) || cost[k] < 0.0f) return fail(Status::kCorrupt, "GRPH: edge cost not finite and >= 0");
    }
  }
  graph_.vertex_count = v;
  graph_.state_dim = sd;
  graph_.embed_dim = ed;
  graph_.states = view<float>(states);
  graph_.embeddings = view<float>(emb);
  graph_.row_offsets = off;
  graph_.neighbors = nb;
  graph_.costs = cost;
  return Status::kOk;
}

Status PlannerPack::parse_schedule(ByteSpan section) {
  ByteReader r(section);
  const uint32_t t = r.u32(), e = r.u32();
  if (r.status() != Status::kOk) return fail(Status::kCorrupt, "SCHD: short header");
  if (t != meta_.diffusion_steps_t || e != meta_.time_embed_dim) return fail(Status::kCorrupt, "SCHD: T or E differ from meta");
  if (section.size() != 8 + 4ull * t + 4ull * t * e) return fail(Status::kCorrupt, "SCHD: size does not match T and E");
  const ByteSpan ac = r.bytes(4ull * t);
  const ByteSpan emb = r.bytes(4ull * t * e);
  if (!all_finite(ac) || !all_finite(emb)) return fail(Status::kCorrupt, "SCHD: non-finite values");
  const Span<const float> a = view<float>(ac);
  for (uint32_t i = 0; i < t; ++i) {
    if (!(a[i] > 0.0f && a[i] <= 1.0f) || (i > 0 && a[i] > a[i - 1])) {
      return fail(Status::kCorrupt, "SCHD: alphas_cumprod must decrease within (0, 1]");
    }
  }
  alphas_cumprod_ = a;
  time_embedding_ = view<float>(emb);
  return Status::kOk;
}

Status PlannerPack::parse_golden(ByteSpan section) {
  ByteReader r(section);
  const uint32_t count = r.u32();
  if (r.status() != Status::kOk || count > kMaxGoldenRecords) return fail(Status::kCorrupt, "GOLD: bad record count");
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t net = r.u32(), batch = r.u32(), in = r.u32(), out = r.u32();
    if (r.status() != Status::kOk) return fail(Status::kCorrupt, "GOLD: short record");
    const NetworkInfo* info = net == kSectionTdr ? &tdr_info_ : net == kSectionDenoiser ? &denoiser_info_ : nullptr;
    if (info == nullptr || in != info->input_dim || out != info->output_dim || batch < 1 || batch > 1024) {
      return fail(Status::kCorrupt, "GOLD: record does not match a network");
    }
    const ByteSpan values = r.bytes(4ull * batch * (in + out) + 4);
    if (r.status() != Status::kOk) return fail(Status::kCorrupt, "GOLD: short record");
    if (!all_finite(values)) return fail(Status::kCorrupt, "GOLD: non-finite values");
  }
  if (r.remaining() != 0) return fail(Status::kCorrupt, "GOLD: trailing bytes");
  golden_count_ = count;
  return Status::kOk;
}

Status PlannerPack::parse_sampler(ByteSpan section) {
  ByteReader r(section);
  const uint32_t format = r.u32(), flags = r.u32(), steps = r.u32();
  const float guidance = r.f32();
  if (r.status() != Status::kOk) return fail(Status::kCorrupt, "SMPL: short header");
  if (format != kSamplerFormat || (flags & ~kSamplerFlagGuidanceFolded) != 0) {
    return fail(Status::kCorrupt, "SMPL: unknown format or flags");
  }
  if (!(guidance >= 0.0f && guidance <= 1.0f)) {  // NaN too
    return fail(Status::kCorrupt, "SMPL: guidance scale outside [0, 1]");
  }
  if (steps > kMaxSamplerSteps || section.size() != kSamplerHeaderBytes + 4ull * steps) {
    return fail(Status::kCorrupt, "SMPL: step count out of range or not the section size");
  }
  const bool folded = (flags & kSamplerFlagGuidanceFolded) != 0;
  if (folded && steps == 0) return fail(Status::kCorrupt, "SMPL: folded guidance needs a fixed schedule");
  if (steps > 0 && meta_.default_ddim_steps != steps) {
    return fail(Status::kCorrupt, "SMPL: META default_ddim_steps is not the schedule's length");
  }
  const Span<const uint32_t> t = view<uint32_t>(r.bytes(4ull * steps));
  for (uint32_t i = 0; i < steps; ++i) {
    if (t[i] >= meta_.diffusion_steps_t || (i > 0 && t[i] >= t[i - 1])) {
      return fail(Status::kCorrupt, "SMPL: timesteps must decrease strictly below T");
    }
  }
  sampler_.step_count = steps;
  sampler_.timesteps = t;
  if (guidance > 0.0f) sampler_.guidance_scale = guidance;
  sampler_.guidance_folded = folded;
  return Status::kOk;
}

Status PlannerPack::golden(uint32_t index, GoldenRecord* out) const {
  if (!open_) return Status::kNotConfigured;
  if (out == nullptr) return Status::kInvalidArgument;
  if (index >= golden_count_) return Status::kOutOfRange;
  ByteReader r(golden_);
  r.skip(4);
  for (uint32_t i = 0;; ++i) {
    GoldenRecord g;
    g.network = r.u32();
    g.batch = r.u32();
    g.in_dim = r.u32();
    g.out_dim = r.u32();
    const ByteSpan in = r.bytes(4ull * g.batch * g.in_dim);
    const ByteSpan fo = r.bytes(4ull * g.batch * g.out_dim);
    g.int8_max_abs_error = r.f32();
    if (r.status() != Status::kOk) return Status::kCorrupt;  // validated at open
    if (i == index) {
      g.input = view<float>(in);
      g.float_output = view<float>(fo);
      *out = g;
      return Status::kOk;
    }
  }
}

bool PlannerPack::is_for_env(const char* env) const {
  return open_ && env != nullptr && strncmp(meta_.env, env, kEnvNameBytes) == 0;
}

void PlannerPack::normalize(const float* state, float* normalized) const {
  for (uint32_t i = 0; i < meta_.state_dim; ++i) {
    normalized[i] = 2.0f * (state[i] - meta_.norm_min[i]) / (meta_.norm_max[i] - meta_.norm_min[i]) - 1.0f;
  }
}

void PlannerPack::denormalize(const float* normalized, float* state) const {
  for (uint32_t i = 0; i < meta_.state_dim; ++i) {
    state[i] = (normalized[i] + 1.0f) * 0.5f * (meta_.norm_max[i] - meta_.norm_min[i]) + meta_.norm_min[i];
  }
}

}  // namespace xd::planners
