#include "graph_builder.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"

namespace xd::learn {

const float kAlphaLadder[] = {4, 6, 8, 10, 12, 14, 16, 20, 24, 28, 32, 40, 48, 64};
const uint32_t kAlphaLadderSize = sizeof(kAlphaLadder) / sizeof(kAlphaLadder[0]);

namespace {

struct Neighbor {
  float distance;
  uint32_t index;
  bool allowed = true;  // GraphOptions::edge_allowed's answer
};

void build_edges(const std::vector<std::vector<Neighbor>>& knn, float alpha, Graph* g) {
  const uint32_t v = static_cast<uint32_t>(knn.size());
  std::vector<std::vector<std::pair<uint32_t, float>>> adj(v);
  for (uint32_t i = 0; i < v; ++i) {
    for (const Neighbor& n : knn[i]) {
      if (n.distance > alpha) break;  // sorted ascending
      if (!n.allowed) continue;
      adj[i].push_back({n.index, n.distance});
      adj[n.index].push_back({i, n.distance});
    }
  }
  g->row_offsets.assign(1, 0);
  g->neighbors.clear();
  g->costs.clear();
  for (uint32_t i = 0; i < v; ++i) {
    auto& a = adj[i];
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end(), [](const auto& x, const auto& y) { return x.first == y.first; }), a.end());
    for (const auto& e : a) {
      g->neighbors.push_back(e.first);
      g->costs.push_back(e.second);
    }
    g->row_offsets.push_back(static_cast<uint32_t>(g->neighbors.size()));
  }
  g->alpha = alpha;
  count_components(g);
}

}  // namespace

void count_components(Graph* g) {
  const uint32_t v = g->vertex_count();
  std::vector<uint32_t> parent(v);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (uint32_t i = 0; i < v; ++i) {
    for (uint32_t k = g->row_offsets[i]; k < g->row_offsets[i + 1]; ++k) {
      const uint32_t a = find(i), b = find(g->neighbors[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<uint32_t> size(v, 0);
  uint32_t comps = 0, largest = 0;
  for (uint32_t i = 0; i < v; ++i) {
    const uint32_t r = find(i);
    if (size[r]++ == 0) ++comps;
    largest = std::max(largest, size[r]);
  }
  g->components = comps;
  g->largest_component = largest;
}

namespace {

// n row indices: a uniform sample without replacement (a partial Fisher-Yates over the rows),
// whose first n_uniform are kept; the rest are the farthest points, in position space, of the
// pool the shuffle put next (each the candidate farthest from everything chosen so far).
std::vector<uint32_t> sample_rows(const sim::Dataset& data, uint32_t n, float spread_share, uint64_t seed) {
  const size_t rows = data.rows();
  const uint32_t n_spread = static_cast<uint32_t>(std::lround(static_cast<double>(spread_share) * n));
  const uint32_t n_uniform = n - n_spread;
  const size_t shuffled =
      n_spread == 0 ? n : std::min<size_t>(rows, static_cast<size_t>(n_uniform) + size_t{32} * n);
  std::vector<uint32_t> idx(rows);
  std::iota(idx.begin(), idx.end(), 0u);
  Pcg32 rng(seed, 0x9e3779b97f4a7c15ull);
  for (size_t i = 0; i < shuffled; ++i) {
    const uint32_t j = static_cast<uint32_t>(i) + rng.bounded(static_cast<uint32_t>(rows - i));
    std::swap(idx[i], idx[j]);
  }
  if (n_spread == 0) {
    idx.resize(n);
    return idx;
  }
  const uint32_t pos_dims = std::min(3u, data.observation_dim);
  auto dist2 = [&](uint32_t a, uint32_t b) {
    const float* pa = data.observation(a);
    const float* pb = data.observation(b);
    double d2 = 0;
    for (uint32_t d = 0; d < pos_dims; ++d) d2 += (static_cast<double>(pa[d]) - pb[d]) * (pa[d] - pb[d]);
    return d2;
  };
  // Pool = idx[n_uniform, shuffled); nearest[c] = squared distance of pool row c to the chosen.
  const size_t pool = shuffled - n_uniform;
  std::vector<double> nearest(pool, INFINITY);
  std::vector<uint32_t> chosen(idx.begin(), idx.begin() + n_uniform);
  for (uint32_t c : chosen) {
    for (size_t q = 0; q < pool; ++q) nearest[q] = std::min(nearest[q], dist2(c, idx[n_uniform + q]));
  }
  if (chosen.empty()) {  // share 1: the pool's first row starts the sequence
    chosen.push_back(idx[n_uniform]);
    for (size_t q = 0; q < pool; ++q) nearest[q] = dist2(chosen[0], idx[n_uniform + q]);
    nearest[0] = -1.0;
  }
  while (chosen.size() < n) {
    size_t best = 0;
    for (size_t q = 1; q < pool; ++q) {
      if (nearest[q] > nearest[best]) best = q;  // ties: the lowest pool index (deterministic)
    }
    const uint32_t row = idx[n_uniform + best];
    chosen.push_back(row);
    for (size_t q = 0; q < pool; ++q) nearest[q] = std::min(nearest[q], dist2(row, idx[n_uniform + q]));
    nearest[best] = -1.0;  // never again
  }
  return chosen;
}

}  // namespace

std::string build_graph(const sim::Dataset& data, const FloatNet& phi, const float* norm_min, const float* norm_max,
                        const GraphOptions& options, Graph* graph) {
  const uint32_t sd = data.observation_dim;
  const size_t rows = data.rows();
  if (phi.input_dim() != sd) return "build-graph: the TDR encoder's input does not match the dataset's state dim";
  if (options.vertices_n < 2 || options.vertices_n > rows) return "build-graph: N must be in [2, dataset rows]";
  if (options.knn_k < 1) return "build-graph: k must be >= 1";
  Graph g;
  g.state_dim = sd;
  g.embed_dim = phi.output_dim();
  g.knn_k = options.knn_k;
  const uint32_t n = options.vertices_n;
  if (!(options.spread_share >= 0.0f && options.spread_share <= 1.0f)) {
    return "build-graph: the spread share must be in [0, 1]";
  }
  const std::vector<uint32_t> idx = sample_rows(data, n, options.spread_share, options.seed);
  g.states.resize(static_cast<size_t>(n) * sd);
  std::vector<float> normalized(g.states.size());
  for (uint32_t i = 0; i < n; ++i) {
    const float* s = data.observation(idx[i]);
    for (uint32_t d = 0; d < sd; ++d) {
      g.states[static_cast<size_t>(i) * sd + d] = s[d];
      normalized[static_cast<size_t>(i) * sd + d] = 2.0f * (s[d] - norm_min[d]) / (norm_max[d] - norm_min[d]) - 1.0f;
    }
  }
  g.embeddings.resize(static_cast<size_t>(n) * g.embed_dim);
  phi.forward(normalized.data(), n, g.embeddings.data());
  const uint32_t k = std::min(options.knn_k, n - 1);
  std::vector<std::vector<Neighbor>> knn(n);
  std::vector<Neighbor> all(n);
  for (uint32_t i = 0; i < n; ++i) {
    const float* zi = g.embeddings.data() + static_cast<size_t>(i) * g.embed_dim;
    for (uint32_t j = 0; j < n; ++j) {
      const float* zj = g.embeddings.data() + static_cast<size_t>(j) * g.embed_dim;
      double d2 = 0;
      for (uint32_t c = 0; c < g.embed_dim; ++c) d2 += (static_cast<double>(zi[c]) - zj[c]) * (zi[c] - zj[c]);
      all[j] = {j == i ? INFINITY : static_cast<float>(std::sqrt(d2)), j, true};
    }
    std::partial_sort(all.begin(), all.begin() + k, all.end(), [](const Neighbor& a, const Neighbor& b) {
      return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
    });
    knn[i].assign(all.begin(), all.begin() + k);
  }
  uint32_t refused = 0;
  if (options.edge_allowed) {
    const float largest_alpha =
        options.auto_alpha ? std::max(options.alpha, kAlphaLadder[kAlphaLadderSize - 1]) : options.alpha;
    for (uint32_t i = 0; i < n; ++i) {
      for (Neighbor& nb : knn[i]) {
        if (nb.distance > largest_alpha) break;  // never an edge: not worth the check
        nb.allowed = options.edge_allowed(&g.states[static_cast<size_t>(i) * sd],
                                          &g.states[static_cast<size_t>(nb.index) * sd]);
        if (!nb.allowed) ++refused;
      }
    }
  }
  build_edges(knn, options.alpha, &g);
  if (options.auto_alpha) {
    for (uint32_t a = 0; a < kAlphaLadderSize && g.components > 1; ++a) {
      if (kAlphaLadder[a] <= options.alpha) continue;
      build_edges(knn, kAlphaLadder[a], &g);
    }
  }
  g.refused_pairs = refused;
  *graph = std::move(g);
  return "";
}

uint64_t graph_hash(const Graph& g) {
  uint64_t h = kFnv1a64Offset;
  h = fnv1a64(g.states.data(), g.states.size() * sizeof(float), h);
  h = fnv1a64(g.embeddings.data(), g.embeddings.size() * sizeof(float), h);
  h = fnv1a64(g.row_offsets.data(), g.row_offsets.size() * sizeof(uint32_t), h);
  h = fnv1a64(g.neighbors.data(), g.neighbors.size() * sizeof(uint32_t), h);
  h = fnv1a64(g.costs.data(), g.costs.size() * sizeof(float), h);
  return h;
}

}  // namespace xd::learn

#include <cstring>

#include "xd/host/atomic_file.h"
#include "xd/host/file_reader.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::learn {
namespace {
constexpr uint32_t kGraphFileMagic = fourcc("XDGR");
constexpr uint32_t kGraphFileSection = fourcc("GRPH");

void put32(std::vector<uint8_t>& b, const void* p, size_t count) {
  const uint8_t* s = static_cast<const uint8_t*>(p);
  b.insert(b.end(), s, s + 4 * count);  // host is little-endian (x86-64, ARM LE)
}
}  // namespace

std::string save_graph(const std::string& path, const Graph& g) {
  std::vector<uint8_t> b;
  const uint32_t header[6] = {g.vertex_count(), g.state_dim, g.embed_dim, static_cast<uint32_t>(g.neighbors.size()),
                              g.knn_k, 0};
  put32(b, header, 6);
  put32(b, &g.alpha, 1);
  put32(b, g.states.data(), g.states.size());
  put32(b, g.embeddings.data(), g.embeddings.size());
  put32(b, g.row_offsets.data(), g.row_offsets.size());
  put32(b, g.neighbors.data(), g.neighbors.size());
  put32(b, g.costs.data(), g.costs.size());
  const size_t len = b.size();
  std::vector<uint8_t> out(BlobWriter::required_bytes(&len, 1));
  BlobWriter w(MutableByteSpan(out.data(), out.size()), kGraphFileMagic, 1, 1);
  size_t total = 0;
  if (w.add_section(kGraphFileSection, b.data(), b.size()) != Status::kOk || w.finish(&total) != Status::kOk) {
    return "save_graph: blob writer failed";
  }
  const std::string write_error = host::write_file_atomically(path, out.data(), total);
  return write_error.empty() ? "" : "save_graph: " + write_error;
}

std::string load_graph(const std::string& path, Graph* out) {
  std::vector<uint8_t> bytes;
  const std::string read_error = host::read_whole_file(path, host::kMaxPackFileBytes, &bytes);
  if (!read_error.empty()) return read_error;
  BlobReader blob;
  ByteSpan s;
  if (blob.open(ByteSpan(bytes.data(), bytes.size()), kGraphFileMagic, 1) != Status::kOk ||
      blob.find(kGraphFileSection, &s) != Status::kOk) {
    return path + ": not a valid graph file";
  }
  ByteReader r(s);
  Graph g;
  const uint32_t v = r.u32();
  g.state_dim = r.u32();
  g.embed_dim = r.u32();
  const uint32_t e = r.u32();
  g.knn_k = r.u32();
  (void)r.u32();
  g.alpha = r.f32();
  const size_t need = 4ull * (static_cast<size_t>(v) * (g.state_dim + g.embed_dim) + v + 1 + 2ull * e);
  if (r.status() != Status::kOk || r.remaining() != need || v == 0) return path + ": graph file malformed";
  auto take = [&](auto& vec, size_t n) {
    vec.resize(n);
    const ByteSpan raw = r.bytes(4 * n);
    std::memcpy(vec.data(), raw.data(), 4 * n);
  };
  take(g.states, static_cast<size_t>(v) * g.state_dim);
  take(g.embeddings, static_cast<size_t>(v) * g.embed_dim);
  take(g.row_offsets, v + 1ull);
  take(g.neighbors, e);
  take(g.costs, e);
  count_components(&g);
  *out = std::move(g);
  return "";
}

}  // namespace xd::learn
