// IRIS instance files, the benchmark format of the IRIS and Graph-IP inspection planners
// (facts section F), and POI selection on them. Host-only (allocates).
//   PREFIX_vertex: "id f1 f2 poi poi ..." one vertex a line (f1, f2: IRIS timing fields, ignored)
//   PREFIX_edge:   "v1 v2 ... weight"     one undirected edge a line; the weight is the last field
//   PREFIX_conf:   "id c1 c2 ..."         a configuration per vertex (optional file)
// Vertex ids must be 0 .. n-1, each once. Self-loops are dropped; parallel edges are kept.
#pragma once
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/planners/covering_tour.h"
#include "xd/rtcore/status.h"

namespace xd::inspect {

struct IrisInstance {
  uint32_t vertex_count = 0;
  uint32_t poi_count = 0;  // 1 + the largest POI id seen (0 when none)
  std::vector<uint32_t> row_offsets, neighbors;  // CSR, both directions
  std::vector<float> costs;
  std::vector<std::vector<uint32_t>> vertex_pois;  // per vertex, the POIs it sees
  std::vector<std::vector<float>> conf;            // per vertex; empty without a conf file

  planners::CostGraph graph() const;
  size_t undirected_edge_count() const { return neighbors.size() / 2; }
};

struct UndirectedEdge {
  uint32_t u, v;
  float weight;
};

// Builds the CSR of an undirected edge list (both directions, sorted by source then input order).
void build_csr(uint32_t vertex_count, const std::vector<UndirectedEdge>& edges, std::vector<uint32_t>* row_offsets,
               std::vector<uint32_t>* neighbors, std::vector<float>* costs);

// Errors: kIoError (a missing vertex or edge file), kCorrupt (a malformed line, an id out of
// range, a negative or non-finite weight); *error names the file and line.
Status read_iris(const std::string& prefix, IrisInstance* out, std::string* error);
// Writes the three files (conf only when every vertex has one). Each edge once (u < v).
Status write_iris(const std::string& prefix, const IrisInstance& instance, std::string* error);

// Viewpoint groups of selected POIs: group k holds the vertices that see pois[k], ascending.
struct GroupSet {
  std::vector<uint32_t> poi_ids;
  std::vector<uint32_t> offsets, members;
  planners::VertexGroups view() const;
};
GroupSet groups_for_pois(const IrisInstance& instance, const std::vector<uint32_t>& pois);
// All POIs 0 .. poi_count-1, or a seeded random subset of n of them (ascending ids).
std::vector<uint32_t> all_pois(const IrisInstance& instance);
std::vector<uint32_t> random_pois(const IrisInstance& instance, uint32_t n, uint64_t seed);

}  // namespace xd::inspect
