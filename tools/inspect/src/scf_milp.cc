// The Graph-IP single-commodity-flow MILP (facts section F) on CBC.
#include <math.h>

#include <cmath>

#include <algorithm>
#include <chrono>
#include <map>

#include "coin/CbcHeuristic.hpp"
#include "coin/CbcHeuristicFPump.hpp"
#include "coin/CbcModel.hpp"
#include "coin/CglGomory.hpp"
#include "coin/CglKnapsackCover.hpp"
#include "coin/CglMixedIntegerRounding2.hpp"
#include "coin/CglProbing.hpp"
#include "coin/CoinPackedMatrix.hpp"
#include "coin/OsiClpSolverInterface.hpp"
#include "xd/inspect/exact_tour.h"

namespace xd::inspect {
namespace {

struct Arc {
  uint32_t tail, head;
  double weight;
};

// Hierholzer from the root over the chosen arcs (each used once).
std::vector<uint32_t> euler_circuit(const std::vector<Arc>& arcs, const std::vector<uint8_t>& chosen,
                                    uint32_t root, uint32_t vertex_count) {
  std::vector<std::vector<uint32_t>> out(vertex_count);
  for (size_t a = 0; a < arcs.size(); ++a) {
    if (chosen[a]) out[arcs[a].tail].push_back(static_cast<uint32_t>(a));
  }
  std::vector<size_t> next(vertex_count, 0);
  std::vector<uint32_t> stack{root}, circuit;
  while (!stack.empty()) {
    const uint32_t v = stack.back();
    if (next[v] < out[v].size()) {
      stack.push_back(arcs[out[v][next[v]++]].head);
    } else {
      circuit.push_back(v);
      stack.pop_back();
    }
  }
  std::reverse(circuit.begin(), circuit.end());
  return circuit;
}

}  // namespace

Status solve_scf_milp(const planners::CostGraph& g, const planners::VertexGroups& groups, uint32_t root,
                      const MilpOptions& options, MilpResult* out) {
  if (planners::validate_cost_graph(g) != Status::kOk ||
      planners::validate_vertex_groups(groups, g.vertex_count) != Status::kOk || root >= g.vertex_count ||
      out == nullptr || !(options.timeout_s > 0.0)) {
    return Status::kInvalidArgument;
  }
  MilpResult result;
  const auto t0 = std::chrono::steady_clock::now();
  // The model lives on the root's component only.
  std::vector<double> dist;
  shortest_paths(g, root, &dist, nullptr);
  std::vector<uint8_t> in_component(g.vertex_count, 0);
  uint32_t n = 0;
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    in_component[v] = isfinite(dist[v]) ? 1 : 0;
    n += in_component[v];
  }
  // Parallel edges: keep the cheapest arc per (tail, head).
  std::map<std::pair<uint32_t, uint32_t>, double> cheapest;
  for (uint32_t u = 0; u < g.vertex_count; ++u) {
    if (!in_component[u]) continue;
    for (uint32_t e = g.row_offsets[u]; e < g.row_offsets[u + 1]; ++e) {
      if (g.neighbors[e] == u || !g.usable(e)) continue;
      auto [it, inserted] = cheapest.insert({{u, g.neighbors[e]}, g.costs[e]});
      if (!inserted) it->second = std::min(it->second, static_cast<double>(g.costs[e]));
    }
  }
  std::vector<Arc> arcs;
  for (const auto& [key, w] : cheapest) arcs.push_back({key.first, key.second, w});
  const int m = static_cast<int>(arcs.size());
  const int cols = 2 * m;  // y_a then f_a
  std::vector<uint8_t> reachable_group(groups.group_count, 0);
  for (uint32_t p = 0; p < groups.group_count; ++p) {
    for (uint32_t k = groups.offsets[p]; k < groups.offsets[p + 1]; ++k)
      reachable_group[p] |= in_component[groups.members[k]];
    result.groups_unreachable += reachable_group[p] ? 0 : 1;
  }
  // Triplets, turned into a matrix once (appending rows one by one is quadratic in CoinUtils).
  std::vector<int> t_row, t_col;
  std::vector<double> t_val;
  std::vector<double> row_lo, row_hi;
  const auto add_row = [&](const std::vector<int>& idx, const std::vector<double>& val, double lo,
                           double hi) {
    for (size_t k = 0; k < idx.size(); ++k) {
      t_row.push_back(static_cast<int>(row_lo.size()));
      t_col.push_back(idx[k]);
      t_val.push_back(val[k]);
    }
    row_lo.push_back(lo);
    row_hi.push_back(hi);
  };
  const double big = 2.0 * (static_cast<double>(n) - 1.0);
  std::vector<std::vector<int>> in_arcs(g.vertex_count), out_arcs(g.vertex_count);
  for (int a = 0; a < m; ++a) {
    out_arcs[arcs[a].tail].push_back(a);
    in_arcs[arcs[a].head].push_back(a);
  }
  {  // leave the root
    std::vector<int> idx(out_arcs[root].begin(), out_arcs[root].end());
    add_row(idx, std::vector<double>(idx.size(), 1.0), 1.0, COIN_DBL_MAX);
  }
  for (uint32_t p = 0; p < groups.group_count; ++p) {  // enter every viewpoint group
    if (!reachable_group[p]) continue;
    std::vector<int> idx;
    for (uint32_t k = groups.offsets[p]; k < groups.offsets[p + 1]; ++k) {
      for (int a : in_arcs[groups.members[k]]) idx.push_back(a);
    }
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    add_row(idx, std::vector<double>(idx.size(), 1.0), 1.0, COIN_DBL_MAX);
  }
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    if (!in_component[i] || (in_arcs[i].empty() && out_arcs[i].empty())) continue;
    std::vector<int> idx;
    std::vector<double> val;
    for (int a : in_arcs[i]) idx.push_back(a), val.push_back(1.0);
    for (int a : out_arcs[i]) idx.push_back(a), val.push_back(-1.0);
    add_row(idx, val, 0.0, 0.0);  // in-degree = out-degree
    if (i == root) continue;
    idx.clear();
    val.clear();
    for (int a : in_arcs[i]) idx.push_back(m + a), val.push_back(1.0);
    for (int a : out_arcs[i]) idx.push_back(m + a), val.push_back(-1.0);
    for (int a : in_arcs[i]) idx.push_back(a), val.push_back(-1.0);
    add_row(idx, val, 0.0, 0.0);  // each entry into i consumes one unit of flow
  }
  for (int a = 0; a < m; ++a) add_row({m + a, a}, {1.0, -big}, -COIN_DBL_MAX, 0.0);  // f <= 2(n-1) y
  std::vector<double> col_lo(cols, 0.0), col_hi(cols, 1.0), obj(cols, 0.0);
  for (int a = 0; a < m; ++a) {
    obj[a] = arcs[a].weight;
    col_hi[m + a] = big;
  }
  const CoinPackedMatrix matrix(false, t_row.data(), t_col.data(), t_val.data(),
                                static_cast<CoinBigIndex>(t_val.size()));
  OsiClpSolverInterface solver;
  solver.loadProblem(matrix, col_lo.data(), col_hi.data(), obj.data(), row_lo.data(), row_hi.data());
  for (int a = 0; a < m; ++a) solver.setInteger(a);
  solver.messageHandler()->setLogLevel(options.log_level > 1 ? 1 : 0);
  // Wall time, not CBC's default CPU time: the budget is what the user waits. The root LP
  // gets the same cap, and the root cut loop is kept short (it dominates on big graphs).
  solver.getModelPtr()->setMaximumWallSeconds(options.timeout_s);
  // The root LP first, on our side, before the warm start touches the solver, so that its value
  // is known to be a bound (solved to optimality). Dual simplex: the idiot crash Clp picks by
  // default crawled on these models (not done after 180 s on the 3000-vertex bridge graph).
  solver.setHintParam(OsiDoDualInInitial, true, OsiHintDo);
  solver.initialSolve();
  const bool lp_solved = solver.isProvenOptimal();
  const double lp_bound = lp_solved ? solver.getObjValue() : 0.0;
  const double lp_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.root_lp_s = lp_s;
  result.root_lp_solved = lp_solved;
  result.root_lp_value = lp_bound;
  CbcModel model(solver);
  model.setLogLevel(options.log_level);
  model.setUseElapsedTime(true);
  model.setMaximumSeconds(std::max(0.01, options.timeout_s - lp_s));
  model.setMaximumCutPassesAtRoot(5);
  CglProbing probing;
  CglGomory gomory;
  CglKnapsackCover knapsack;
  CglMixedIntegerRounding2 mir;
  model.addCutGenerator(&probing, -1, "Probing");
  model.addCutGenerator(&gomory, -1, "Gomory");
  model.addCutGenerator(&knapsack, -1, "Knapsack");
  model.addCutGenerator(&mir, -1, "MIR");
  CbcRounding rounding(model);
  model.addHeuristic(&rounding);
  CbcHeuristicFPump pump(model);
  model.addHeuristic(&pump);
  // Warm start: the given closed walk as arcs, with the flow that each later entry consumes.
  if (!options.warm_walk.empty()) {
    std::map<std::pair<uint32_t, uint32_t>, int> arc_index;
    for (int a = 0; a < m; ++a) arc_index[{arcs[a].tail, arcs[a].head}] = a;
    std::vector<double> x(cols, 0.0);
    bool ok = options.warm_walk.front() == root && options.warm_walk.back() == root;
    const size_t steps = options.warm_walk.size() - 1;
    double remaining = 0.0, cost = 0.0;
    for (size_t k = 1; k <= steps; ++k) remaining += options.warm_walk[k] != root ? 1.0 : 0.0;
    for (size_t k = 1; ok && k <= steps; ++k) {
      const auto it = arc_index.find({options.warm_walk[k - 1], options.warm_walk[k]});
      ok = it != arc_index.end() && x[it->second] == 0.0 && remaining <= big;
      if (!ok) break;
      x[it->second] = 1.0;
      x[m + it->second] = remaining;
      cost += arcs[it->second].weight;
      remaining -= options.warm_walk[k] != root ? 1.0 : 0.0;
    }
    if (ok && steps > 0) {
      model.setBestSolution(x.data(), cols, cost, true);
      result.warm_start_accepted = model.bestSolution() != nullptr;
      if (!result.warm_start_accepted) result.note = "CBC rejected the warm start";
    } else {
      result.note = "warm walk repeats an arc in one direction (or exceeds the flow bound): not used";
    }
  }
  if (lp_s < options.timeout_s) model.branchAndBound();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // A bound we can vouch for: arc costs are >= 0, so 0; the solved root LP; and CBC's
  // best-possible value when it is finite and below the incumbent (after a time limit in the
  // root node CBC 2.10 can report the incumbent itself, or -1e50 when it has nothing).
  // CBC's "none" is +-1e50 (its infinity), not a bound.
  const double cbc_bound = model.getBestPossibleObjValue();
  const bool cbc_bound_usable = std::isfinite(cbc_bound) && std::fabs(cbc_bound) < 1e40;
  result.bound = std::max(0.0, lp_bound);
  result.has_bound = lp_solved;
  if (model.bestSolution() == nullptr && cbc_bound_usable) {
    result.bound = std::max(result.bound, cbc_bound);
    result.has_bound = true;
  }
  if (model.bestSolution() != nullptr) {
    result.has_solution = true;
    // From the solution itself: after a warm start that CBC never improved, getObjValue()
    // still reports its "no solution" sentinel in CBC 2.10.
    result.cost = 0.0;
    for (int a = 0; a < m; ++a) result.cost += obj[a] * (model.bestSolution()[a] > 0.5 ? 1.0 : 0.0);
    result.proven_optimal = model.isProvenOptimal();
    if (result.proven_optimal) {
      result.bound = result.cost;
      result.has_bound = true;
    } else if (cbc_bound_usable && cbc_bound < result.cost) {
      result.bound = std::max(result.bound, cbc_bound);
      result.has_bound = true;
    }
    result.bound = std::min(result.bound, result.cost);
    if (!lp_solved)
      result.note += result.note.empty() ? "root LP not solved in time" : "; root LP not solved in time";
    result.gap =
        result.proven_optimal || result.cost <= 0.0 ? 0.0 : (result.cost - result.bound) / result.cost;
    std::vector<uint8_t> chosen(m, 0);
    for (int a = 0; a < m; ++a) chosen[a] = model.bestSolution()[a] > 0.5 ? 1 : 0;
    result.walk = euler_circuit(arcs, chosen, root, g.vertex_count);
  }
  *out = std::move(result);
  return Status::kOk;
}

}  // namespace xd::inspect
