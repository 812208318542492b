// Writes the inspection-mission fuzzer's small seeds with the real encoder: missions on graphs
// of 12-24 vertices, so that the covering-tour solver the fuzzer runs on an accepted mission
// (on a ring of vertex_count + viewpoint_count vertices) costs microseconds. Their route
// blocks have one bit per stored edge of that ring (2 per vertex), so the fuzzer's solver
// applies them. The committed seeds (tests/fuzz/corpus/fuzz_inspection_mission/small-*.xdim)
// are checked against this output by the CTest test fuzz_mission_seeds_current.
//   usage: xd_fuzz_mission_seeds OUT_DIR
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "xd/planners/inspection_mission.h"

namespace {

struct Seed {
  const char* name;
  uint32_t vertex_count, poi_count, viewpoint_count, part_count;
  bool blocks;
};

// The seed's mission, encoded into *bytes; "" or what failed.
std::string encode(const Seed& s, std::vector<uint8_t>* bytes) {
  namespace P = xd::planners;
  const uint32_t ids = s.vertex_count + s.viewpoint_count;
  std::vector<float> pois, viewpoints, parts;
  for (uint32_t i = 0; i < s.poi_count; ++i) {
    for (float c : {1.0f + 2.0f * static_cast<float>(i), 3.0f, 5.0f + static_cast<float>(i % 2)})
      pois.push_back(c);
  }
  for (uint32_t j = 0; j < s.viewpoint_count; ++j) {
    for (float c : {0.5f + 2.0f * static_cast<float>(j), 1.0f, 4.0f}) viewpoints.push_back(c);
  }
  for (uint32_t p = 0; p < s.part_count; ++p) {
    // An axis-aligned box 1 m x 0.5 m x 0.5 m (half extents), 4 m apart along x.
    const float box[P::kMissionPartFloats] = {
        4.0f * static_cast<float>(p), 8.0f, 2.0f, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1.0f, 0.5f, 0.5f};
    parts.insert(parts.end(), box, box + P::kMissionPartFloats);
  }
  // POI i sees three ids spread over the graph (and its viewpoint when there is one), ascending.
  std::vector<uint32_t> offsets{0}, members;
  for (uint32_t i = 0; i < s.poi_count; ++i) {
    for (uint32_t k = 0; k < 3; ++k) members.push_back((i + k * (s.vertex_count / 3)) % s.vertex_count);
    std::sort(members.end() - 3, members.end());
    if (i < s.viewpoint_count) members.push_back(s.vertex_count + i);
    offsets.push_back(static_cast<uint32_t>(members.size()));
  }
  const uint32_t ring_edges = 2 * ids;
  // Ring vertex v stores its edge to v + 1 at 2 v and to v - 1 at 2 v + 1: block 0 -- 1 both ways.
  std::vector<uint8_t> blocked;
  if (s.blocks) {
    blocked.assign((ring_edges + 7) / 8, 0);
    blocked.front() = 0x01 | 0x08;
  }

  P::InspectionMission m;
  m.poi_count = s.poi_count;
  m.vertex_count = s.vertex_count;
  m.graph_fingerprint = 0x5eed0001u;
  m.observe_radius_m = 3.0f;
  m.poi_positions_m = xd::Span<const float>(pois.data(), pois.size());
  m.groups.group_count = s.poi_count;
  m.groups.offsets = xd::Span<const uint32_t>(offsets.data(), offsets.size());
  m.groups.members = xd::Span<const uint32_t>(members.data(), members.size());
  m.blocked_edge_count = s.blocks ? ring_edges : 0;
  m.blocked_edges = xd::Span<const uint8_t>(blocked.data(), blocked.size());
  m.part_count = s.part_count;
  m.clearance_m = s.part_count > 0 ? 0.5f : 0.0f;
  m.part_boxes = xd::Span<const float>(parts.data(), parts.size());
  m.viewpoint_count = s.viewpoint_count;
  m.viewpoint_positions_m = xd::Span<const float>(viewpoints.data(), viewpoints.size());
  m.viewpoint_link_k = s.viewpoint_count > 0 ? 4 : 0;
  m.viewpoint_link_max_cost = s.viewpoint_count > 0 ? 2.5f : 0.0f;
  bytes->assign(P::inspection_mission_bytes(s.poi_count, static_cast<uint32_t>(members.size()),
                                            m.blocked_edge_count, s.part_count, s.viewpoint_count),
                0);
  size_t size = 0;
  if (P::encode_inspection_mission(m, xd::MutableByteSpan(bytes->data(), bytes->size()), &size) !=
      xd::Status::kOk)
    return "encode_inspection_mission refused it";
  bytes->resize(size);
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: xd_fuzz_mission_seeds OUT_DIR\n");
    return 2;
  }
  // No optional section; blocks and parts; blocks, parts and viewpoints.
  const Seed seeds[] = {{"small-v12-p3.xdim", 12, 3, 0, 0, false},
                        {"small-v24-p4-blocks-parts.xdim", 24, 4, 0, 2, true},
                        {"small-v16-p4-viewpoints.xdim", 16, 4, 3, 2, true}};
  for (const Seed& s : seeds) {
    std::vector<uint8_t> bytes;
    std::string err = encode(s, &bytes);
    if (err.empty()) {
      const std::string path = std::string(argv[1]) + "/" + s.name;
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (f == nullptr || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size())
        err = "cannot write " + path;
      if (f != nullptr && std::fclose(f) != 0) err = "cannot write " + path;
    }
    if (!err.empty()) {
      std::fprintf(stderr, "xd_fuzz_mission_seeds: %s: %s\n", s.name, err.c_str());
      return 1;
    }
    std::printf("%s: %zu bytes\n", s.name, bytes.size());
  }
  return 0;
}
