// xdtool inspect FILE: validates any xdiffuser blob (planner pack, dataset) in full and
// lists its sections. Exits 1 with the reason on a truncated or damaged file.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "xd/host/atomic_file.h"
#include "xd/host/cli.h"
#include "xd/host/file_reader.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"

#include <string>

#if defined(XD_TOOL_SIM)
#include "xd/sim/dataset_io.h"
#endif

#if defined(XD_TOOL_PACKS)
#include "xd/planners/planner_pack.h"
#endif

namespace xd::tool {
namespace {

#if defined(XD_TOOL_SIM)
int inspect_npz(const char* path, const std::vector<uint8_t>& bytes) {
  sim::Dataset d;
  std::string why;
  const Status s = sim::decode_dataset(ByteSpan(bytes.data(), bytes.size()), &d, &why);
  if (s != Status::kOk) {
    std::fprintf(stderr, "inspect: %s: npz dataset rejected: %s (%s)\n", path, why.c_str(), status_name(s));
    return 1;
  }
  std::printf("%s: npz dataset, %zu bytes, %zu rows, observation dim %u, action dim %u, %zu episodes, env '%s'\n",
              path, bytes.size(), d.rows(), d.observation_dim, d.action_dim, d.episodes(),
              d.env.empty() ? "(not named)" : d.env.c_str());
  return 0;
}
#endif

void print_fourcc(uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((v >> (8 * i)) & 0xff);
    std::putchar(c >= 32 && c < 127 ? c : '?');
  }
}

#if defined(XD_TOOL_PACKS)
// What a planner pack section holds, with "int8" where its weights are.
std::string pack_section_type(const planners::PlannerPack& pack, uint32_t type) {
  using namespace planners;
  auto net = [](const NetworkInfo& n) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "network int8 per-channel%s: %u layers, %u -> %u, width %u, %u params",
                  n.has_float_weights ? " + float copy" : "", n.layer_count, n.input_dim, n.output_dim, n.max_width,
                  n.parameter_count);
    return std::string(buf);
  };
  char buf[240];
  if (type == kSectionMeta) {
    const PackMeta& m = pack.meta();
    std::snprintf(buf, sizeof(buf), "meta f32/u32: env %s, state %u, tdr %u, K %u, T %u, DDIM %u, k %u, alpha %.1f, "
                  "trained %u/%u steps, pace %.3f (segments %.3f) env steps/TDR unit", m.env, m.state_dim, m.tdr_dim,
                  m.default_segments_k, m.diffusion_steps_t, m.default_ddim_steps, m.graph_k, m.graph_alpha,
                  m.tdr_train_steps, m.denoiser_train_steps, m.env_steps_per_tdr_unit,
                  m.segment_env_steps_per_tdr_unit);
    return buf;
  }
  if (type == kSectionTdr) return "TDR encoder, " + net(pack.tdr_info());
  if (type == kSectionDenoiser) return "denoiser, " + net(pack.denoiser_info());
  if (type == kSectionGraph) {
    std::snprintf(buf, sizeof(buf), "graph f32 states/embeddings, u32 CSR: %u vertices, %u directed edges",
                  pack.graph().vertex_count, pack.graph().edge_count());
    return buf;
  }
  if (type == kSectionSchedule) {
    std::snprintf(buf, sizeof(buf), "schedule f32: T %zu alphas_cumprod + time embedding", pack.alphas_cumprod().size());
    return buf;
  }
  if (type == kSectionGolden) {
    std::string s = "golden f32 rows:";
    for (uint32_t i = 0; i < pack.golden_count(); ++i) {
      GoldenRecord g;
      if (pack.golden(i, &g) != Status::kOk) continue;
      std::snprintf(buf, sizeof(buf), " %s x%u (int8 max err %.4f)", g.network == kSectionTdr ? "TDRN" : "DNSN",
                    g.batch, g.int8_max_abs_error);
      s += buf;
    }
    return s;
  }
  if (type == kSectionSampler) {
    const PackSampler& smp = pack.sampler();
    std::string s =
        smp.fixed_schedule() ? "sampler u32: fixed schedule t =" : "sampler u32: uniform DDIM schedule";
    for (uint32_t t : smp.timesteps) s += " " + std::to_string(t);
    s += smp.guidance_folded ? ", guidance folded (1 row per segment and step)" : ", guidance pair (2 rows)";
    char eta[64];
    snprintf(eta, sizeof(eta), ", waypoint guidance eta %.2f", static_cast<double>(smp.guidance_scale));
    return s + eta;
  }
  return "unknown";
}
#endif

}  // namespace

int run_inspect(int argc, char** argv) {
  CLI::App app("", "inspect");
  app.description(
      "Validates an xdiffuser file (header, sizes, CRCs of the file and of every section; npz\n"
      "datasets whole) and lists its sections. Exit code 1 if it is damaged.");
  std::string file_arg, graph_json_arg;
  app.add_option("FILE", file_arg, "planner pack, xdds or npz dataset, or any xdiffuser blob")->required();
  app.add_option("--graph-json", graph_json_arg, "write a planner pack's graph for `xdtool plot --graph`");
  int exit_code = 0;
  if (!cli::parse(app, argc, argv, &exit_code)) return exit_code;
  const char* file = file_arg.c_str();
  const char* graph_json = graph_json_arg.empty() ? nullptr : graph_json_arg.c_str();
  std::vector<uint8_t> bytes;
  const std::string read_error = host::read_whole_file(file, host::kMaxDatasetFileBytes, &bytes);
  if (!read_error.empty()) {
    std::fprintf(stderr, "inspect: %s\n", read_error.c_str());
    return 1;
  }
#if defined(XD_TOOL_SIM)
  // An npz archive (OGBench's dataset format) is not a blob: the dataset reader checks it whole.
  if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] == 'K') {
    if (graph_json != nullptr) {  // checked first: the listing must not look like success
      std::fprintf(stderr, "inspect: %s is an npz dataset, not a planner pack: no graph for --graph-json\n",
                   file);
      return 1;
    }
    return inspect_npz(file, bytes);
  }
#endif
  if (bytes.size() < kBlobHeaderBytes) {
    std::fprintf(stderr, "inspect: %s: truncated: %zu bytes, shorter than the %zu-byte header\n", file,
                 bytes.size(), kBlobHeaderBytes);
    return 1;
  }
  // The file names its own type; the type's reader checks magic and version again.
  const uint32_t magic = load_le32(bytes.data());
  const uint16_t version = load_le16(bytes.data() + 4);
  BlobReader reader;
  const Status s = reader.open(ByteSpan(bytes.data(), bytes.size()), magic, version);
  if (s != Status::kOk) {
    std::fprintf(stderr, "inspect: %s: %s (%s", file, reader.error().message, status_name(s));
    if (reader.error().section >= 0) std::fprintf(stderr, ", section %d", reader.error().section);
    std::fprintf(stderr, ")\n");
    return 1;
  }
#if defined(XD_TOOL_PACKS)
  planners::PlannerPack pack;
  std::vector<uint32_t> aligned;  // the pack reader needs 4-byte alignment
  if (magic == planners::kPackMagic) {
    aligned.resize((bytes.size() + 3) / 4);
    std::memcpy(aligned.data(), bytes.data(), bytes.size());
    const Status ps = pack.open(ByteSpan(reinterpret_cast<const uint8_t*>(aligned.data()), bytes.size()));
    if (ps != Status::kOk) {
      std::fprintf(stderr, "inspect: %s: planner pack rejected: %s (%s)\n", file, pack.error(),
                   status_name(ps));
      return 1;
    }
  }
#endif
  std::printf("%s: type ", file);
  print_fourcc(magic);
  std::printf(" version %u, %zu bytes, %u sections, all CRCs ok\n", version, bytes.size(), reader.section_count());
  for (uint16_t i = 0; i < reader.section_count(); ++i) {
    const BlobSection sec = reader.section(i);
    std::printf("  ");
    print_fourcc(sec.type);
    std::printf("  %10zu bytes at offset %zu", sec.bytes.size(),
                static_cast<size_t>(sec.bytes.data() - bytes.data()));
#if defined(XD_TOOL_PACKS)
    if (pack.is_open()) std::printf("  %s", pack_section_type(pack, sec.type).c_str());
#endif
    std::printf("\n");
  }
  if (graph_json != nullptr) {
#if defined(XD_TOOL_PACKS)
    if (!pack.is_open()) {
      std::fprintf(stderr, "inspect: %s is not a planner pack: no graph to write\n", file);
      return 1;
    }
    const planners::GraphView& g = pack.graph();
    // float as the number type: coordinates as the shortest text that reads back the same.
    using FloatJson = nlohmann::basic_json<nlohmann::ordered_map, std::vector, std::string, bool,
                                           std::int64_t, std::uint64_t, float>;
    FloatJson vertices = FloatJson::array(), edges = FloatJson::array();
    for (uint32_t v = 0; v < g.vertex_count; ++v) {
      vertices.push_back({g.state(v)[0], g.state_dim > 1 ? g.state(v)[1] : 0.0f});
      for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) {
        if (g.neighbors[e] > v) edges.push_back({v, g.neighbors[e]});  // undirected: each edge once
      }
    }
    FloatJson graph;
    graph["vertices"] = std::move(vertices);
    graph["edges"] = std::move(edges);
    const std::string why = host::write_file_atomically(graph_json, graph.dump() + "\n");
    if (!why.empty()) {
      std::fprintf(stderr, "inspect: %s\n", why.c_str());
      return 1;
    }
    std::printf("wrote the graph (%u vertices) to %s\n", g.vertex_count, graph_json);
#else
    std::fprintf(stderr, "inspect: this xdtool was built without planner packs\n");
    return 1;
#endif
  }
  return 0;
}

}  // namespace xd::tool
