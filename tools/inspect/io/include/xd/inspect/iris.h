// IRIS instance files, the benchmark format of the IRIS and Graph-IP inspection planners
// (facts section F), and POI selection on them. Host-only (allocates).
//   PREFIX_vertex: "id f1 f2 poi poi ..." one vertex a line (f1, f2: IRIS timing fields, ignored)
//   PREFIX_edge:   "v1 v2 ... weight"     one undirected edge a line; the weight is the last field
//   PREFIX_conf:   "id c1 c2 ..."         a configuration per vertex (optional file)
// Vertex ids must be 0 .. n-1, each once. Self-loops are dropped; parallel edges are kept.
// Fields are separated by spaces or tabs; ids and POI ids are decimal (inputs.h).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <string_view>
#include <vector>

#include "xd/planners/covering_tour.h"
#include "xd/rtcore/status.h"

namespace xd::inspect {

struct IrisInstance {
  uint32_t vertex_count = 0;
  uint32_t poi_count = 0;                        // 1 + the largest POI id seen (0 when none)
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
void build_csr(uint32_t vertex_count, const std::vector<UndirectedEdge>& edges,
               std::vector<uint32_t>* row_offsets, std::vector<uint32_t>* neighbors,
               std::vector<float>* costs);

// Limits of one instance (documented in docs/inspection.md): each file at most
// kMaxIrisFileBytes, at most kMaxIrisVertices vertices, POI ids below kMaxIrisPoiIds, and the
// edge weights' sum (both directions) at most planners::kMaxCostSum, so that no path or tour
// sum of the solvers can overflow float.
constexpr size_t kMaxIrisFileBytes = size_t{256} << 20;
constexpr uint32_t kMaxIrisVertices = 1u << 22;
constexpr uint32_t kMaxIrisPoiIds = 1u << 24;

// The three files' text (conf_text null: no conf file). Errors: kCorrupt (a malformed line,
// an id out of range or repeated, a negative, non-finite or too large weight, a limit above);
// *error names the file (`name`_vertex ...) and line.
Status parse_iris(std::string_view vertex_text, std::string_view edge_text, const std::string_view* conf_text,
                  const std::string& name, IrisInstance* out, std::string* error);

// Reads PREFIX_vertex, PREFIX_edge and PREFIX_conf (optional: absent is no conf) through the
// bounded host file reader: a FIFO, a device or a directory is refused without blocking, a
// file over kMaxIrisFileBytes without reading it. Errors: kIoError (a missing, unreadable,
// non-regular or too large file), then parse_iris's.
Status read_iris(const std::string& prefix, IrisInstance* out, std::string* error);

// The files' text (conf only when every vertex has one). Each edge once (u < v).
struct IrisText {
  std::string vertex, edge, conf;
  bool has_conf = false;
};
IrisText format_iris(const IrisInstance& instance);
// Writes the files atomically (output_file.h); kIoError with *error on failure.
Status write_iris(const std::string& prefix, const IrisInstance& instance, std::string* error);

// Viewpoint groups of selected POIs: group k holds the vertices that see pois[k], ascending
// (empty for an id >= poi_count; a repeated id gets the same members again).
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
