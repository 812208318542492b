#include "xd/inspect/inputs.h"

#include <math.h>

#include <algorithm>
#include <unordered_map>
#include <utility>

namespace xd::inspect {
namespace {

std::string quoted(std::string_view text) {
  std::string out = "'";
  for (char c : text.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  return out + (text.size() > 40 ? "...'" : "'");
}

}  // namespace

bool parse_decimal(std::string_view text, uint64_t lo, uint64_t hi, uint64_t* out) {
  if (text.empty()) return false;
  uint64_t value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    const uint64_t digit = static_cast<uint64_t>(c - '0');
    if (value > (UINT64_MAX - digit) / 10) return false;
    value = value * 10 + digit;
  }
  if (value < lo || value > hi) return false;
  *out = value;
  return true;
}

bool parse_count_list(std::string_view text, uint32_t lo, uint32_t hi, std::vector<uint32_t>* out,
                      std::string* error) {
  out->clear();
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  if (text.empty()) {
    *error = "an empty list (give counts in " + range + ", e.g. 4,8)";
    return false;
  }
  for (size_t begin = 0;;) {
    const size_t comma = text.find(',', begin);
    const std::string_view item = text.substr(begin, comma == std::string_view::npos ? comma : comma - begin);
    uint64_t v = 0;
    if (!parse_decimal(item, lo, hi, &v)) {
      *error =
          item.empty() ? "an empty item in " + quoted(text) : quoted(item) + " is not a count in " + range;
      return false;
    }
    if (std::find(out->begin(), out->end(), v) != out->end()) {
      *error = std::to_string(v) + " is listed twice";
      return false;
    }
    out->push_back(static_cast<uint32_t>(v));
    if (comma == std::string_view::npos) return true;
    begin = comma + 1;
  }
}

bool parse_poi_id_list(std::string_view text, uint32_t poi_count, std::vector<uint32_t>* out,
                       std::string* error) {
  out->clear();
  std::unordered_map<uint32_t, size_t> line_of;
  size_t line = 1;
  for (size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
      ++i;
      continue;
    }
    size_t end = i;
    while (end < text.size() && text[end] != ' ' && text[end] != '\t' && text[end] != '\r' &&
           text[end] != '\n')
      ++end;
    const std::string_view token = text.substr(i, end - i);
    uint64_t id = 0;
    if (poi_count == 0 || !parse_decimal(token, 0, poi_count - 1, &id)) {
      *error = "line " + std::to_string(line) + ": " + quoted(token) +
               " is not a POI id of this instance (0.." +
               (poi_count == 0 ? std::string("none") : std::to_string(poi_count - 1)) + ")";
      return false;
    }
    const auto [it, inserted] = line_of.emplace(static_cast<uint32_t>(id), line);
    if (!inserted) {
      *error = "line " + std::to_string(line) + ": POI " + std::to_string(id) +
               " is already listed on line " + std::to_string(it->second) + " (list each POI once)";
      return false;
    }
    out->push_back(static_cast<uint32_t>(id));
    i = end;
  }
  if (out->empty()) {
    *error = "no POI ids";
    return false;
  }
  return true;
}

bool bridge_seed_of_env(std::string_view env, uint64_t* seed) {
  constexpr std::string_view kPrefix = "drone-bridge-s";
  return env.substr(0, kPrefix.size()) == kPrefix &&
         parse_decimal(env.substr(kPrefix.size()), 0, UINT64_MAX, seed);
}

bool check_knn_graph_options(uint64_t vertices, uint64_t knn, uint64_t rows, std::string* error) {
  if (vertices < 2 || vertices > (uint64_t{1} << 26)) {
    *error = "--vertices " + std::to_string(vertices) + " is not in 2..67108864";
    return false;
  }
  if (knn < 1 || knn >= vertices) {
    *error = "--knn " + std::to_string(knn) + " needs 1 <= K < --vertices " + std::to_string(vertices) +
             " (each vertex's neighbours are the other vertices)";
    return false;
  }
  if (rows < vertices) {
    *error = "--vertices " + std::to_string(vertices) + " is more than the dataset's " +
             std::to_string(rows) + " rows";
    return false;
  }
  return true;
}

std::vector<KnnCandidate> knn_candidates(const float* xyz, uint32_t n, uint32_t knn) {
  std::vector<KnnCandidate> out;
  if (knn == 0 || knn >= n) return out;
  out.reserve(size_t{n} * knn);
  std::vector<std::pair<float, uint32_t>> d(n - 1);
  for (uint32_t v = 0; v < n; ++v) {
    const float* p = xyz + size_t{v} * 3;
    size_t k = 0;
    for (uint32_t w = 0; w < n; ++w) {
      if (w == v) continue;
      const float* q = xyz + size_t{w} * 3;
      const float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
      d[k++] = {sqrtf(dx * dx + dy * dy + dz * dz), w};
    }
    std::partial_sort(d.begin(), d.begin() + knn, d.end());
    for (uint32_t k2 = 0; k2 < knn; ++k2) out.push_back({v, d[k2].second, d[k2].first});
  }
  return out;
}

}  // namespace xd::inspect
