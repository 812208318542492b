// The inspection mission file: the POIs and, for each POI, its viewpoint group as graph vertex
// ids. Built on the host (tools/inspect, CGAL line of sight); read onboard by the covering
// tour solver, with no mesh geometry.
//
// A blob (xd/rtcore/blob.h), magic 'XDIM', version 3 (version 1 files, without the optional
// sections, and version 2 files, without viewpoints, still open), little-endian, four sections
// and three optional ones:
//   'MHDR' u32 poi_count, u32 vertex_count (of the graph the ids refer to), u32 member_count,
//          u32 graph_fingerprint (FNV-1a 32 over the graph's row offsets, neighbours and costs,
//          so a mission is not flown on another graph), f32 observe_radius_m   (20 bytes; v2
//          adds u32 blocked_edge_count (0: no 'MBLK') and f32 clearance_m: 28 bytes; v3 adds
//          u32 viewpoint_link_k and f32 viewpoint_link_max_cost (TDR units): 36 bytes)
//   'MPOI' poi_count x 3 f32: POI positions in metres (x, y, z)
//   'MGOF' (poi_count + 1) u32: group offsets, offsets[0] = 0, non-decreasing, last = member_count
//   'MGMB' member_count u32: vertex ids < vertex_count + viewpoint_count, strictly ascending
//          within each group; id vertex_count + j is the mission's viewpoint j
//   'MBLK' (optional) ceil(blocked_edge_count / 8) bytes, blocked_edge_count = the graph's
//          stored CSR entries, one bit per stored edge (EdgeBlocks' layout): a set bit is an edge the host
//          found to pass closer to the bridge than the drone's clearance. Both directions of an
//          edge are set together.
//   'MPRT' (optional) part_count x 15 f32 (part_count = size / 60): each convex part
//          as an oriented box (centre xyz, three orthonormal axes xyz, half extents xyz), for
//          the onboard clearance check of the plans (part_clearance.h)
//   'MVPT' (v3, optional) viewpoint_count x 3 f32 (viewpoint_count = size / 12): viewpoints the
//          host sampled around the POIs (line of sight, clearance from every part), which the
//          vehicle joins to its graph by kNN insertion (viewpoint_graph.h) with at most
//          viewpoint_link_k links each, none costlier than viewpoint_link_max_cost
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
constexpr uint16_t kMissionVersion = 3;
constexpr uint16_t kMissionVersionWithoutViewpoints = 2;  // still opened
constexpr uint16_t kMissionVersionWithoutBlocks = 1;      // still opened
constexpr uint32_t kMaxMissionParts = 4096;
constexpr uint32_t kMissionPartFloats = 15;
constexpr uint32_t kMaxMissionPois = 1u << 16;
constexpr uint32_t kMaxMissionViewpoints = 1u << 16;
constexpr uint32_t kMaxViewpointLinkK = 64;

struct InspectionMission {
  uint32_t poi_count = 0;
  uint32_t vertex_count = 0;
  uint32_t graph_fingerprint = 0;
  float observe_radius_m = 0.0f;
  Span<const float> poi_positions_m;  // poi_count x 3
  VertexGroups groups;                // one group per POI
  // Route blocks: empty, or ceil(blocked_edge_count / 8) bytes (one bit per stored graph edge).
  uint32_t blocked_edge_count = 0;
  Span<const uint8_t> blocked_edges;
  // The bridge's parts for the plans' clearance check: part_count x kMissionPartFloats.
  uint32_t part_count = 0;
  float clearance_m = 0.0f;
  Span<const float> part_boxes;
  // Viewpoints to be inserted into the graph (v3): viewpoint_count x 3 positions in metres.
  // Group members >= vertex_count name them. Links: 1..kMaxViewpointLinkK when there are any.
  uint32_t viewpoint_count = 0;
  Span<const float> viewpoint_positions_m;
  uint32_t viewpoint_link_k = 0;
  float viewpoint_link_max_cost = 0.0f;
};

// FNV-1a 32 over row_offsets, neighbors and costs (their bytes, in that order).
uint32_t graph_fingerprint(const CostGraph& graph);

// Bytes encode_inspection_mission() needs for these counts (blocked_edge_count 0: no 'MBLK';
// part_count 0: no 'MPRT').
size_t inspection_mission_bytes(uint32_t poi_count, uint32_t member_count, uint32_t blocked_edge_count = 0,
                                uint32_t part_count = 0, uint32_t viewpoint_count = 0);

// Writes `mission` (its spans must be filled and valid) into out. *size gets the blob size.
// Errors: kInvalidArgument (counts or ids out of range, a group not strictly ascending),
// a blocked_edges span of the wrong size, a part not finite or clearance_m not in [0, 10),
// a viewpoint not finite, viewpoints with a link k outside 1..kMaxViewpointLinkK or a link cost
// cap not finite and > 0),
// kCapacityExceeded (out too small).
Status encode_inspection_mission(const InspectionMission& mission, MutableByteSpan out, size_t* size);

// Errors: kInvalidArgument (null or misaligned buffer), the blob's own errors (kTruncated,
// kBadMagic, kUnsupportedVersion, kCorrupt), kNotFound (a missing section), kCorrupt (a
// section size, count, offset, id, part or clearance that does not fit). The caller checks
// blocked_edge_count against its graph (with the fingerprint). *why gets a static message.
Status open_inspection_mission(ByteSpan blob, InspectionMission* out, const char** why);

}  // namespace xd::planners
