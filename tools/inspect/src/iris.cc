// IRIS instance reading and writing.
#include "xd/inspect/iris.h"

#include <math.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "xd/rtcore/random.h"

namespace xd::inspect {
namespace {

Status corrupt(const std::string& file, size_t line, const char* what, std::string* error) {
  if (error != nullptr) *error = file + ":" + std::to_string(line) + ": " + what;
  return Status::kCorrupt;
}

bool parse_id(const std::string& token, uint64_t limit, uint32_t* out) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(token.c_str(), &end, 10);
  if (token.empty() || *end != '\0' || token[0] == '-' || v >= limit) return false;
  *out = static_cast<uint32_t>(v);
  return true;
}

std::vector<std::string> tokens_of(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

}  // namespace

planners::CostGraph IrisInstance::graph() const {
  return planners::CostGraph{vertex_count, Span<const uint32_t>(row_offsets.data(), row_offsets.size()),
                             Span<const uint32_t>(neighbors.data(), neighbors.size()),
                             Span<const float>(costs.data(), costs.size())};
}

void build_csr(uint32_t vertex_count, const std::vector<UndirectedEdge>& edges, std::vector<uint32_t>* row_offsets,
               std::vector<uint32_t>* neighbors, std::vector<float>* costs) {
  row_offsets->assign(vertex_count + 1, 0);
  for (const UndirectedEdge& e : edges) {
    ++(*row_offsets)[e.u + 1];
    ++(*row_offsets)[e.v + 1];
  }
  for (uint32_t v = 0; v < vertex_count; ++v) (*row_offsets)[v + 1] += (*row_offsets)[v];
  neighbors->assign(row_offsets->back(), 0);
  costs->assign(row_offsets->back(), 0.0f);
  std::vector<uint32_t> cursor(row_offsets->begin(), row_offsets->end() - 1);
  for (const UndirectedEdge& e : edges) {
    (*neighbors)[cursor[e.u]] = e.v;
    (*costs)[cursor[e.u]++] = e.weight;
    (*neighbors)[cursor[e.v]] = e.u;
    (*costs)[cursor[e.v]++] = e.weight;
  }
}

Status read_iris(const std::string& prefix, IrisInstance* out, std::string* error) {
  IrisInstance inst;
  const std::string vfile = prefix + "_vertex", efile = prefix + "_edge", cfile = prefix + "_conf";
  std::ifstream vin(vfile), ein(efile);
  if (!vin || !ein) {
    if (error != nullptr) *error = "cannot open " + (!vin ? vfile : efile);
    return Status::kIoError;
  }
  std::vector<std::vector<std::string>> rows;
  std::string line;
  for (size_t n = 1; std::getline(vin, line); ++n) {
    std::vector<std::string> t = tokens_of(line);
    if (t.empty()) continue;
    if (t.size() < 3) return corrupt(vfile, n, "a vertex line needs an id and two fields", error);
    rows.push_back(std::move(t));
  }
  if (rows.empty() || rows.size() > (1u << 26)) return corrupt(vfile, 0, "no vertices (or too many)", error);
  inst.vertex_count = static_cast<uint32_t>(rows.size());
  inst.vertex_pois.resize(inst.vertex_count);
  std::vector<uint8_t> seen(inst.vertex_count, 0);
  for (size_t r = 0; r < rows.size(); ++r) {
    uint32_t id = 0;
    if (!parse_id(rows[r][0], inst.vertex_count, &id) || seen[id]) {
      return corrupt(vfile, r + 1, "vertex id not in 0..n-1 or repeated", error);
    }
    seen[id] = 1;
    for (size_t k = 3; k < rows[r].size(); ++k) {
      uint32_t poi = 0;
      if (!parse_id(rows[r][k], 1u << 24, &poi)) return corrupt(vfile, r + 1, "bad POI id", error);
      inst.vertex_pois[id].push_back(poi);
      inst.poi_count = std::max(inst.poi_count, poi + 1);
    }
    std::sort(inst.vertex_pois[id].begin(), inst.vertex_pois[id].end());
    inst.vertex_pois[id].erase(std::unique(inst.vertex_pois[id].begin(), inst.vertex_pois[id].end()),
                               inst.vertex_pois[id].end());
  }
  std::vector<UndirectedEdge> edges;
  for (size_t n = 1; std::getline(ein, line); ++n) {
    const std::vector<std::string> t = tokens_of(line);
    if (t.empty()) continue;
    UndirectedEdge e{};
    char* end = nullptr;
    if (t.size() < 3 || !parse_id(t[0], inst.vertex_count, &e.u) || !parse_id(t[1], inst.vertex_count, &e.v)) {
      return corrupt(efile, n, "an edge line needs two vertex ids in range and a weight", error);
    }
    e.weight = std::strtof(t.back().c_str(), &end);
    if (*end != '\0' || !(e.weight >= 0.0f && e.weight < INFINITY)) return corrupt(efile, n, "bad edge weight", error);
    if (e.u != e.v) edges.push_back(e);
  }
  build_csr(inst.vertex_count, edges, &inst.row_offsets, &inst.neighbors, &inst.costs);
  std::ifstream cin(cfile);
  if (cin) {
    inst.conf.resize(inst.vertex_count);
    for (size_t n = 1; std::getline(cin, line); ++n) {
      const std::vector<std::string> t = tokens_of(line);
      if (t.empty()) continue;
      uint32_t id = 0;
      if (!parse_id(t[0], inst.vertex_count, &id)) return corrupt(cfile, n, "vertex id out of range", error);
      inst.conf[id].clear();
      for (size_t k = 1; k < t.size(); ++k) {
        char* end = nullptr;
        const float x = std::strtof(t[k].c_str(), &end);
        if (*end != '\0' || !isfinite(x)) return corrupt(cfile, n, "bad configuration value", error);
        inst.conf[id].push_back(x);
      }
    }
  }
  *out = std::move(inst);
  return Status::kOk;
}

Status write_iris(const std::string& prefix, const IrisInstance& inst, std::string* error) {
  FILE* v = std::fopen((prefix + "_vertex").c_str(), "w");
  FILE* e = std::fopen((prefix + "_edge").c_str(), "w");
  const bool with_conf = !inst.conf.empty() &&
                         std::all_of(inst.conf.begin(), inst.conf.end(), [](const auto& c) { return !c.empty(); });
  FILE* c = with_conf ? std::fopen((prefix + "_conf").c_str(), "w") : nullptr;
  if (v == nullptr || e == nullptr || (with_conf && c == nullptr)) {
    for (FILE* f : {v, e, c}) {
      if (f != nullptr) std::fclose(f);
    }
    if (error != nullptr) *error = "cannot write " + prefix + "_{vertex,edge,conf}";
    return Status::kIoError;
  }
  for (uint32_t i = 0; i < inst.vertex_count; ++i) {
    std::fprintf(v, "%u 0 0", i);
    for (uint32_t p : inst.vertex_pois[i]) std::fprintf(v, " %u", p);
    std::fprintf(v, "\n");
    for (uint32_t k = inst.row_offsets[i]; k < inst.row_offsets[i + 1]; ++k) {
      if (i < inst.neighbors[k]) std::fprintf(e, "%u %u 1 1 0 0 %.9g\n", i, inst.neighbors[k], inst.costs[k]);
    }
    if (with_conf) {
      std::fprintf(c, "%u", i);
      for (float x : inst.conf[i]) std::fprintf(c, " %.7g", x);
      std::fprintf(c, "\n");
    }
  }
  bool ok = std::fclose(v) == 0;
  ok = std::fclose(e) == 0 && ok;
  if (c != nullptr) ok = std::fclose(c) == 0 && ok;
  if (!ok && error != nullptr) *error = "write failed for " + prefix;
  return ok ? Status::kOk : Status::kIoError;
}

planners::VertexGroups GroupSet::view() const {
  return planners::VertexGroups{static_cast<uint32_t>(poi_ids.size()), Span<const uint32_t>(offsets.data(), offsets.size()),
                                Span<const uint32_t>(members.data(), members.size())};
}

GroupSet groups_for_pois(const IrisInstance& inst, const std::vector<uint32_t>& pois) {
  GroupSet set;
  set.poi_ids = pois;
  std::vector<int32_t> index_of(inst.poi_count, -1);
  for (size_t k = 0; k < pois.size(); ++k) {
    if (pois[k] < inst.poi_count) index_of[pois[k]] = static_cast<int32_t>(k);
  }
  std::vector<std::vector<uint32_t>> lists(pois.size());
  for (uint32_t v = 0; v < inst.vertex_count; ++v) {
    for (uint32_t p : inst.vertex_pois[v]) {
      if (index_of[p] >= 0) lists[index_of[p]].push_back(v);  // v ascending: lists stay sorted
    }
  }
  set.offsets.push_back(0);
  for (const auto& l : lists) {
    set.members.insert(set.members.end(), l.begin(), l.end());
    set.offsets.push_back(static_cast<uint32_t>(set.members.size()));
  }
  return set;
}

std::vector<uint32_t> all_pois(const IrisInstance& inst) {
  std::vector<uint32_t> out(inst.poi_count);
  for (uint32_t p = 0; p < inst.poi_count; ++p) out[p] = p;
  return out;
}

std::vector<uint32_t> random_pois(const IrisInstance& inst, uint32_t n, uint64_t seed) {
  std::vector<uint32_t> ids = all_pois(inst);
  Pcg32 rng(seed, 0x1715);
  // Partial Fisher-Yates: the first n entries become a uniform random subset.
  for (uint32_t k = 0; k < n && k < ids.size(); ++k) {
    std::swap(ids[k], ids[k + rng.bounded(static_cast<uint32_t>(ids.size()) - k)]);
  }
  ids.resize(std::min<size_t>(n, ids.size()));
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace xd::inspect
