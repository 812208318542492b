// Fuzzes open_inspection_mission with arbitrary and re-sealed bytes (every input, whatever its
// counts). Whatever it accepts goes through the clearance check of its parts, and, when it is
// small (a ring of at most kRingVerticesMax = vertex_count + viewpoint_count vertices, at most
// kPoisMax POIs and kMembersMax group members), through the covering-tour solver on that ring
// (with its route blocks when they fit the ring), so that no accepted group list (members up
// to vertex_count + viewpoint_count) or block array can make the solver read out of bounds.
// The bound keeps one input at microseconds (a 3000-vertex ring cost milliseconds per POI):
// the small seeds (tests/fuzz/corpus/fuzz_inspection_mission/small-*.xdim, 12-24 vertices,
// written by tests/planners/fuzz_mission_seeds.cc) reach the solver, the 3000-vertex ones from
// xdtool mission reach the parser and the clearance check.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <vector>

#include "reseal_blob.h"
#include "xd/planners/covering_tour.h"
#include "xd/planners/inspection_mission.h"
#include "xd/planners/part_clearance.h"

namespace {

constexpr uint32_t kRingVerticesMax = 256;
constexpr uint32_t kPoisMax = 64;
constexpr uint32_t kMembersMax = 1024;
constexpr uint64_t kClearanceChecksMax = 1u << 16;  // knots x parts

void check_clearance(const xd::planners::InspectionMission& m) {
  if ((uint64_t{m.poi_count} + m.viewpoint_count) * m.part_count > kClearanceChecksMax) return;
  // Whatever parts it carries: the clearance check of the POIs and viewpoints as knots.
  (void)xd::planners::check_part_clearance(m.poi_positions_m.data(), m.poi_count, 3, m.part_boxes,
                                           m.clearance_m);
  (void)xd::planners::check_part_clearance(m.viewpoint_positions_m.data(), m.viewpoint_count, 3, m.part_boxes,
                                           m.clearance_m);
}

void solve_on_ring(const xd::planners::InspectionMission& m) {
  if (m.vertex_count > kRingVerticesMax || m.viewpoint_count > kRingVerticesMax - m.vertex_count ||
      m.poi_count > kPoisMax || m.groups.members.size() > kMembersMax) {
    return;
  }
  const uint32_t n = m.vertex_count + m.viewpoint_count;  // the viewpoints as if inserted
  std::vector<uint32_t> offsets(n + 1), nbr;
  std::vector<float> cost;
  for (uint32_t v = 0; v < n; ++v) {
    offsets[v] = static_cast<uint32_t>(nbr.size());
    if (n > 1) {
      nbr.push_back((v + 1) % n);
      nbr.push_back((v + n - 1) % n);
      cost.push_back(1.0f + static_cast<float>(v % 3));
      cost.push_back(1.0f + static_cast<float>(((v + n - 1) % n) % 3));
    }
  }
  offsets[n] = static_cast<uint32_t>(nbr.size());
  // The mission's route blocks apply when they are sized for this ring (2 n stored edges).
  const xd::Span<const uint8_t> blocked =
      m.blocked_edge_count == nbr.size() ? m.blocked_edges : xd::Span<const uint8_t>();
  const xd::planners::CostGraph g{n, xd::Span<const uint32_t>(offsets.data(), offsets.size()),
                                  xd::Span<const uint32_t>(nbr.data(), nbr.size()),
                                  xd::Span<const float>(cost.data(), cost.size()), blocked};
  const xd::planners::TourLimits limits{n, m.poi_count, static_cast<uint32_t>(m.groups.members.size()) + 1,
                                        4 * n + 8};
  std::vector<uint8_t> buffer(xd::planners::CoveringTourSolver::arena_bytes(limits));
  xd::Arena arena(buffer.data(), buffer.size());
  xd::planners::CoveringTourSolver solver;
  xd::planners::TourResult r;
  if (solver.configure(limits, arena) == xd::Status::kOk)
    (void)solver.solve(g, m.groups, 0, xd::Budget{}, &r);
}

void try_open(const uint8_t* data, size_t size) {
  std::vector<uint32_t> words((size + 3) / 4 + 1);
  if (size > 0) memcpy(words.data(), data, size);  // libFuzzer may pass null for size 0
  xd::planners::InspectionMission m;
  const char* why = nullptr;
  if (xd::planners::open_inspection_mission(
          xd::ByteSpan(reinterpret_cast<const uint8_t*>(words.data()), size), &m, &why) == xd::Status::kOk) {
    check_clearance(m);
    solve_on_ring(m);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try_open(data, size);
  const std::vector<uint8_t> sealed =
      xd::fuzz::reseal_blob(data, size, xd::planners::kMissionMagic, xd::planners::kMissionVersion);
  if (sealed.size() != size ||
      (size > 0 && memcmp(sealed.data(), data, size) != 0))  // else the same call again
    try_open(sealed.data(), sealed.size());
  return 0;
}
