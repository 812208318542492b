// The mission blob: writer and validating zero-copy reader.
#include "xd/planners/inspection_mission.h"

#include <string.h>

#include <algorithm>

#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

constexpr uint32_t kSectionHeader = fourcc("MHDR");
constexpr uint32_t kSectionPois = fourcc("MPOI");
constexpr uint32_t kSectionOffsets = fourcc("MGOF");
constexpr uint32_t kSectionMembers = fourcc("MGMB");
constexpr uint32_t kSectionBlocks = fourcc("MBLK");
constexpr uint32_t kSectionParts = fourcc("MPRT");
constexpr uint32_t kSectionViewpoints = fourcc("MVPT");
constexpr size_t kHeaderBytesV1 = 20;
constexpr size_t kHeaderBytesV2 = 28;  // + blocked_edge_count, clearance_m
constexpr size_t kHeaderBytes = 36;    // v3: + viewpoint_link_k, viewpoint_link_max_cost
constexpr float kMaxClearanceM = 10.0f;

size_t bit_bytes(uint32_t bits) { return (static_cast<size_t>(bits) + 7) / 8; }

bool parts_valid(Span<const float> boxes, uint32_t part_count, float clearance_m) {
  if (part_count > kMaxMissionParts || boxes.size() != static_cast<size_t>(part_count) * kMissionPartFloats ||
      !(clearance_m >= 0.0f && clearance_m < kMaxClearanceM)) {
    return false;
  }
  for (float x : boxes) {
    if (!(x > -1e6f && x < 1e6f)) return false;
  }
  for (uint32_t k = 0; k < part_count; ++k) {  // half extents (the last three) >= 0
    const float* box = boxes.data() + static_cast<size_t>(k) * kMissionPartFloats;
    if (box[12] < 0.0f || box[13] < 0.0f || box[14] < 0.0f) return false;
  }
  return true;
}

bool finite_coordinates(Span<const float> xyz) {
  for (float x : xyz) {
    if (!(x > -1e6f && x < 1e6f)) return false;
  }
  return true;
}

// No viewpoints and no link parameters, or viewpoints with a usable k and cost cap.
bool viewpoints_valid(uint32_t count, Span<const float> xyz, uint32_t link_k, float link_max_cost) {
  if (count == 0) return xyz.empty() && link_k == 0 && link_max_cost == 0.0f;
  return count <= kMaxMissionViewpoints && xyz.size() == static_cast<size_t>(count) * 3 && link_k >= 1 &&
         link_k <= kMaxViewpointLinkK && link_max_cost > 0.0f && link_max_cost < 1e30f &&
         finite_coordinates(xyz);
}

struct Header {
  uint32_t poi_count, vertex_count, member_count, fingerprint;
  float radius;
  uint32_t blocked_edge_count;  // v2
  float clearance_m;            // v2
  uint32_t viewpoint_link_k;    // v3
  float viewpoint_link_max_cost;
};
static_assert(sizeof(Header) == kHeaderBytes, "mission header layout");

Status fail(Status s, const char* message, const char** why) {
  if (why != nullptr) *why = message;
  return s;
}

// Groups must be strictly ascending vertex ids below vertex_count.
bool groups_valid(const VertexGroups& groups, uint32_t vertex_count) {
  if (validate_vertex_groups(groups, vertex_count) != Status::kOk) return false;
  for (uint32_t g = 0; g < groups.group_count; ++g) {
    for (uint32_t m = groups.offsets[g] + 1; m < groups.offsets[g + 1]; ++m) {
      if (groups.members[m - 1] >= groups.members[m]) return false;
    }
  }
  return true;
}

}  // namespace

uint32_t graph_fingerprint(const CostGraph& graph) {
  uint32_t h = fnv1a32(graph.row_offsets.data(), graph.row_offsets.size_bytes());
  h = fnv1a32(graph.neighbors.data(), graph.neighbors.size_bytes(), h);
  return fnv1a32(graph.costs.data(), graph.costs.size_bytes(), h);
}

size_t inspection_mission_bytes(uint32_t poi_count, uint32_t member_count, uint32_t blocked_edge_count,
                                uint32_t part_count, uint32_t viewpoint_count) {
  size_t lengths[7] = {kHeaderBytes, static_cast<size_t>(poi_count) * 12,
                       (static_cast<size_t>(poi_count) + 1) * 4, static_cast<size_t>(member_count) * 4};
  uint16_t count = 4;
  if (blocked_edge_count > 0) lengths[count++] = bit_bytes(blocked_edge_count);
  if (part_count > 0) lengths[count++] = static_cast<size_t>(part_count) * kMissionPartFloats * 4;
  if (viewpoint_count > 0) lengths[count++] = static_cast<size_t>(viewpoint_count) * 12;
  return BlobWriter::required_bytes(lengths, count);
}

Status encode_inspection_mission(const InspectionMission& m, MutableByteSpan out, size_t* size) {
  if (size == nullptr || m.poi_count == 0 || m.poi_count > kMaxMissionPois ||
      m.groups.group_count != m.poi_count ||
      m.poi_positions_m.size() != static_cast<size_t>(m.poi_count) * 3 || m.vertex_count == 0 ||
      !viewpoints_valid(m.viewpoint_count, m.viewpoint_positions_m, m.viewpoint_link_k,
                        m.viewpoint_link_max_cost) ||
      uint64_t{m.vertex_count} + m.viewpoint_count > UINT32_MAX ||
      !groups_valid(m.groups, m.vertex_count + m.viewpoint_count) ||
      m.blocked_edges.size() != bit_bytes(m.blocked_edge_count) ||
      !parts_valid(m.part_boxes, m.part_count, m.clearance_m)) {
    return Status::kInvalidArgument;
  }
  if (out.size() < inspection_mission_bytes(m.poi_count, static_cast<uint32_t>(m.groups.members.size()),
                                            m.blocked_edge_count, m.part_count, m.viewpoint_count)) {
    return Status::kCapacityExceeded;
  }
  const Header h{m.poi_count,         m.vertex_count,     static_cast<uint32_t>(m.groups.members.size()),
                 m.graph_fingerprint, m.observe_radius_m, m.blocked_edge_count,
                 m.clearance_m,       m.viewpoint_link_k, m.viewpoint_link_max_cost};
  uint8_t header[kHeaderBytes];
  memcpy(header, &h, kHeaderBytes);  // little-endian hosts only, like every blob of the project
  const uint16_t sections =
      static_cast<uint16_t>(4 + (m.blocked_edge_count > 0) + (m.part_count > 0) + (m.viewpoint_count > 0));
  BlobWriter writer(out, kMissionMagic, kMissionVersion, sections);
  XD_RETURN_IF_ERROR(writer.add_section(kSectionHeader, header, kHeaderBytes));
  XD_RETURN_IF_ERROR(
      writer.add_section(kSectionPois, m.poi_positions_m.data(), m.poi_positions_m.size_bytes()));
  XD_RETURN_IF_ERROR(
      writer.add_section(kSectionOffsets, m.groups.offsets.data(), m.groups.offsets.size_bytes()));
  XD_RETURN_IF_ERROR(
      writer.add_section(kSectionMembers, m.groups.members.data(), m.groups.members.size_bytes()));
  if (m.blocked_edge_count > 0) {
    XD_RETURN_IF_ERROR(writer.add_section(kSectionBlocks, m.blocked_edges.data(), m.blocked_edges.size()));
  }
  if (m.part_count > 0) {
    XD_RETURN_IF_ERROR(writer.add_section(kSectionParts, m.part_boxes.data(), m.part_boxes.size_bytes()));
  }
  if (m.viewpoint_count > 0) {
    XD_RETURN_IF_ERROR(writer.add_section(kSectionViewpoints, m.viewpoint_positions_m.data(),
                                          m.viewpoint_positions_m.size_bytes()));
  }
  return writer.finish(size);
}

Status open_inspection_mission(ByteSpan blob, InspectionMission* out, const char** why) {
  if (out == nullptr || blob.data() == nullptr) return fail(Status::kInvalidArgument, "null argument", why);
  if (reinterpret_cast<uintptr_t>(blob.data()) % 4 != 0) {
    return fail(Status::kInvalidArgument, "buffer not 4-byte aligned", why);
  }
  BlobReader reader;
  Status s = reader.open(blob, kMissionMagic, kMissionVersion);
  uint16_t version = kMissionVersion;
  if (s == Status::kUnsupportedVersion) {  // an older file: its own version's layout
    for (uint16_t older : {kMissionVersionWithoutViewpoints, kMissionVersionWithoutBlocks}) {
      if (reader.open(blob, kMissionMagic, older) == Status::kOk) {
        version = older;
        s = Status::kOk;
        break;
      }
    }
    if (s != Status::kOk) (void)reader.open(blob, kMissionMagic, kMissionVersion);  // its error message
  }
  const bool version_1 = version == kMissionVersionWithoutBlocks;
  if (s != Status::kOk) return fail(s, reader.error().message, why);
  ByteSpan hdr, pois, offsets, members;
  if (reader.find(kSectionHeader, &hdr) != Status::kOk || reader.find(kSectionPois, &pois) != Status::kOk ||
      reader.find(kSectionOffsets, &offsets) != Status::kOk ||
      reader.find(kSectionMembers, &members) != Status::kOk) {
    return fail(Status::kNotFound, "a mission section is missing", why);
  }
  const size_t header_bytes = version_1                                     ? kHeaderBytesV1
                              : version == kMissionVersionWithoutViewpoints ? kHeaderBytesV2
                                                                            : kHeaderBytes;
  if (hdr.size() != header_bytes) {
    return fail(Status::kCorrupt, "header section size", why);
  }
  Header h{};
  memcpy(&h, hdr.data(), hdr.size());
  if (h.poi_count == 0 || h.poi_count > kMaxMissionPois || h.vertex_count == 0) {
    return fail(Status::kCorrupt, "poi or vertex count out of range", why);
  }
  if (!(h.radius > 0.0f && h.radius < 1e6f)) return fail(Status::kCorrupt, "observe radius", why);
  if (pois.size() != static_cast<size_t>(h.poi_count) * 12 ||
      offsets.size() != (static_cast<size_t>(h.poi_count) + 1) * 4 ||
      members.size() != static_cast<size_t>(h.member_count) * 4) {
    return fail(Status::kCorrupt, "section size does not match the counts", why);
  }
  InspectionMission m;
  m.poi_count = h.poi_count;
  m.vertex_count = h.vertex_count;
  m.graph_fingerprint = h.fingerprint;
  m.observe_radius_m = h.radius;
  m.poi_positions_m =
      // The buffer is 4-byte aligned (checked above) and sections start on 16-byte boundaries.
      Span<const float>(static_cast<const float*>(static_cast<const void*>(pois.data())),
                        static_cast<size_t>(h.poi_count) * 3);
  m.groups.group_count = h.poi_count;
  m.groups.offsets = Span<const uint32_t>(static_cast<const uint32_t*>(static_cast<const void*>(offsets.data())), h.poi_count + 1);
  m.groups.members = Span<const uint32_t>(static_cast<const uint32_t*>(static_cast<const void*>(members.data())), h.member_count);
  for (float x : m.poi_positions_m) {
    if (!(x > -1e6f && x < 1e6f)) return fail(Status::kCorrupt, "POI position not finite", why);
  }
  ByteSpan viewpoints;
  if (version == kMissionVersion && reader.find(kSectionViewpoints, &viewpoints) == Status::kOk) {
    if (viewpoints.size() == 0 || viewpoints.size() % 12 != 0) {
      return fail(Status::kCorrupt, "viewpoint section size", why);
    }
    m.viewpoint_count = static_cast<uint32_t>(std::min<size_t>(viewpoints.size() / 12, UINT32_MAX));
    if (m.viewpoint_count > kMaxMissionViewpoints) return fail(Status::kCorrupt, "too many viewpoints", why);
    m.viewpoint_positions_m =
        Span<const float>(static_cast<const float*>(static_cast<const void*>(viewpoints.data())),
                          static_cast<size_t>(m.viewpoint_count) * 3);
  }
  m.viewpoint_link_k = h.viewpoint_link_k;
  m.viewpoint_link_max_cost = h.viewpoint_link_max_cost;
  if (!viewpoints_valid(m.viewpoint_count, m.viewpoint_positions_m, m.viewpoint_link_k,
                        m.viewpoint_link_max_cost) ||
      uint64_t{m.vertex_count} + m.viewpoint_count > UINT32_MAX) {
    return fail(Status::kCorrupt, "viewpoints or their link parameters", why);
  }
  if (!groups_valid(m.groups, m.vertex_count + m.viewpoint_count))
    return fail(Status::kCorrupt, "group offsets or vertex ids", why);
  ByteSpan blocks, parts;
  const bool has_blocks = !version_1 && reader.find(kSectionBlocks, &blocks) == Status::kOk;
  if (has_blocks != (h.blocked_edge_count > 0) ||
      (has_blocks && blocks.size() != bit_bytes(h.blocked_edge_count))) {
    return fail(Status::kCorrupt, "route block section does not match the edge count", why);
  }
  m.blocked_edge_count = h.blocked_edge_count;
  if (has_blocks) m.blocked_edges = Span<const uint8_t>(blocks.data(), blocks.size());
  if (!version_1 && reader.find(kSectionParts, &parts) == Status::kOk) {
    const size_t part_bytes = size_t{kMissionPartFloats} * 4;
    if (parts.size() == 0 || parts.size() % part_bytes != 0 || parts.size() / part_bytes > kMaxMissionParts) {
      return fail(Status::kCorrupt, "part section size", why);
    }
    m.part_count = static_cast<uint32_t>(parts.size() / part_bytes);
    m.part_boxes = Span<const float>(static_cast<const float*>(static_cast<const void*>(parts.data())),
                                     static_cast<size_t>(m.part_count) * kMissionPartFloats);
  }
  m.clearance_m = h.clearance_m;
  if (!parts_valid(m.part_boxes, m.part_count, m.clearance_m)) {
    return fail(Status::kCorrupt, "a part or the clearance is out of range", why);
  }
  *out = m;
  return fail(Status::kOk, "ok", why);
}

}  // namespace xd::planners
