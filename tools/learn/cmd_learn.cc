// xdtool train-tdr | build-graph | train-denoiser | export: the learning pipeline's CLI.
// Each command reads a dataset (never a maze map), writes its artefact into --run DIR and
// prints one JSON summary line at the end (after the progress lines).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "float_net.h"
#include "graph_builder.h"
#include "learn_data.h"
#include "local_ranks.h"
#include "pack_export.h"
#include "pack_writer.h"
#include "quantizer.h"
#include "schedule.h"
#include "trainers.h"
#include "xd/host/cli.h"
#include "xd/planners/compositional_sampler.h"
#include "xd/planners/denoiser_layout.h"
#include "xd/host/atomic_file.h"
#include "xd/host/decimal.h"
#include "xd/host/file_reader.h"
#include "xd/planners/planner_pack.h"

#if __has_include("xd/sim/dataset_io.h")
#include "xd/sim/dataset_io.h"
#include "xd/sim/maze_layout.h"
#define XD_LEARN_HAVE_DATASET_IO 1
#endif
#if defined(XD_TOOL_SIM)
#include "xd/planners/car_model.h"
#include "xd/sim/car_rs_join.h"
#endif

namespace xd::tool {
namespace {

namespace dl = planners::denoiser;
using learn::FloatNet;

// A learning command's options: declared with their ranges for CLI11 (xd/host/cli.h: ranges in --help
// and in the errors, overflow and NaN refused); the given ones land in Args as checked text.
struct Args {
  std::map<std::string, std::string> kv;
  std::string get(const std::string& k, const std::string& d = "") const {
    auto it = kv.find(k);
    return it == kv.end() ? d : it->second;
  }
  bool has(const std::string& k) const { return kv.count(k) != 0; }
  double num(const std::string& k, double d) const { return has(k) ? std::atof(get(k).c_str()) : d; }
  // Integers read whole (num's double holds 2^53 at most): seeds.
  uint64_t u64(const std::string& k, uint64_t d) const {
    return has(k) ? std::strtoull(get(k).c_str(), nullptr, 10) : d;
  }
};

enum class Kind : uint8_t { kText, kFlag, kInteger, kReal };
struct OptionSpec {
  const char* name;  // without the leading --
  Kind kind;
  const char* help;
  const char* default_text = "";  // shown in --help; the command applies the default itself
  double lo = 0, hi = 0;          // kInteger, kReal: the valid range
  bool required = false;
};
OptionSpec text(const char* name, const char* help, bool required = false) {
  return {name, Kind::kText, help, "", 0, 0, required};
}
OptionSpec flag(const char* name, const char* help) { return {name, Kind::kFlag, help}; }
OptionSpec integer(const char* name, const char* help, const char* default_text, double lo, double hi) {
  return {name, Kind::kInteger, help, default_text, lo, hi};
}
OptionSpec real(const char* name, const char* help, const char* default_text, double lo, double hi) {
  return {name, Kind::kReal, help, default_text, lo, hi};
}

const OptionSpec kData = {
    "data", Kind::kText, "dataset file (xdds, npz) or synthetic:corridor[:episodes]", "", 0, 0, true};
const OptionSpec kRun = {"run", Kind::kText, "the run directory DIR (inputs and outputs)", "", 0, 0, true};

// A training command's options: --data, --run, the ones train-tdr and train-denoiser share
// (fill_common, with their defaults), then its own.
std::vector<OptionSpec> train_options(const char* steps, const char* batch, const char* lr,
                                      std::initializer_list<OptionSpec> own) {
  std::vector<OptionSpec> specs = {
      kData,
      kRun,
      integer("steps", "training steps (with --resume: the total)", steps, 1, 1e8),
      integer("batch", "batch size", batch, 1, 65536),
      real("lr", "learning rate", lr, 1e-9, 1.0),
      integer("warmup", "linear learning-rate warm-up steps", "0", 0, 1e8),
      real("lr-final-ratio", "cosine decay to lr x this at --steps", "1", 0.0, 1.0),
      integer("threads", "LibTorch intra-op threads", "1", 1, 256),
      integer("seed", "training seed", "1", 0, 18446744073709551615.0),
      flag("resume", "continue from DIR's checkpoint"),
      integer("checkpoint-every", "steps between checkpoints", "2000", 1, 1e8),
      integer("progress-every", "steps between progress lines", "500", 1, 1e8),
      flag("quiet", "no progress lines"),
      flag("stage-times",
           "print wall and CPU milliseconds per step of each stage (batch, compute, reduce, optimiser)")};
  specs.insert(specs.end(), own.begin(), own.end());
  return specs;
}

// The data-parallel options (trainers.h: TrainCommon::parallel); false with a message when
// they do not fit together.
bool fill_parallel(const Args& a, const char* cmd, learn::TrainCommon* c) {
  learn::DataParallelOptions& p = c->parallel;
  p.world_size = static_cast<uint32_t>(a.num("world-size", 1));
  p.rank = static_cast<uint32_t>(a.num("rank", 0));
  p.timeout_s = static_cast<uint32_t>(a.num("dp-timeout", 60));
  if (p.world_size > 1 || a.has("master")) {
    const std::string master = a.get("master");
    const size_t colon = master.rfind(':');
    const std::string port_text = colon == std::string::npos ? "" : master.substr(colon + 1);
    uint64_t port = 0;
    if (colon == 0 || colon == std::string::npos || !host::parse_decimal(port_text, 1, 65535, &port).empty()) {
      std::fprintf(stderr, "%s: --master must be HOST:PORT with a port in 1..65535 (got '%s')\n", cmd,
                   master.c_str());
      return false;
    }
    p.master_host = master.substr(0, colon);
    p.master_port = static_cast<uint16_t>(port);
  }
  if (p.world_size > 1) c->quiet = c->quiet || p.rank != 0;  // rank 0 speaks for the group
  const std::string error = learn::check_data_parallel(p, c->batch);
  if (!error.empty()) std::fprintf(stderr, "%s: %s\n", cmd, error.c_str());
  return error.empty();
}

// `--procs N` (N > 1) turns this invocation into the launcher of N local ranks; true when it
// did, with the command's exit status in *exit_code.
bool launched_local_ranks(const Args& a, int argc, char** argv, const char* cmd, int* exit_code) {
  const uint32_t procs = static_cast<uint32_t>(a.num("procs", 1));
  if (procs <= 1) return false;
  if (a.has("world-size") || a.has("rank") || a.has("master")) {
    std::fprintf(stderr,
                 "%s: --procs starts its own ranks: give either --procs or --world-size/--rank/--master\n",
                 cmd);
    *exit_code = 2;
    return true;
  }
  *exit_code = learn::run_local_ranks(cmd, learn::arguments_without_procs(argc, argv), procs);
  return true;
}

// The data-parallel options of train-tdr and train-denoiser (data_parallel.h).
std::vector<OptionSpec> with_parallel_options(std::vector<OptionSpec> specs) {
  specs.insert(
      specs.end(),
      {integer("procs", "train as N data-parallel ranks on this machine (starts N processes)", "1", 1, 64),
       integer("world-size", "data-parallel ranks in all, each process started with its --rank", "1", 1, 256),
       integer("rank", "this process's rank, 0 .. world-size - 1 (rank 0 writes the outputs)", "0", 0, 255),
       text("master", "HOST:PORT of rank 0's rendezvous (needed with --world-size > 1)"),
       integer("dp-timeout", "seconds a rank waits for the others (rendezvous, every all-reduce)", "60", 1,
               3600)});
  return specs;
}

// Parses; false when the caller must return *exit_code now (--help: 0, a usage error: 2).
bool parse(const char* command, const char* description, const std::vector<OptionSpec>& specs, int argc,
           char** argv, Args* out, int* exit_code) {
  CLI::App app("", command);
  app.description(description);
  std::vector<std::string> values(specs.size());  // sized once: CLI11 keeps references into it
  std::vector<CLI::Option*> options(specs.size());
  for (size_t i = 0; i < specs.size(); ++i) {
    const OptionSpec& o = specs[i];
    const std::string name = std::string("--") + o.name;
    if (o.kind == Kind::kFlag) {
      options[i] = app.add_flag(name, o.help);
      continue;
    }
    options[i] = app.add_option(name, values[i], o.help);
    if (*o.default_text != '\0') options[i]->default_str(o.default_text);
    if (o.required) options[i]->required();
    if (o.kind == Kind::kInteger) {
      options[i]->type_name("UINT")->transform(
          cli::integer(static_cast<uint64_t>(o.lo),
                       o.hi >= 18446744073709551615.0 ? UINT64_MAX : static_cast<uint64_t>(o.hi)));
    } else if (o.kind == Kind::kReal) {
      options[i]->type_name("FLOAT")->check(cli::real(o.lo, o.hi));
    }
  }
  if (!cli::parse(app, argc, argv, exit_code)) return false;
  for (size_t i = 0; i < specs.size(); ++i) {
    if (options[i]->count() != 0) out->kv[specs[i].name] = specs[i].kind == Kind::kFlag ? "1" : values[i];
  }
  return true;
}

// "synthetic:corridor[:episodes]" makes the test corridor (episodes 1..kMaxCorridorEpisodes,
// default 400); anything else is a dataset file.
constexpr uint64_t kMaxCorridorEpisodes = 100000;  // 200 rows each: 2e7 rows, about 1 GB
bool load_data(const std::string& spec, sim::Dataset* out, const char* cmd) {
  const std::string corridor = "synthetic:corridor";
  if (spec.rfind("synthetic:", 0) == 0) {
    uint64_t episodes = 400;
    if (spec != corridor) {
      const std::string why =
          spec.rfind(corridor + ":", 0) == 0
              ? host::parse_decimal(spec.substr(corridor.size() + 1), 1, kMaxCorridorEpisodes, &episodes)
              : "the only synthetic data set is synthetic:corridor[:episodes]";
      if (!why.empty()) {
        std::fprintf(stderr, "%s: --data %s: %s\n", cmd, spec.c_str(), why.c_str());
        return false;
      }
    }
    *out = learn::make_corridor_dataset(static_cast<uint32_t>(episodes), 200, 7);
    return true;
  }
#if defined(XD_LEARN_HAVE_DATASET_IO)
  std::string error;
  if (!sim::load_dataset_file(spec, out, &error)) {
    std::fprintf(stderr, "%s: %s\n", cmd, error.c_str());
    return false;
  }
  if (out->rows() == 0 || out->episodes() == 0) {
    std::fprintf(stderr, "%s: %s: empty dataset\n", cmd, spec.c_str());
    return false;
  }
  return true;
#else
  std::fprintf(stderr, "%s: this build has no dataset file reader (sim/dataset_io); use synthetic:corridor\n", cmd);
  return false;
#endif
}

// A command's one-line JSON summary on stdout (after its progress lines).
void print_summary(const nlohmann::ordered_json& summary) {
  std::printf("%s\n", summary.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
  std::fflush(stdout);
}

// x with `decimals` places, as the summary shows it.
double rounded(double x, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(x * scale) / scale;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool ensure_dir(const std::string& dir, const char* cmd) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) std::fprintf(stderr, "%s: cannot create %s: %s\n", cmd, dir.c_str(), ec.message().c_str());
  return !ec;
}

void fill_common(const Args& a, const std::string& run, learn::TrainCommon* c, uint32_t steps, uint32_t batch, float lr) {
  c->steps = static_cast<uint32_t>(a.num("steps", steps));
  c->batch = static_cast<uint32_t>(a.num("batch", batch));
  c->learning_rate = static_cast<float>(a.num("lr", lr));
  c->seed = a.u64("seed", 1);
  c->out_dir = run;
  c->resume = a.has("resume");
  c->checkpoint_every = static_cast<uint32_t>(a.num("checkpoint-every", 2000));
  c->progress_every = static_cast<uint32_t>(a.num("progress-every", 500));
  c->quiet = a.has("quiet");
  c->stage_times = a.has("stage-times");
  c->threads = static_cast<uint32_t>(a.num("threads", 1));
  c->warmup_steps = static_cast<uint32_t>(a.num("warmup", 0));
  c->lr_final_ratio = static_cast<float>(a.num("lr-final-ratio", 1.0));
}

// One of a pack's networks (kSectionTdr or kSectionDenoiser) as a FloatNet, dequantized
// (quantizer.h), with the pack's golden inputs of that network as golden rows and its
// training-step count.
std::string net_from_pack(const std::string& path, uint32_t section, FloatNet* net) {
  std::vector<uint8_t> bytes;  // operator new storage: aligned well beyond the 4 bytes packs need
  const std::string read_error = host::read_whole_file(path, host::kMaxPackFileBytes, &bytes);
  if (!read_error.empty()) return read_error;
  planners::PlannerPack pack;
  if (pack.open(ByteSpan(bytes.data(), bytes.size())) != Status::kOk) return path + ": " + pack.error();
  std::vector<float> golden;
  uint32_t rows = 0;
  for (uint32_t i = 0; i < pack.golden_count(); ++i) {
    planners::GoldenRecord g;
    if (pack.golden(i, &g) == Status::kOk && g.network == section) {
      golden.insert(golden.end(), g.input.begin(), g.input.end());
      rows += g.batch;
    }
  }
  const bool tdr = section == planners::kSectionTdr;
  const ByteSpan network = tdr ? pack.tdr_network() : pack.denoiser_network();
  const std::string err = learn::dequantize_net(network.data(), network.size(), golden, rows, net);
  if (!err.empty()) return path + ": " + err;
  net->train_steps = tdr ? pack.meta().tdr_train_steps : pack.meta().denoiser_train_steps;
  return "";
}

}  // namespace

int run_train_tdr(int argc, char** argv) {
  const std::vector<OptionSpec> specs = with_parallel_options(train_options(
      "20000", "512", "3e-4",
      {real("gamma", "discount (GAS: 0.995 for giant mazes)", "0.99", 0.0, 0.99999),
       real("expectile", "IQL expectile", "0.95", 0.001, 0.999),
       integer("width", "hidden width", "256", 1, 4096), integer("depth", "hidden layers", "3", 1, 16),
       integer("dim", "representation dimension", "32", 1, 256),
       integer("n-step", "n-step targets, n uniform in [1, N]", "1", 1, 10000)}));
  Args a;
  int exit_code = 0;
  if (!parse("train-tdr",
             "Trains the HILP/GAS temporal-distance representation phi (two heads, target networks,\n"
             "expectile loss, geometric goals). Writes DIR/tdr.xdfn (float weights + LibTorch golden\n"
             "rows) and DIR/tdr.ckpt (resume). Reports the held-out rank correlation of ||phi(s)-phi(g)||\n"
             "with in-episode step gaps.",
             specs, argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  if (launched_local_ranks(a, argc, argv, "train-tdr", &exit_code)) return exit_code;
  sim::Dataset data;
  if (!load_data(a.get("data"), &data, "train-tdr")) return 1;
  const std::string run = a.get("run");
  if (!ensure_dir(run, "train-tdr")) return 1;
  learn::TdrTrainOptions o;
  fill_common(a, run, &o.common, 20000, 512, 3e-4f);
  if (!fill_parallel(a, "train-tdr", &o.common)) return 1;
  o.gamma = a.num("gamma", 0.99);
  o.expectile = a.num("expectile", 0.95);
  o.width = static_cast<uint32_t>(a.num("width", 256));
  o.depth = static_cast<uint32_t>(a.num("depth", 3));
  o.dim = static_cast<uint32_t>(a.num("dim", 32));
  o.n_step_max = static_cast<uint32_t>(a.num("n-step", 1));
  const auto t0 = std::chrono::steady_clock::now();
  FloatNet phi;
  const std::string err = learn::train_tdr(data, o, &phi);
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  if (o.common.parallel.rank != 0) return 0;  // rank 0 writes the outputs
  const std::string saved = learn::save_float_net(run + "/tdr.xdfn", phi);
  if (!saved.empty()) {
    std::fprintf(stderr, "train-tdr: %s\n", saved.c_str());
    return 1;
  }
  const double rho = learn::heldout_rank_correlation(data, phi, o.holdout_share, 100);
  print_summary({{"command", "train-tdr"},
                 {"env", data.env},
                 {"steps", phi.train_steps},
                 {"seconds", rounded(seconds_since(t0), 1)},
                 {"heldout_spearman_step_gap", rounded(rho, 4)}});
  return 0;
}

// --car-map-check: GraphOptions::edge_allowed from the maze named by a car dataset's env
// (carmaze-<maze>-<kind>). False with *err when the data is not car data or the build has no car
// simulator.
bool car_map_edge_check(const sim::Dataset& data, double margin_m, learn::GraphOptions* go,
                        std::string* err) {
#if defined(XD_TOOL_SIM)
  sim::MazeKind kind{};
  const std::string& env = data.env;
  const size_t dash = env.find('-', 8);
  if (env.compare(0, 8, "carmaze-") != 0 || data.observation_dim != planners::kCarStateDim ||
      !sim::parse_maze_kind(env.substr(8, dash == std::string::npos ? std::string::npos : dash - 8).c_str(),
                            &kind)) {
    *err = "--car-map-check needs car data (env carmaze-<maze>-..., 5 state dims), not " + env;
    return false;
  }
  const sim::MazeLayout* layout = &sim::MazeLayout::get(kind);
  const planners::CarModel model{};
  const double radius_m = model.wheelbase_m / std::tan(static_cast<double>(model.max_steer_rad));  // 2.0 m
  go->edge_allowed = [layout, model, radius_m, margin_m](const float* a, const float* b) {
    const sim::CarPose pa{a[0], a[1], std::atan2(static_cast<double>(a[3]), a[2])};
    const sim::CarPose pb{b[0], b[1], std::atan2(static_cast<double>(b[3]), b[2])};
    return sim::reeds_shepp_leg_clear(*layout, model, pa, pb, radius_m, margin_m, 0.05);
  };
  return true;
#else
  (void)data;
  (void)margin_m;
  (void)go;
  *err = "--car-map-check needs xdtool built with the simulator";
  return false;
#endif
}

int run_build_graph(int argc, char** argv) {
  Args a;
  int exit_code = 0;
  if (!parse("build-graph",
             "Samples N dataset states uniformly, embeds them with DIR/tdr.xdfn, joins each to its k\n"
             "nearest neighbours in TDR space when the distance is <= alpha (undirected, cost = TDR\n"
             "distance). Unless --fixed-alpha, alpha is raised over 8, 10, 12, 14, 16, 20, ... until the\n"
             "graph is connected. Prints components and the largest share; writes DIR/graph.xdg.\n"
             "--spread S: a share S of the N vertices by farthest-point sampling over positions (the\n"
             "first min(3, D) state dims), after (1 - S) N uniform ones: vertices where the data\n"
             "rarely goes (on the drone data: viewpoints near the bridge; docs/learning.md).\n"
             "--car-map-check (car data, env carmaze-<maze>-...): an offline, map-aware check at build\n"
             "time: a pair is refused when the shortest Reeds-Shepp curve between its states at the car's\n"
             "turning radius (2.0 m) brings the body, grown by --car-margin, into a wall; the planner\n"
             "onboard still never sees the map (docs/car.md).",
             {kData, kRun, integer("n", "graph vertices N", "2000", 2, 1000000),
              integer("k", "nearest neighbours k", "30", 1, 1024),
              real("alpha", "largest edge cost, TDR units", "8", 1e-3, 1e6),
              flag("fixed-alpha", "keep alpha even when the graph is not connected"),
              integer("seed", "sampling seed", "1", 0, 18446744073709551615.0),
              real("spread", "share of vertices by farthest-point sampling", "0", 0.0, 1.0),
              flag("sweep-n", "print the report for N = 500, 1000, 1500, 2000, 3000, 4000 (no file)"),
              flag("car-map-check", "refuse car edges whose Reeds-Shepp curve meets a wall (host-side)"),
              real("car-margin", "the body's clearance in the car map check, m", "0.05", 0.0, 1.0)},
             argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  sim::Dataset data;
  if (!load_data(a.get("data"), &data, "build-graph")) return 1;
  const std::string run = a.get("run");
  FloatNet phi;
  std::string err = learn::load_float_net(run + "/tdr.xdfn", &phi);
  if (!err.empty()) {
    std::fprintf(stderr, "build-graph: %s\n", err.c_str());
    return 1;
  }
  const learn::Limits lim = learn::compute_limits(data);
  learn::GraphOptions go;
  go.vertices_n = static_cast<uint32_t>(a.num("n", 2000));
  go.knn_k = static_cast<uint32_t>(a.num("k", 30));
  go.alpha = static_cast<float>(a.num("alpha", 8));
  go.auto_alpha = !a.has("fixed-alpha");
  go.seed = a.u64("seed", 1);
  go.spread_share = static_cast<float>(a.num("spread", 0.0));
  if (a.has("car-map-check")) {
    std::string check_err;
    if (!car_map_edge_check(data, a.num("car-margin", 0.05), &go, &check_err)) {
      std::fprintf(stderr, "build-graph: %s\n", check_err.c_str());
      return 1;
    }
  }
  std::vector<uint32_t> sizes = {go.vertices_n};
  if (a.has("sweep-n")) sizes = {500, 1000, 1500, 2000, 3000, 4000};
  for (uint32_t n : sizes) {
    go.vertices_n = n;
    const auto t0 = std::chrono::steady_clock::now();
    learn::Graph g;
    err = learn::build_graph(data, phi, lim.min.data(), lim.max.data(), go, &g);
    if (!err.empty()) {
      std::fprintf(stderr, "%s\n", err.c_str());
      return 1;
    }
    char hash[17];
    std::snprintf(hash, sizeof(hash), "%016llx", static_cast<unsigned long long>(learn::graph_hash(g)));
    print_summary({{"command", "build-graph"},
                   {"env", data.env},
                   {"n", n},
                   {"k", g.knn_k},
                   {"alpha", rounded(g.alpha, 1)},
                   {"edges", g.neighbors.size() / 2},
                   {"components", g.components},
                   {"largest_share", rounded(g.largest_share(), 4)},
                   {"refused_pairs", g.refused_pairs},
                   {"hash", hash},
                   {"seconds", rounded(seconds_since(t0), 2)}});
    if (!a.has("sweep-n")) {
      err = learn::save_graph(run + "/graph.xdg", g);
      if (!err.empty()) {
        std::fprintf(stderr, "build-graph: %s\n", err.c_str());
        return 1;
      }
    }
  }
  return 0;
}

namespace {

// --init-from-pack PACK: the pack's denoiser, dequantized, into *net, and *use = net. Without
// the option *use is left as it is. False (the reason printed) when the pack cannot be read.
bool denoiser_from_pack(const Args& a, const char* cmd, FloatNet* net, const FloatNet** use) {
  if (!a.has("init-from-pack")) return true;
  const std::string err = net_from_pack(a.get("init-from-pack"), planners::kSectionDenoiser, net);
  if (!err.empty()) {
    std::fprintf(stderr, "%s: %s\n", cmd, err.c_str());
    return false;
  }
  *use = net;
  return true;
}

constexpr const char* kChannelWeightsHelp =
    "loss weight of each state dimension, comma-separated (e.g. 1,1,0.25,0.25,0.25: the car's "
    "position over its heading and speed); default all 1";

// --channel-weights W0,W1,...: one finite weight in [0, 1000] per state dimension, not all 0.
// False (the reason printed) otherwise; without the option *out stays empty (all 1).
bool channel_weights(const Args& a, const char* cmd, uint32_t state_dim, std::vector<float>* out) {
  if (!a.has("channel-weights")) return true;
  const std::string text = a.get("channel-weights");
  std::vector<float> w;
  bool any = false;
  for (size_t at = 0; at <= text.size();) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    char* end = nullptr;
    const double v = item.empty() ? NAN : std::strtod(item.c_str(), &end);
    if (!std::isfinite(v) || end != item.c_str() + item.size() || v < 0.0 || v > 1000.0) {
      std::fprintf(stderr, "%s: --channel-weights: '%s' is not a weight in [0, 1000]\n", cmd, item.c_str());
      return false;
    }
    any = any || v > 0.0;
    w.push_back(static_cast<float>(v));
    at = comma + 1;
  }
  if (w.size() != state_dim || !any) {
    std::fprintf(stderr, "%s: --channel-weights needs %u weights (one per state dimension), not all 0\n", cmd,
                 state_dim);
    return false;
  }
  *out = std::move(w);
  return true;
}

}  // namespace

int run_train_denoiser(int argc, char** argv) {
  const std::vector<OptionSpec> specs = with_parallel_options(train_options(
      "60000", "256", "2e-4",
      {integer("width", "hidden width", "256", 1, 4096), integer("blocks", "residual blocks", "3", 1, 16),
       text("init-from-pack", "start from PACK.xdp's denoiser (no checkpoint to resume)"),
       flag("quant-aware", "quantization-aware fine-tuning: the loss on the export's int8 scheme, faked"),
       real("qat-percentile", "--quant-aware: hidden activation percentile p (give the export's)", "99.999",
            50.0, 100.0),
       integer("qat-range-every", "--quant-aware: steps between activation range measurements", "500", 1,
               1e8),
       real("qat-consistency",
            "--quant-aware: weight of the mean squared fake-quant vs float output difference", "0", 0.0, 1e6),
       flag("qat-teacher", "--quant-aware: the target is the --init-from-pack net's float output, not x0"),
       text("channel-weights", kChannelWeightsHelp)}));
  Args a;
  int exit_code = 0;
  if (!parse("train-denoiser",
             "Trains the compositional segment denoiser (layout: planners/denoiser_layout.h). Writes\n"
             "DIR/denoiser.xdfn (EMA float weights + LibTorch golden rows) and DIR/denoiser.ckpt.\n"
             "--init-from-pack starts (when there is no checkpoint to resume) from a pack's denoiser,\n"
             "dequantized (its int8 weights re-quantize to themselves), with a fresh optimiser; --steps\n"
             "then counts the new steps. The learning rate warms up linearly over --warmup steps and\n"
             "decays by a cosine to lr x --lr-final-ratio at --steps.\n"
             "--quant-aware fine-tunes on the forward pass the int8 export computes, faked in float\n"
             "(weights per output channel, activations per tensor at the export's points, ranges by the\n"
             "export's rule on its calibration rows at --qat-percentile, re-measured every\n"
             "--qat-range-every steps, straight-through gradients), plus --qat-consistency x the mean\n"
             "squared difference of that forward and the float one; it reports the EMA weights' int8\n"
             "error at every range measurement. Use it with --init-from-pack and a low --lr;\n"
             "--qat-teacher then makes the pack's float output the target instead of the data's x0.",
             specs, argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  if (launched_local_ranks(a, argc, argv, "train-denoiser", &exit_code)) return exit_code;
  sim::Dataset data;
  if (!load_data(a.get("data"), &data, "train-denoiser")) return 1;
  const std::string run = a.get("run");
  if (!ensure_dir(run, "train-denoiser")) return 1;
  learn::DenoiserTrainOptions o;
  fill_common(a, run, &o.common, 60000, 256, 2e-4f);
  if (!fill_parallel(a, "train-denoiser", &o.common)) return 1;
  o.width = static_cast<uint32_t>(a.num("width", 256));
  o.blocks = static_cast<uint32_t>(a.num("blocks", 3));
  o.quant_aware.enabled = a.has("quant-aware");
  o.quant_aware.activation_percentile = a.num("qat-percentile", 99.999);
  o.quant_aware.range_every = static_cast<uint32_t>(a.num("qat-range-every", 500));
  o.quant_aware.consistency = static_cast<float>(a.num("qat-consistency", 0.0));
  o.quant_aware.teacher = a.has("qat-teacher");
  if (!channel_weights(a, "train-denoiser", data.observation_dim, &o.channel_weights)) return 2;
  FloatNet init;
  if (!denoiser_from_pack(a, "train-denoiser", &init, &o.init)) return 1;
  const auto t0 = std::chrono::steady_clock::now();
  FloatNet net;
  const std::string err = learn::train_denoiser(data, o, &net);
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  if (o.common.parallel.rank != 0) return 0;  // rank 0 writes the outputs
  const std::string saved = learn::save_float_net(run + "/denoiser.xdfn", net);
  if (!saved.empty()) {
    std::fprintf(stderr, "train-denoiser: %s\n", saved.c_str());
    return 1;
  }
  print_summary({{"command", "train-denoiser"},
                 {"env", data.env},
                 {"steps", net.train_steps},
                 {"seconds", rounded(seconds_since(t0), 1)}});
  return 0;
}

// xdtool probe-denoiser: the architecture probe of trainers.h (research; nothing is exported).
int run_probe_denoiser(int argc, char** argv) {
  const std::vector<OptionSpec> specs =
      train_options("100000000", "256", "2e-4",
                    {text("maze", "the maze of the data (giant, large, medium): the evaluator's map", true),
                     text("arch", "mlp or tcn"), text("out", "the TSV of measurements", true),
                     integer("width", "mlp: hidden width", "256", 1, 4096),
                     integer("blocks", "mlp: residual blocks", "3", 1, 16),
                     integer("channels", "tcn: channels", "32", 1, 1024),
                     integer("tcn-blocks", "tcn: residual blocks", "4", 1, 8),
                     integer("kernel", "tcn: kernel taps (odd)", "5", 1, 15),
                     integer("groups", "tcn: GroupNorm groups (0: ReLU blocks without norm)", "0", 0, 64),
                     real("seconds", "training wall-clock budget (evaluation excluded)", "900", 1, 1e6),
                     real("eval-every", "seconds of training between measurements", "150", 1, 1e6),
                     integer("pairs", "probe segments per measurement", "256", 2, 65536),
                     text("init-from-pack", "mlp: start from PACK.xdp's denoiser (dequantized)"),
                     integer("state-dims",
                             "keep only the first N dimensions of each state (2: the car's position "
                             "alone, to measure what its heading and speed channels cost); 0: all",
                             "0", 0, 64),
                     text("channel-weights", kChannelWeightsHelp)});
  Args a;
  int exit_code = 0;
  if (!parse("probe-denoiser",
             "Trains one denoiser architecture from scratch for a wall-clock budget (the batches, loss,\n"
             "optimiser and EMA of train-denoiser) and measures, every --eval-every seconds, the loss on a\n"
             "fixed batch and how often single sampled segments between real states 156 steps apart enter\n"
             "a wall of the maze (the evaluator's map). A research probe for choosing the architecture:\n"
             "nothing is exported. Writes one TSV row per measurement to --out. --init-from-pack starts\n"
             "the MLP from a pack's denoiser instead (with --lr 1e-9 and --seconds 1: the pack measured).",
             specs, argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  sim::MazeKind maze;
  if (!sim::parse_maze_kind(a.get("maze").c_str(), &maze)) {
    std::fprintf(stderr, "probe-denoiser: --maze is giant, large or medium\n");
    return 2;
  }
  const std::string arch = a.has("arch") ? a.get("arch") : "mlp";
  if (arch != "mlp" && arch != "tcn") {
    std::fprintf(stderr, "probe-denoiser: --arch is mlp or tcn\n");
    return 2;
  }
  if (static_cast<uint32_t>(a.num("kernel", 5)) % 2 == 0) {
    std::fprintf(stderr, "probe-denoiser: --kernel must be odd\n");
    return 2;
  }
  sim::Dataset data;
  if (!load_data(a.get("data"), &data, "probe-denoiser")) return 1;
  const uint32_t keep_dims = static_cast<uint32_t>(a.num("state-dims", 0));
  if (keep_dims > data.observation_dim || keep_dims == 1) {
    std::fprintf(stderr,
                 "probe-denoiser: --state-dims %u: the data's states have %u dimensions (2 at least)\n",
                 keep_dims, data.observation_dim);
    return 2;
  }
  if (keep_dims != 0 && keep_dims < data.observation_dim) data = learn::first_state_dims(data, keep_dims);
  const std::string run = a.get("run");
  if (!ensure_dir(run, "probe-denoiser")) return 1;
  learn::DenoiserProbeOptions o;
  fill_common(a, run, &o.common, 100000000, 256, 2e-4f);
  o.arch = arch;
  o.width = static_cast<uint32_t>(a.num("width", 256));
  o.blocks = static_cast<uint32_t>(a.num("blocks", 3));
  o.channels = static_cast<uint32_t>(a.num("channels", 32));
  o.tcn_blocks = static_cast<uint32_t>(a.num("tcn-blocks", 4));
  o.kernel = static_cast<uint32_t>(a.num("kernel", 5));
  o.groups = static_cast<uint32_t>(a.num("groups", 0));
  if (o.groups > 0 && o.channels % o.groups != 0) {
    std::fprintf(stderr, "probe-denoiser: --channels must be a multiple of --groups\n");
    return 2;
  }
  o.seconds = a.num("seconds", 900);
  o.eval_every_s = a.num("eval-every", 150);
  o.probe_pairs = static_cast<uint32_t>(a.num("pairs", 256));
  o.maze = &sim::MazeLayout::get(maze);
  o.out_tsv = a.get("out");
  if (!channel_weights(a, "probe-denoiser", data.observation_dim, &o.channel_weights)) return 2;
  FloatNet init;
  if (!denoiser_from_pack(a, "probe-denoiser", &init, &o.init)) return 1;
  const std::string err = learn::probe_denoiser(data, o);
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  return 0;
}

// xdtool unpack: a pack's two networks back to float files, so that a pack whose run directory
// is gone can be rebuilt from it: build-graph, train-denoiser --init-from-pack, export.
int run_unpack(int argc, char** argv) {
  Args a;
  int exit_code = 0;
  if (!parse("unpack",
             "Writes DIR/tdr.xdfn and DIR/denoiser.xdfn from PACK.xdp's int8 networks, dequantized\n"
             "(each int8 weight times its channel scale; re-exporting re-quantizes them to themselves),\n"
             "with the pack's golden inputs as golden rows and its training-step counts. Then\n"
             "build-graph, train-denoiser and export work on DIR as on a fresh run.",
             {text("pack", "the planner pack (.xdp) to read", true), kRun}, argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  const std::string run = a.get("run");
  const struct {
    uint32_t section;
    const char* file;
  } nets[] = {{planners::kSectionTdr, "/tdr.xdfn"}, {planners::kSectionDenoiser, "/denoiser.xdfn"}};
  FloatNet unpacked[2];
  for (size_t k = 0; k < 2; ++k) {  // both networks read before DIR is touched: a bad pack creates nothing
    const std::string err = net_from_pack(a.get("pack"), nets[k].section, &unpacked[k]);
    if (!err.empty()) {
      std::fprintf(stderr, "unpack: %s\n", err.c_str());
      return 1;
    }
  }
  if (!ensure_dir(run, "unpack")) return 1;
  for (size_t k = 0; k < 2; ++k) {
    const auto& n = nets[k];
    const FloatNet& net = unpacked[k];
    const std::string err = learn::save_float_net(run + n.file, net);
    if (!err.empty()) {
      std::fprintf(stderr, "unpack: %s\n", err.c_str());
      return 1;
    }
    print_summary({{"command", "unpack"}, {"file", run + n.file}, {"steps", net.train_steps}});
  }
  return 0;
}

int run_export(int argc, char** argv) {
  Args a;
  int exit_code = 0;
  if (!parse(
          "export",
          "Quantizes DIR/tdr.xdfn and DIR/denoiser.xdfn to int8 (per-channel weights, calibrated\n"
          "activations), adds DIR/graph.xdg, the normalizer (dataset min/max), the cosine schedule,\n"
          "time embeddings and golden rows, and writes one planner pack. K defaults per maze name\n"
          "(giant 8, large 6, medium 3). --float-weights also stores float weights (~4x the int8).\n"
          "Hidden activations are calibrated to their [100-p, p] percentiles (100: min/max);\n"
          "--calibration-search picks each hidden tensor's p (99.9 .. 100) by the int8 error on\n"
          "held-out rows instead (tools/learn/quantizer.h).\n"
          "--pace-percentile Q: the plans' direct pace is the Q-th percentile of step gap over TDR\n"
          "distance on in-episode pairs 8..48 steps apart (2: plans at 1.18-1.20x the map optimum\n"
          "on the stitch packs; 10: 1.36-1.45x; the follower re-times a plan the vehicle falls\n"
          "behind, so a fast pace costs few replans).",
          {kData, kRun, text("out", "the pack to write (PACK.xdp)", true),
           text("env", "the pack's env name (default: the dataset's)"),
           integer("segments", "default segments K (default per maze name)", "", 1, planners::kMaxSegments),
           integer("ddim", "default DDIM steps", "20", 1, dl::kDiffusionSteps),
           flag("float-weights", "also store float weights"),
           real("activation-percentile", "activation calibration percentile p", "99.999", 50.0, 100.0),
           flag("calibration-search", "per-tensor percentile search on held-out rows"),
           real("pace-percentile", "direct pace percentile Q", "2", 0.0, 50.0)},
          argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  sim::Dataset data;
  if (!load_data(a.get("data"), &data, "export")) return 1;
  const std::string run = a.get("run");
  learn::PackInputs in;
  std::string err = learn::load_float_net(run + "/tdr.xdfn", &in.tdr);
  if (err.empty()) err = learn::load_float_net(run + "/denoiser.xdfn", &in.denoiser);
  if (err.empty()) err = learn::load_graph(run + "/graph.xdg", &in.graph);
  if (!err.empty()) {
    std::fprintf(stderr, "export: %s\n", err.c_str());
    return 1;
  }
  learn::ExportSettings settings;
  settings.env = a.get("env", data.env);
  settings.segments_k = static_cast<uint32_t>(a.num("segments", 0));
  settings.ddim_steps = static_cast<uint32_t>(a.num("ddim", 20));
  settings.float_weights = a.has("float-weights");
  settings.activation_percentile = a.num("activation-percentile", 99.999);
  settings.calibration_search = a.has("calibration-search");
  settings.pace_percentile = a.num("pace-percentile", 2.0);
  std::vector<uint8_t> pack;
  learn::PackReport rep;
  planners::PackMeta m;
  err = learn::export_pack(data, in.tdr, in.denoiser, in.graph, settings, &pack, &rep, &m);
  if (!err.empty()) {
    std::fprintf(stderr, "export: %s\n", err.c_str());
    return 1;
  }
  const std::string& env = settings.env;
  const std::string write_error = host::write_file_atomically(a.get("out"), pack.data(), pack.size());
  if (!write_error.empty()) {
    std::fprintf(stderr, "export: %s\n", write_error.c_str());
    return 1;
  }
  print_summary({{"command", "export"},
                 {"env", env},
                 {"bytes", rep.total_bytes},
                 {"tdr_bytes", rep.tdr_bytes},
                 {"graph_bytes", rep.graph_bytes},
                 {"denoiser_bytes", rep.denoiser_bytes},
                 {"schedule_bytes", rep.schedule_bytes},
                 {"golden_bytes", rep.golden_bytes},
                 {"tdr_int8_max_abs_error", rounded(rep.tdr_max_abs_error, 5)},
                 {"denoiser_int8_max_abs_error", rounded(rep.denoiser_max_abs_error, 5)},
                 {"vertices", in.graph.vertex_count()},
                 {"alpha", rounded(in.graph.alpha, 1)},
                 {"env_steps_per_tdr_unit", rounded(m.env_steps_per_tdr_unit, 3)},
                 {"segment_env_steps_per_tdr_unit", rounded(m.segment_env_steps_per_tdr_unit, 3)}});
  if (!rep.denoiser_calibration.empty()) {
    std::fprintf(stderr, "calibration search: tdr %s\ncalibration search: denoiser %s\n",
                 rep.tdr_calibration.c_str(), rep.denoiser_calibration.c_str());
  }
  return 0;
}

// xdtool distill: a pack's denoiser -> a few-step student pack (trainers.h: distill_denoiser).
namespace {

// The teacher's schedule: a fixed one from the pack, else the uniform DDIM schedule the sampler
// runs at the pack's default step count (t = step x T / steps, step = steps-1 .. 0).
std::vector<uint32_t> teacher_schedule(const planners::PlannerPack& pack) {
  const planners::PackSampler& s = pack.sampler();
  if (s.fixed_schedule()) return std::vector<uint32_t>(s.timesteps.begin(), s.timesteps.end());
  const uint32_t steps = pack.meta().default_ddim_steps, ratio = pack.meta().diffusion_steps_t / steps;
  std::vector<uint32_t> t;
  for (uint32_t step = steps; step-- > 0;) t.push_back(step * ratio);
  return t;
}

std::string default_distill_run(const std::string& out) {
  const char* home = std::getenv("HOME");
  const std::string stem = std::filesystem::path(out).stem().string();
  return std::string(home != nullptr && *home != '\0' ? home : ".") + "/.cache/xdiffuser/runs/distill-" +
         stem;
}

}  // namespace

int run_distill(int argc, char** argv) {
  const std::vector<OptionSpec> specs = with_parallel_options(
      {text("pack", "the teacher pack (.xdp)", true),
       kData,
       text("out", "the student pack to write (.xdp)", true),
       integer("steps", "the student's DDIM steps", "4", 1, planners::kMaxSamplerSteps),
       text("run", "checkpoint directory (default ~/.cache/xdiffuser/runs/distill-<out's name>)"),
       integer("round-steps", "training steps per halving round", "6000", 1, 1e8),
       integer("batch", "batch size", "256", 1, 65536),
       real("lr", "learning rate", "1e-4", 1e-9, 1.0),
       integer("warmup", "linear learning-rate warm-up steps per round", "200", 0, 1e8),
       real("lr-final-ratio", "cosine decay to lr x this at each round's end", "0.1", 0.0, 1.0),
       integer("threads", "LibTorch intra-op threads (OpenBLAS threads: OPENBLAS_NUM_THREADS)", "1", 1, 256),
       integer("seed", "training seed", "1", 0, 18446744073709551615.0),
       flag("resume", "continue from the run directory's checkpoint"),
       integer("checkpoint-every", "steps between checkpoints", "1000", 1, 1e8),
       integer("progress-every", "steps between progress lines", "200", 1, 1e8),
       flag("quiet", "no progress lines"),
       flag("stage-times",
            "print wall and CPU milliseconds per step of each stage (batch, compute, reduce, optimiser)"),
       integer("stop-after",
               "stop with a checkpoint after this many steps over all rounds (--resume continues)", "0", 0,
               4294967295.0),
       real("activation-percentile", "activation calibration percentile p", "99.999", 50.0, 100.0),
       real("guidance-scale",
            "the waypoint guidance eta the student's plans take by default (stored in its sampler; "
            "0: the teachers' 0.8). A few-step student pulls to the waypoints at few steps only: "
            "measure (xdtool eval --guidance) and store the best",
            "0", 0.0, 1.0),
       flag("write-on-parity-miss", "write the pack even when it misses the int8 parity bound (exit 3)")});
  Args a;
  int exit_code = 0;
  if (!parse("distill",
             "Progressive distillation of PACK's denoiser into a student that plans in --steps DDIM\n"
             "steps with the classifier-free guidance mix (at the pack's cfg_weight) folded in: one\n"
             "network run per segment and step instead of the pair. Each round halves the teacher's\n"
             "steps (20 -> 10 -> 5 -> ...), the last stops at --steps. --data is the dataset the pack\n"
             "was trained on (xdtool gen-data regenerates it; tools/learn/reproduce_packs.sh has the\n"
             "seeds): its windows are noised to the student's levels, the teacher's steps give the\n"
             "targets. The student is quantized (calibrated on the rows the sampler feeds it) and must\n"
             "pass the int8 parity bound on its golden rows (max |int8 - float| <= 0.05 max(1, |y|));\n"
             "at the default percentile, else with the per-tensor search, else at min/max, else nothing\n"
             "is written (--write-on-parity-miss: written anyway, exit 3, for measurement). TDR, graph,\n"
             "schedule "
             "and META come from PACK unchanged (default_ddim_steps = --steps); the pack's SMPL section\n"
             "stores the student's timesteps and the folded guidance.\n"
             "Data-parallel as train-denoiser (--procs N, or --world-size/--rank/--master): --batch is\n"
             "the global batch; rank 0 writes the checkpoints and the student pack.",
             specs, argc, argv, &a, &exit_code)) {
    return exit_code;
  }
  if (launched_local_ranks(a, argc, argv, "distill", &exit_code)) return exit_code;
  std::vector<uint8_t> source;
  std::string err = host::read_whole_file(a.get("pack"), host::kMaxPackFileBytes, &source);
  planners::PlannerPack pack;
  if (err.empty() && pack.open(ByteSpan(source.data(), source.size())) != Status::kOk) {
    err = a.get("pack") + ": " + pack.error();
  }
  if (!err.empty()) {
    std::fprintf(stderr, "distill: %s\n", err.c_str());
    return 1;
  }
  sim::Dataset data;
  if (!load_data(a.get("data"), &data, "distill")) return 1;
  if (data.observation_dim != pack.meta().state_dim) {
    std::fprintf(stderr, "distill: the dataset has %u state dimensions, the pack %u\n", data.observation_dim,
                 pack.meta().state_dim);
    return 1;
  }
  const std::string run = a.get("run", default_distill_run(a.get("out")));
  if (!ensure_dir(run, "distill")) return 1;
  FloatNet teacher;
  err = net_from_pack(a.get("pack"), planners::kSectionDenoiser, &teacher);
  if (!err.empty()) {
    std::fprintf(stderr, "distill: %s\n", err.c_str());
    return 1;
  }
  learn::DistillOptions o;
  o.common.steps = static_cast<uint32_t>(a.num("round-steps", 6000));
  o.common.batch = static_cast<uint32_t>(a.num("batch", 256));
  o.common.learning_rate = static_cast<float>(a.num("lr", 1e-4));
  o.common.seed = a.u64("seed", 1);
  o.common.out_dir = run;
  o.common.resume = a.has("resume");
  o.common.checkpoint_every = static_cast<uint32_t>(a.num("checkpoint-every", 1000));
  o.common.progress_every = static_cast<uint32_t>(a.num("progress-every", 200));
  o.common.quiet = a.has("quiet");
  o.common.stage_times = a.has("stage-times");
  o.common.threads = static_cast<uint32_t>(a.num("threads", 1));
  o.common.warmup_steps = static_cast<uint32_t>(a.num("warmup", 200));
  o.common.lr_final_ratio = static_cast<float>(a.num("lr-final-ratio", 0.1));
  o.common.stop_at_step = static_cast<uint32_t>(a.num("stop-after", 0));
  if (!fill_parallel(a, "distill", &o.common)) return 1;
  o.target_steps = static_cast<uint32_t>(a.num("steps", 4));
  o.teacher_timesteps = teacher_schedule(pack);
  o.teacher_folded = pack.sampler().guidance_folded;
  o.cfg_weight = pack.meta().cfg_weight;
  if (!o.common.quiet) {
    std::printf("distill: %s -> %s, %zu -> %u steps, guidance w %.2f %s, checkpoints in %s\n",
                a.get("pack").c_str(), a.get("out").c_str(), o.teacher_timesteps.size(), o.target_steps,
                o.cfg_weight, o.teacher_folded ? "(already folded)" : "folded in", run.c_str());
    std::fflush(stdout);
  }
  learn::DistillResult result;
  err = learn::distill_denoiser(data, teacher, o, &result);
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  if (o.common.parallel.rank != 0) return 0;  // rank 0 writes the outputs
  if (!result.finished) {
    std::printf("distill: stopped at round %u step %u (--stop-after); --resume continues from %s\n",
                result.stopped_round + 1, result.stopped_step, run.c_str());
    return 0;
  }
  err = learn::save_float_net(run + "/student.xdfn", result.student);
  if (!err.empty()) {
    std::fprintf(stderr, "distill: %s\n", err.c_str());
    return 1;
  }
  float bound_scale = 1.0f;
  for (float v : result.student.golden_output) bound_scale = std::max(bound_scale, std::fabs(v));
  const float bound = 0.05f * bound_scale;
  learn::StudentPackInputs in;
  in.source = &source;
  in.student = result.student;
  in.calibration = result.calibration;
  in.timesteps = result.timesteps;
  in.guidance_scale = static_cast<float>(a.num("guidance-scale", 0.0));
  std::vector<uint8_t> out;
  learn::PackReport rep;
  // The default percentile, else the per-tensor search on held-out rows, else min/max.
  std::string calibration;
  // Keeps the attempt with the smallest error (the one written if none passes).
  for (int attempt = 0; attempt < 3; ++attempt) {
    in.activation_percentile = attempt == 2 ? 100.0 : a.num("activation-percentile", 99.999);
    in.holdout = attempt == 1 ? result.holdout : std::vector<float>();
    std::vector<uint8_t> candidate;
    learn::PackReport candidate_rep;
    err = learn::build_student_pack(in, &candidate, &candidate_rep);
    if (!err.empty()) break;
    const std::string described = attempt == 1 ? "search: " + candidate_rep.denoiser_calibration
                                               : "percentile " + std::to_string(in.activation_percentile);
    std::fprintf(stderr, "distill: int8 parity (%s): max |int8 - float| %.4f (bound %.4f)\n",
                 described.c_str(), candidate_rep.denoiser_max_abs_error, bound);
    if (out.empty() || candidate_rep.denoiser_max_abs_error < rep.denoiser_max_abs_error) {
      out = std::move(candidate);
      rep = candidate_rep;
      calibration = described;
    }
    if (rep.denoiser_max_abs_error <= bound) break;
  }
  const bool parity_miss = err.empty() && !(rep.denoiser_max_abs_error <= bound);
  if (parity_miss && !a.has("write-on-parity-miss")) {
    err =
        "the student misses the int8 parity bound; nothing written (float weights: " + run + "/student.xdfn)";
  }
  if (!err.empty()) {
    std::fprintf(stderr, "distill: %s\n", err.c_str());
    return 1;
  }
  const std::string write_error = host::write_file_atomically(a.get("out"), out.data(), out.size());
  if (!write_error.empty()) {
    std::fprintf(stderr, "distill: %s\n", write_error.c_str());
    return 1;
  }
  print_summary({{"command", "distill"},
                 {"env", pack.meta().env},
                 {"steps", result.timesteps.size()},
                 {"timesteps", result.timesteps},
                 {"guidance_folded", true},
                 {"guidance_scale", in.guidance_scale > 0.0f ? nlohmann::json(rounded(in.guidance_scale, 4))
                                                             : nlohmann::json(nullptr)},
                 {"train_steps", result.student.train_steps},
                 {"seconds", rounded(result.seconds, 1)},
                 {"bytes", rep.total_bytes},
                 {"denoiser_int8_max_abs_error", rounded(rep.denoiser_max_abs_error, 5)},
                 {"parity_bound", rounded(bound, 5)},
                 {"calibration", calibration}});
  if (parity_miss) {
    std::fprintf(stderr,
                 "distill: %s misses the int8 parity bound: written for measurement only, not to ship\n",
                 a.get("out").c_str());
    return 3;
  }
  return 0;
}

}  // namespace xd::tool
