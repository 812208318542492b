// Host references for the covering tour (facts section F), to measure the onboard solver:
//   held_karp_tour: exact dynamic program over the POI groups on shortest-path distances,
//     dp[S][c] = cheapest walk from the root that has covered group set S and stands at
//     candidate c; O(2^G C^2) time and O(2^G C) memory for G groups and C candidate vertices.
//   solve_scf_milp: the Graph-IP single-commodity-flow MILP with CBC, warm-started with a
//     given closed walk, under a time limit; reports cost, bound and gap.
// Groups with no member in the root's component are left out of both (and reported).
// Host-only (allocates).
#pragma once
#include <stdint.h>

#include <string>
#include <vector>

#include "xd/planners/covering_tour.h"
#include "xd/rtcore/status.h"

namespace xd::inspect {

// Single-source shortest paths (double precision, binary heap). parent may be null.
void shortest_paths(const planners::CostGraph& g, uint32_t source, std::vector<double>* dist,
                    std::vector<uint32_t>* parent);

struct ExactTour {
  double cost = 0.0;
  std::vector<uint32_t> stops;  // root first, then the visited candidates in order
  uint32_t groups_unreachable = 0;
  uint32_t candidates = 0;
};

// kUnsupported when 2^G * C^2 exceeds max_work (the caller's time cap) or 2^G * C exceeds
// 2.5e7 states (300 MB), kInvalidArgument for a bad graph, groups or root.
Status held_karp_tour(const planners::CostGraph& g, const planners::VertexGroups& groups, uint32_t root,
                      double max_work, ExactTour* out);

struct MilpOptions {
  double timeout_s = 60.0;
  std::vector<uint32_t> warm_walk;  // a closed walk root ... root (graph vertices), or empty
  int log_level = 0;
};

struct MilpResult {
  bool has_solution = false;
  bool proven_optimal = false;
  bool warm_start_accepted = false;
  double cost = 0.0;   // of the best solution (when has_solution)
  // The best lower bound, when one is known (has_bound: the root LP solved, a finite bound from
  // CBC, or a proven optimum); else 0, the trivial bound of costs >= 0.
  bool has_bound = false;
  double bound = 0.0;
  double gap = 0.0;  // (cost - bound) / cost, 0 when optimal (with has_solution)
  double seconds = 0.0;
  double root_lp_s = 0.0;       // time of the root LP solve (dual simplex)
  bool root_lp_solved = false;  // solved to optimality within the time limit
  double root_lp_value = 0.0;   // its objective, when solved
  uint32_t groups_unreachable = 0;
  std::vector<uint32_t> walk;  // an Euler circuit of the chosen arcs from the root
  std::string note;            // e.g. why the warm start was refused
};

Status solve_scf_milp(const planners::CostGraph& g, const planners::VertexGroups& groups, uint32_t root,
                      const MilpOptions& options, MilpResult* out);

// Checks a tour: consecutive vertices adjacent, first == last == root (or just {root}), and
// the fraction of groups with a member on the walk. Returns false with *why when not a walk.
bool check_closed_walk(const planners::CostGraph& g, const std::vector<uint32_t>& walk, uint32_t root,
                       double* cost, std::string* why);
double covered_fraction(const planners::VertexGroups& groups, const std::vector<uint32_t>& walk,
                        uint32_t vertex_count);

}  // namespace xd::inspect
