// The mission blob: writer and validating zero-copy reader.
#include "xd/planners/inspection_mission.h"

#include <string.h>

#include "xd/rtcore/hash.h"

namespace xd::planners {
namespace {

constexpr uint32_t kSectionHeader = fourcc("MHDR");
constexpr uint32_t kSectionPois = fourcc("MPOI");
constexpr uint32_t kSectionOffsets = fourcc("MGOF");
constexpr uint32_t kSectionMembers = fourcc("MGMB");
constexpr size_t kHeaderBytes = 20;

struct Header {
  uint32_t poi_count, vertex_count, member_count, fingerprint;
  float radius;
};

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

size_t inspection_mission_bytes(uint32_t poi_count, uint32_t member_count) {
  const size_t lengths[4] = {kHeaderBytes, static_cast<size_t>(poi_count) * 12, (static_cast<size_t>(poi_count) + 1) * 4,
                             static_cast<size_t>(member_count) * 4};
  return BlobWriter::required_bytes(lengths, 4);
}

Status encode_inspection_mission(const InspectionMission& m, MutableByteSpan out, size_t* size) {
  if (size == nullptr || m.poi_count == 0 || m.poi_count > kMaxMissionPois || m.groups.group_count != m.poi_count ||
      m.poi_positions_m.size() != static_cast<size_t>(m.poi_count) * 3 || m.vertex_count == 0 ||
      !groups_valid(m.groups, m.vertex_count)) {
    return Status::kInvalidArgument;
  }
  if (out.size() < inspection_mission_bytes(m.poi_count, static_cast<uint32_t>(m.groups.members.size()))) {
    return Status::kCapacityExceeded;
  }
  const Header h{m.poi_count, m.vertex_count, static_cast<uint32_t>(m.groups.members.size()), m.graph_fingerprint,
                 m.observe_radius_m};
  uint8_t header[kHeaderBytes];
  memcpy(header, &h, kHeaderBytes);  // little-endian hosts only, like every blob of the project
  BlobWriter writer(out, kMissionMagic, kMissionVersion, 4);
  XD_RETURN_IF_ERROR(writer.add_section(kSectionHeader, header, kHeaderBytes));
  XD_RETURN_IF_ERROR(writer.add_section(kSectionPois, m.poi_positions_m.data(), m.poi_positions_m.size_bytes()));
  XD_RETURN_IF_ERROR(writer.add_section(kSectionOffsets, m.groups.offsets.data(), m.groups.offsets.size_bytes()));
  XD_RETURN_IF_ERROR(writer.add_section(kSectionMembers, m.groups.members.data(), m.groups.members.size_bytes()));
  return writer.finish(size);
}

Status open_inspection_mission(ByteSpan blob, InspectionMission* out, const char** why) {
  if (out == nullptr || blob.data() == nullptr) return fail(Status::kInvalidArgument, "null argument", why);
  if (reinterpret_cast<uintptr_t>(blob.data()) % 4 != 0) {
    return fail(Status::kInvalidArgument, "buffer not 4-byte aligned", why);
  }
  BlobReader reader;
  const Status s = reader.open(blob, kMissionMagic, kMissionVersion);
  if (s != Status::kOk) return fail(s, reader.error().message, why);
  ByteSpan hdr, pois, offsets, members;
  if (reader.find(kSectionHeader, &hdr) != Status::kOk || reader.find(kSectionPois, &pois) != Status::kOk ||
      reader.find(kSectionOffsets, &offsets) != Status::kOk || reader.find(kSectionMembers, &members) != Status::kOk) {
    return fail(Status::kNotFound, "a mission section is missing", why);
  }
  if (hdr.size() != kHeaderBytes) return fail(Status::kCorrupt, "header section size", why);
  Header h;
  memcpy(&h, hdr.data(), kHeaderBytes);
  if (h.poi_count == 0 || h.poi_count > kMaxMissionPois || h.vertex_count == 0) {
    return fail(Status::kCorrupt, "poi or vertex count out of range", why);
  }
  if (!(h.radius > 0.0f && h.radius < 1e6f)) return fail(Status::kCorrupt, "observe radius", why);
  if (pois.size() != static_cast<size_t>(h.poi_count) * 12 || offsets.size() != (static_cast<size_t>(h.poi_count) + 1) * 4 ||
      members.size() != static_cast<size_t>(h.member_count) * 4) {
    return fail(Status::kCorrupt, "section size does not match the counts", why);
  }
  InspectionMission m;
  m.poi_count = h.poi_count;
  m.vertex_count = h.vertex_count;
  m.graph_fingerprint = h.fingerprint;
  m.observe_radius_m = h.radius;
  m.poi_positions_m = Span<const float>(reinterpret_cast<const float*>(pois.data()), static_cast<size_t>(h.poi_count) * 3);
  m.groups.group_count = h.poi_count;
  m.groups.offsets = Span<const uint32_t>(reinterpret_cast<const uint32_t*>(offsets.data()), h.poi_count + 1);
  m.groups.members = Span<const uint32_t>(reinterpret_cast<const uint32_t*>(members.data()), h.member_count);
  for (float x : m.poi_positions_m) {
    if (!(x > -1e6f && x < 1e6f)) return fail(Status::kCorrupt, "POI position not finite", why);
  }
  if (!groups_valid(m.groups, m.vertex_count)) return fail(Status::kCorrupt, "group offsets or vertex ids", why);
  *out = m;
  return fail(Status::kOk, "ok", why);
}

}  // namespace xd::planners
