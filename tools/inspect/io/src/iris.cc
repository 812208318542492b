// IRIS instance reading and writing.
#include "xd/inspect/iris.h"

#include <errno.h>
#include <math.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "xd/host/file_reader.h"
#include "xd/inspect/inputs.h"
#include "xd/inspect/output_file.h"
#include "xd/rtcore/random.h"

namespace xd::inspect {
namespace {

Status corrupt(const std::string& file, size_t line, const std::string& what, std::string* error) {
  if (error != nullptr) *error = file + ":" + std::to_string(line) + ": " + what;
  return Status::kCorrupt;
}

// The lines of a text, each split into fields at spaces and tabs; a line without fields is
// skipped. Views into the text, no copies.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // False at the end; else *fields holds the next non-empty line's fields, *line its number.
  bool next(std::vector<std::string_view>* fields, size_t* line) {
    while (pos_ < text_.size()) {
      size_t end = text_.find('\n', pos_);
      if (end == std::string_view::npos) end = text_.size();
      const std::string_view row = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++line_;
      fields->clear();
      for (size_t i = 0; i < row.size();) {
        if (row[i] == ' ' || row[i] == '\t' || row[i] == '\r') {
          ++i;
          continue;
        }
        size_t j = i;
        while (j < row.size() && row[j] != ' ' && row[j] != '\t' && row[j] != '\r') ++j;
        fields->push_back(row.substr(i, j - i));
        i = j;
      }
      if (!fields->empty()) {
        *line = line_;
        return true;
      }
    }
    return false;
  }

 private:
  std::string_view text_;
  size_t pos_ = 0, line_ = 0;
};

bool parse_id(std::string_view token, uint64_t limit, uint32_t* out) {
  uint64_t v = 0;
  if (limit == 0 || !parse_decimal(token, 0, limit - 1, &v)) return false;
  *out = static_cast<uint32_t>(v);
  return true;
}

// A finite float (strtof's syntax, the whole field); false for anything else.
bool parse_float(std::string_view token, float* out) {
  char buf[64];
  if (token.empty() || token.size() >= sizeof buf) return false;
  std::copy(token.begin(), token.end(), buf);
  buf[token.size()] = '\0';
  char* end = nullptr;
  const float x = std::strtof(buf, &end);
  if (end != buf + token.size() || !std::isfinite(x)) return false;
  *out = x;
  return true;
}

// The file's bytes as text, without a copy (a file may be hundreds of MB).
std::string_view as_text(const std::vector<uint8_t>& bytes) {
  return std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

}  // namespace

planners::CostGraph IrisInstance::graph() const {
  return planners::CostGraph{vertex_count, Span<const uint32_t>(row_offsets.data(), row_offsets.size()),
                             Span<const uint32_t>(neighbors.data(), neighbors.size()),
                             Span<const float>(costs.data(), costs.size()), Span<const uint8_t>()};
}

void build_csr(uint32_t vertex_count, const std::vector<UndirectedEdge>& edges,
               std::vector<uint32_t>* row_offsets, std::vector<uint32_t>* neighbors,
               std::vector<float>* costs) {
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

Status parse_iris(std::string_view vertex_text, std::string_view edge_text, const std::string_view* conf_text,
                  const std::string& name, IrisInstance* out, std::string* error) {
  IrisInstance inst;
  const std::string vfile = name + "_vertex", efile = name + "_edge", cfile = name + "_conf";
  std::vector<std::string_view> t;
  size_t n = 0;
  // Pass 1: the vertex count (ids are checked against it in pass 2).
  uint64_t rows = 0;
  for (LineReader lines(vertex_text); lines.next(&t, &n);) {
    if (++rows > kMaxIrisVertices) {
      return corrupt(vfile, n, "more than " + std::to_string(kMaxIrisVertices) + " vertices", error);
    }
  }
  if (rows == 0) return corrupt(vfile, 0, "no vertices", error);
  inst.vertex_count = static_cast<uint32_t>(rows);
  inst.vertex_pois.resize(inst.vertex_count);
  std::vector<uint8_t> seen(inst.vertex_count, 0);
  for (LineReader lines(vertex_text); lines.next(&t, &n);) {
    uint32_t id = 0;
    if (t.size() < 3) return corrupt(vfile, n, "a vertex line needs an id and two fields", error);
    if (!parse_id(t[0], inst.vertex_count, &id) || seen[id]) {
      return corrupt(vfile, n, "vertex id not in 0..n-1 or repeated", error);
    }
    seen[id] = 1;
    std::vector<uint32_t>& pois = inst.vertex_pois[id];
    for (size_t k = 3; k < t.size(); ++k) {
      uint32_t poi = 0;
      if (!parse_id(t[k], kMaxIrisPoiIds, &poi)) return corrupt(vfile, n, "bad POI id", error);
      pois.push_back(poi);
      inst.poi_count = std::max(inst.poi_count, poi + 1);
    }
    std::sort(pois.begin(), pois.end());
    pois.erase(std::unique(pois.begin(), pois.end()), pois.end());
  }
  std::vector<UndirectedEdge> edges;
  double cost_sum = 0.0;  // both directions, as the CSR stores them
  for (LineReader lines(edge_text); lines.next(&t, &n);) {
    UndirectedEdge e{};
    if (t.size() < 3 || !parse_id(t[0], inst.vertex_count, &e.u) ||
        !parse_id(t[1], inst.vertex_count, &e.v)) {
      return corrupt(efile, n, "an edge line needs two vertex ids in range and a weight", error);
    }
    if (!parse_float(t.back(), &e.weight) || e.weight < 0.0f)
      return corrupt(efile, n, "bad edge weight", error);
    if (e.u == e.v) continue;
    cost_sum += 2.0 * static_cast<double>(e.weight);
    if (cost_sum > planners::kMaxCostSum) {
      char what[160];
      std::snprintf(what, sizeof what,
                    "the edge weights sum to more than %g (both directions), the tour solvers' limit",
                    planners::kMaxCostSum);
      return corrupt(efile, n, what, error);
    }
    if (edges.size() >= (size_t{1} << 31) - 1) return corrupt(efile, n, "too many edges", error);
    edges.push_back(e);
  }
  build_csr(inst.vertex_count, edges, &inst.row_offsets, &inst.neighbors, &inst.costs);
  if (conf_text != nullptr) {
    inst.conf.resize(inst.vertex_count);
    for (LineReader lines(*conf_text); lines.next(&t, &n);) {
      uint32_t id = 0;
      if (!parse_id(t[0], inst.vertex_count, &id)) return corrupt(cfile, n, "vertex id out of range", error);
      inst.conf[id].clear();
      for (size_t k = 1; k < t.size(); ++k) {
        float x = 0.0f;
        if (!parse_float(t[k], &x)) return corrupt(cfile, n, "bad configuration value", error);
        inst.conf[id].push_back(x);
      }
    }
  }
  *out = std::move(inst);
  return Status::kOk;
}

Status read_iris(const std::string& prefix, IrisInstance* out, std::string* error) {
  const std::string vfile = prefix + "_vertex", efile = prefix + "_edge", cfile = prefix + "_conf";
  std::vector<uint8_t> vbytes, ebytes, cbytes;
  std::string why = host::read_whole_file(vfile, kMaxIrisFileBytes, &vbytes);
  if (why.empty()) why = host::read_whole_file(efile, kMaxIrisFileBytes, &ebytes);
  // The conf file is optional: absent is fine, anything else goes through the reader's checks.
  struct stat st;
  const bool has_conf = stat(cfile.c_str(), &st) == 0 || errno != ENOENT;
  if (why.empty() && has_conf) why = host::read_whole_file(cfile, kMaxIrisFileBytes, &cbytes);
  if (!why.empty()) {
    if (error != nullptr) *error = why;
    return Status::kIoError;
  }
  const std::string_view conf_view = as_text(cbytes);
  return parse_iris(as_text(vbytes), as_text(ebytes), has_conf ? &conf_view : nullptr, prefix, out, error);
}

IrisText format_iris(const IrisInstance& inst) {
  IrisText text;
  text.has_conf = !inst.conf.empty() &&
                  std::all_of(inst.conf.begin(), inst.conf.end(), [](const auto& c) { return !c.empty(); });
  char buf[64];
  for (uint32_t i = 0; i < inst.vertex_count; ++i) {
    text.vertex += std::to_string(i) + " 0 0";
    for (uint32_t p : inst.vertex_pois[i]) text.vertex += " " + std::to_string(p);
    text.vertex += "\n";
    for (uint32_t k = inst.row_offsets[i]; k < inst.row_offsets[i + 1]; ++k) {
      if (i >= inst.neighbors[k]) continue;
      std::snprintf(buf, sizeof buf, "%u %u 1 1 0 0 %.9g\n", i, inst.neighbors[k],
                    static_cast<double>(inst.costs[k]));
      text.edge += buf;
    }
    if (text.has_conf) {
      text.conf += std::to_string(i);
      for (float x : inst.conf[i]) {
        std::snprintf(buf, sizeof buf, " %.7g", static_cast<double>(x));
        text.conf += buf;
      }
      text.conf += "\n";
    }
  }
  return text;
}

Status write_iris(const std::string& prefix, const IrisInstance& inst, std::string* error) {
  const IrisText text = format_iris(inst);
  std::string why;
  if (!write_file_atomically(prefix + "_vertex", text.vertex.data(), text.vertex.size(), &why) ||
      !write_file_atomically(prefix + "_edge", text.edge.data(), text.edge.size(), &why) ||
      (text.has_conf && !write_file_atomically(prefix + "_conf", text.conf.data(), text.conf.size(), &why))) {
    if (error != nullptr) *error = why;
    return Status::kIoError;
  }
  return Status::kOk;
}

planners::VertexGroups GroupSet::view() const {
  return planners::VertexGroups{static_cast<uint32_t>(poi_ids.size()),
                                Span<const uint32_t>(offsets.data(), offsets.size()),
                                Span<const uint32_t>(members.data(), members.size())};
}

GroupSet groups_for_pois(const IrisInstance& inst, const std::vector<uint32_t>& pois) {
  GroupSet set;
  set.poi_ids = pois;
  // One member list per distinct selected POI; a repeated id shares its list.
  std::vector<int32_t> list_of(inst.poi_count, -1);
  std::vector<std::vector<uint32_t>> lists;
  for (uint32_t p : pois) {
    if (p < inst.poi_count && list_of[p] < 0) {
      list_of[p] = static_cast<int32_t>(lists.size());
      lists.emplace_back();
    }
  }
  for (uint32_t v = 0; v < inst.vertex_count; ++v) {
    for (uint32_t p : inst.vertex_pois[v]) {
      if (p < inst.poi_count && list_of[p] >= 0) lists[list_of[p]].push_back(v);  // v ascending: sorted
    }
  }
  set.offsets.push_back(0);
  for (uint32_t p : pois) {
    if (p < inst.poi_count) {
      const std::vector<uint32_t>& l = lists[list_of[p]];
      set.members.insert(set.members.end(), l.begin(), l.end());
    }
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
