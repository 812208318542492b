// ViewpointGraph: the pack graph with a mission's viewpoints inserted, for the covering tour and
// the flight schedule.
//
// The host samples viewpoints around every POI (inspection_mission.h 'MVPT': within r_obs, in
// line of sight, clear of every part); onboard they join the graph the way a start and a goal
// do in RouteSearch: each is embedded by the pack's TDR encoder (as a hover state: position,
// zero velocity) and linked to its k nearest graph vertices in embedding space whose TDR
// distance is at most the mission's cap; the link cost is that distance. A link whose straight
// segment passes closer than the mission's clearance to one of its parts (oriented boxes,
// point-to-box distance at samples at most kLinkSampleSpacingM apart, ends included) is left
// out, as a route block would remove it: the vehicle checks its own links because only it
// computes their embeddings (the host runs the same code to verify a mission, see
// tools/inspect). Viewpoint j becomes vertex base.vertex_count + j, the id the mission's groups
// use; the base graph's edges keep their order within each row, the links follow them, and the
// base route blocks move with their edges.
//
// Memory: configure() carves, for the limits, (V + M) x (state_dim + embed_dim) floats of
// states and embeddings, (E + 2 M k) CSR entries with costs and block bits, and M k links
// (arena_bytes()); build() never allocates. Cost of build(): M encoder runs of batch 2, M x V x
// embed_dim for the kNN, M x k x (link length / spacing) x parts box distances, O(V + E) to
// lay out the CSR; the budget is polled once per viewpoint.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "xd/planners/covering_tour.h"
#include "xd/planners/graph_view.h"
#include "xd/planners/inspection_mission.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/arena.h"
#include "xd/rtcore/clock.h"
#include "xd/rtcore/span.h"
#include "xd/rtcore/status.h"

namespace xd::planners {

// Spacing of the clearance samples along a link: a part corner can cut into the swept sphere by
// at most r - sqrt(r^2 - (spacing / 2)^2) between two samples (0.6 mm at r = 0.2 m).
constexpr float kLinkSampleSpacingM = 0.03f;

struct ViewpointGraphLimits {
  uint32_t max_viewpoints = 0;  // >= 1
  uint32_t max_link_k = 0;      // 1 .. kMaxViewpointLinkK
};

struct ViewpointGraphStats {
  uint32_t viewpoints = 0;
  uint32_t links = 0;                // inserted (each stored in both directions)
  uint32_t links_too_close = 0;      // kNN candidates left out by the parts' clearance
  uint32_t viewpoints_unlinked = 0;  // no link at all: the tour cannot reach them
};

class ViewpointGraph {
 public:
  static size_t arena_bytes(const GraphView& base, const ViewpointGraphLimits& limits);

  // base: the planner pack's graph (must outlive this), state_dim >= 3. Errors:
  // kInvalidArgument (limits out of range, an empty base), the arena's (kArenaFull, kArenaSealed).
  Status configure(const GraphView& base, const ViewpointGraphLimits& limits, Arena& arena);

  // Inserts mission's viewpoints into the base graph. The planner embeds them (its pack's graph
  // must be `base`). base_blocked: empty, or the mission's route blocks of the base graph
  // (ceil(E / 8) bytes). Without viewpoints the result is the base graph itself (with blocks).
  // Errors: kNotConfigured; kInvalidArgument (the mission is for another vertex count, blocks of
  // the wrong size, a planner on another graph); kCapacityExceeded (more viewpoints or a larger
  // link k than the limits); the encoder's errors; the budget's stop reason (kDeadlineExceeded,
  // kCancelled, kIterationLimit), after which graph() is the base graph. Real-time: no heap.
  Status build(Planner& planner, const InspectionMission& mission, Span<const uint8_t> base_blocked,
               const Budget& budget, ViewpointGraphStats* stats);

  // V + M vertices (states, embeddings, CSR): valid until the next build().
  const GraphView& graph() const { return graph_; }
  // The same CSR with its block bits (the base's, moved; links are never blocked).
  CostGraph cost_graph() const;

 private:
  struct Link {
    uint32_t vertex;
    float cost;
  };
  void use_base(Span<const uint8_t> base_blocked);
  uint32_t nearest(const float* embedding, uint32_t k, float max_cost, Link* out) const;
  bool link_clear(const float* a, const float* b, const InspectionMission& mission) const;

  GraphView base_;
  ViewpointGraphLimits limits_;
  GraphView graph_;
  Span<const uint8_t> blocked_;
  Span<float> states_, embeddings_, costs_;
  Span<uint32_t> offsets_, neighbors_, link_count_, fill_;
  Span<uint8_t> blocked_storage_;
  Span<Link> links_;  // max_viewpoints x max_link_k
  bool configured_ = false;
};

}  // namespace xd::planners
