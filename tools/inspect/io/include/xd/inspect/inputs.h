// The text inputs of the inspect commands (`xdtool survey`, `tour`, `mission`), parsed and
// checked before any work starts: integer fields, the survey's POI counts, the tour's POI id
// list, the bridge seed a drone pack or dataset names, and the option set of the mission's
// k-NN graph. Host-only (allocates); no I/O; every function is total on any bytes (fuzzed:
// tests/fuzz/inspect_inputs_fuzz.cc).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <string_view>
#include <vector>

namespace xd::inspect {

// The one integer reader of these inputs: a whole decimal number in [lo, hi], digits only (no
// sign, space or other base; leading zeros are decimal), overflow refused.
bool parse_decimal(std::string_view text, uint64_t lo, uint64_t hi, uint64_t* out);

// `survey --pois`: comma-separated counts, each in [lo, hi], e.g. "4,8,16". Refuses an empty
// list, an empty item ("4,,8", "4,") and a repeated count, with *error naming the item.
bool parse_count_list(std::string_view text, uint32_t lo, uint32_t hi, std::vector<uint32_t>* out,
                      std::string* error);

// `tour --poi-list`: POI ids separated by white space (one a line), each < poi_count. Refuses
// an empty list and a repeated id (a repeat would be a second group of the same POI: the tour
// is asked for each POI once), with *error naming the line. Ids keep the file's order.
bool parse_poi_id_list(std::string_view text, uint32_t poi_count, std::vector<uint32_t>* out,
                       std::string* error);

// The bridge a drone pack or dataset was made for: env "drone-bridge-s<seed>" (sim/drone_data.h).
// False for any other name.
bool bridge_seed_of_env(std::string_view env, uint64_t* seed);

// `mission --dataset`: N graph vertices drawn from `rows` dataset rows, each joined to its K
// nearest. Each option is in range on its own; together they need K < N <= rows and
// N <= 2^26. False with *error naming the options.
bool check_knn_graph_options(uint64_t vertices, uint64_t knn, uint64_t rows, std::string* error);

struct KnnCandidate {
  uint32_t from, to;
  float distance_m;
};
// The K nearest of every point among n points (xyz: 3 n floats, finite), nearest first, each
// point's own entry excluded (ties: smaller index). Needs K < n (check_knn_graph_options); an
// empty result otherwise. O(n^2 log K) time, O(n K) memory.
std::vector<KnnCandidate> knn_candidates(const float* xyz, uint32_t n, uint32_t knn);

}  // namespace xd::inspect
