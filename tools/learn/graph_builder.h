// The connectivity graph of XDiffuser's Algorithm 1, built on the host: N dataset states
// sampled uniformly (deterministic Pcg32 seed), or a share of them by farthest-point sampling
// in position space (spread_share), embedded by the TDR encoder, each joined to
// its k nearest neighbours in TDR space when their distance is <= alpha; undirected (an edge
// kept from either side is stored in both directions), cost = TDR distance. The maze map is
// never used. Host only (allocates); brute-force kNN, O(N^2 d).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "float_net.h"
#include "xd/sim/dataset.h"

namespace xd::learn {

struct GraphOptions {
  uint32_t vertices_n = 2000;
  uint32_t knn_k = 30;
  float alpha = 8.0f;      // TDR units (~ env steps for short distances, GAS's H_TD)
  bool auto_alpha = true;  // raise alpha over kAlphaLadder until the graph is connected
  uint64_t seed = 1;
  // Share of the N vertices chosen by farthest-point sampling over positions (the first
  // min(3, D) state dims: x, y for the maze, p for the drone), after (1 - share) N uniform ones.
  // Uniform sampling follows the data's density; the farthest points fill the places the data
  // rarely visits (close to a structure, where an inspection needs viewpoints). Candidates: a
  // uniform pool of min(rows, 32 N) rows, so the cost is O(32 N^2) position distances.
  float spread_share = 0.0f;
  // An optional host-side check of a candidate edge between two raw states (both directions use
  // the same answer): false refuses the pair at every alpha, so the ladder only adds edges that
  // pass. The car packs' offline map-aware check (docs/car.md); empty: every pair may be joined.
  std::function<bool(const float* state_a, const float* state_b)> edge_allowed;
};

// The values auto alpha tries, in order, starting at the first >= GraphOptions::alpha.
extern const float kAlphaLadder[];
extern const uint32_t kAlphaLadderSize;

struct Graph {
  uint32_t state_dim = 0, embed_dim = 0;
  std::vector<float> states;      // V x state_dim, raw
  std::vector<float> embeddings;  // V x embed_dim
  std::vector<uint32_t> row_offsets, neighbors;
  std::vector<float> costs;
  float alpha = 0.0f;
  uint32_t knn_k = 0;
  // Connectivity report.
  uint32_t components = 0;
  uint32_t largest_component = 0;
  uint32_t refused_pairs = 0;  // kNN pairs GraphOptions::edge_allowed refused (not stored in files)
  uint32_t vertex_count() const { return static_cast<uint32_t>(row_offsets.empty() ? 0 : row_offsets.size() - 1); }
  double largest_share() const { return vertex_count() ? static_cast<double>(largest_component) / vertex_count() : 0; }
};

// norm_min/norm_max: the dataset normalizer (phi reads normalised states).
std::string build_graph(const sim::Dataset& data, const FloatNet& phi, const float* norm_min, const float* norm_max,
                        const GraphOptions& options, Graph* graph);

// Components of the CSR graph (union-find): count and size of the largest.
void count_components(Graph* graph);

// FNV-1a 64 of all graph arrays (determinism checks).
uint64_t graph_hash(const Graph& graph);

}  // namespace xd::learn

namespace xd::learn {
// Graph files ('XDGR' blob) between `build-graph` and `export`. "" or an error message.
std::string save_graph(const std::string& path, const Graph& graph);
std::string load_graph(const std::string& path, Graph* graph);
}  // namespace xd::learn
