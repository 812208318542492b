// Fuzzes the text inputs of `xdtool survey`, `tour` and `mission` as they are parsed
// (tools/inspect/io/inputs.h). The first byte picks the input:
//   0  survey --pois count list       accepted: non-empty, each in 1..128, no repeats
//   1  tour --poi-list (2-byte count)  accepted: non-empty, each < count, no repeats
//   2  a pack's or dataset's env       accepted: "drone-bridge-s" + the seed's decimal
//   3  mission --vertices/--knn/rows   accepted: the k-NN graph over the remaining bytes as
//                                      positions builds a valid cost graph, K per vertex
//   4  a decimal field                 agrees with a plain digit-by-digit reference
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "xd/inspect/inputs.h"
#include "xd/inspect/iris.h"
#include "xd/planners/covering_tour.h"

namespace {

void require(bool ok) {
  if (!ok) __builtin_trap();
}

bool no_repeats(std::vector<uint32_t> v) {
  std::sort(v.begin(), v.end());
  return std::adjacent_find(v.begin(), v.end()) == v.end();
}

uint32_t u16_at(const uint8_t* p) { return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8; }

void knn_graph(const uint8_t* data, size_t size) {
  if (size < 5) return;
  // Small graphs (the k-NN build is quadratic): what matters is K against N and the rows.
  const uint64_t vertices = u16_at(data) % 96, knn = data[2] % 128, rows = u16_at(data + 3) % 112;
  std::string error;
  if (!xd::inspect::check_knn_graph_options(vertices, knn, rows, &error)) {
    require(!error.empty());
    return;
  }
  require(knn >= 1 && knn < vertices && vertices <= rows);
  // Positions from the remaining bytes (cycled; -8..7.9 m), duplicates included.
  std::vector<float> xyz(vertices * 3);
  for (size_t i = 0; i < xyz.size(); ++i) {
    xyz[i] = size > 5 ? static_cast<float>(static_cast<int8_t>(data[5 + i % (size - 5)])) / 16.0f : 0.0f;
  }
  const std::vector<xd::inspect::KnnCandidate> c =
      xd::inspect::knn_candidates(xyz.data(), static_cast<uint32_t>(vertices), static_cast<uint32_t>(knn));
  require(c.size() == vertices * knn);
  std::vector<xd::inspect::UndirectedEdge> edges;
  for (const xd::inspect::KnnCandidate& k : c) {
    require(k.from < vertices && k.to < vertices && k.from != k.to && k.distance_m >= 0.0f);
    if (k.distance_m > 0.0f) edges.push_back({std::min(k.from, k.to), std::max(k.from, k.to), k.distance_m});
  }
  xd::inspect::IrisInstance inst;
  inst.vertex_count = static_cast<uint32_t>(vertices);
  xd::inspect::build_csr(inst.vertex_count, edges, &inst.row_offsets, &inst.neighbors, &inst.costs);
  require(xd::planners::validate_cost_graph(inst.graph()) == xd::Status::kOk);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<uint32_t> ids;
  std::string error;
  switch (data[0] % 5) {
    case 0:
      if (xd::inspect::parse_count_list(rest, 1, 128, &ids, &error)) {
        require(!ids.empty() && no_repeats(ids));
        for (uint32_t n : ids) require(n >= 1 && n <= 128);
      } else {
        require(!error.empty());
      }
      break;
    case 1: {
      if (rest.size() < 2) break;
      const uint32_t count = u16_at(reinterpret_cast<const uint8_t*>(rest.data()));
      if (xd::inspect::parse_poi_id_list(rest.substr(2), count, &ids, &error)) {
        require(!ids.empty() && ids.size() <= count && no_repeats(ids));
        for (uint32_t id : ids) require(id < count);
      } else {
        require(!error.empty());
      }
      break;
    }
    case 2: {
      uint64_t seed = 0;
      if (xd::inspect::bridge_seed_of_env(rest, &seed)) {
        require(rest.substr(0, 14) == "drone-bridge-s" && rest.size() > 14);
      }
      break;
    }
    case 3: knn_graph(data + 1, size - 1); break;
    default: {
      uint64_t got = 0;
      const bool ok = xd::inspect::parse_decimal(rest, 0, UINT64_MAX, &got);
      // Reference: digits only, overflow detected in 128 bits.
      bool ref_ok = !rest.empty();
      unsigned __int128 v = 0;
      for (char ch : rest) {
        if (ch < '0' || ch > '9') ref_ok = false;
        if (ref_ok) v = v * 10 + static_cast<unsigned>(ch - '0');
        if (v > UINT64_MAX) ref_ok = false;
      }
      require(ok == ref_ok && (!ok || got == static_cast<uint64_t>(v)));
      break;
    }
  }
  return 0;
}
