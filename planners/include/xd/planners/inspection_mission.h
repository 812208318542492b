// The inspection mission file: the POIs and, for each POI, its viewpoint group as graph vertex
// ids. Built on the host (tools/inspect, CGAL line of sight); read onboard by the covering
// tour solver, with no mesh geometry.
//
// A blob (xd/rtcore/blob.h), magic 'XDIM', version 1, little-endian, four sections:
//   'MHDR' u32 poi_count, u32 vertex_count (of the graph the ids refer to), u32 member_count,
//          u32 graph_fingerprint (FNV-1a 32 over the graph's row offsets, neighbours and costs,
//          so a mission is not flown on another graph), f32 observe_radius_m   (20 bytes)
//   'MPOI' poi_count x 3 f32: POI positions in metres (x, y, z)
//   'MGOF' (poi_count + 1) u32: group offsets, offsets[0] = 0, non-decreasing, last = member_count
//   'MGMB' member_count u32: vertex ids < vertex_count, strictly ascending within each group
// open_inspection_mission() validates all of it before returning views into the buffer
// (which must stay alive and be 4-byte aligned). It never allocates; it is fuzzed.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/planners/covering_tour.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

constexpr uint32_t kMissionMagic = fourcc("XDIM");
constexpr uint16_t kMissionVersion = 1;
constexpr uint32_t kMaxMissionPois = 1u << 16;

struct InspectionMission {
  uint32_t poi_count = 0;
  uint32_t vertex_count = 0;
  uint32_t graph_fingerprint = 0;
  float observe_radius_m = 0.0f;
  Span<const float> poi_positions_m;  // poi_count x 3
  VertexGroups groups;                // one group per POI
};

// FNV-1a 32 over row_offsets, neighbors and costs (their bytes, in that order).
uint32_t graph_fingerprint(const CostGraph& graph);

// Bytes encode_inspection_mission() needs for these counts.
size_t inspection_mission_bytes(uint32_t poi_count, uint32_t member_count);

// Writes `mission` (its spans must be filled and valid) into out. *size gets the blob size.
// Errors: kInvalidArgument (counts or ids out of range, a group not strictly ascending),
// kCapacityExceeded (out too small).
Status encode_inspection_mission(const InspectionMission& mission, MutableByteSpan out, size_t* size);

// Errors: kInvalidArgument (null or misaligned buffer), the blob's own errors (kTruncated,
// kBadMagic, kUnsupportedVersion, kCorrupt), kNotFound (a missing section), kCorrupt (a
// section size, count, offset or id that does not fit). *why gets a static message.
Status open_inspection_mission(ByteSpan blob, InspectionMission* out, const char** why);

}  // namespace xd::planners
