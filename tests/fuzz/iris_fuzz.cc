// Fuzzes the IRIS reader (tools/inspect/io: parse_iris) on "VERTEX\0EDGE[\0CONF]" inputs.
// Whatever it accepts must format and parse back to the same graph and POIs, and, when small,
// is grouped (every POI, plus a repeated one) and flown through the covering-tour solver from
// vertex 0, so that no accepted instance can make either read out of bounds.
#include <stddef.h>
#include <stdint.h>

#include <string>
#include <string_view>
#include <vector>

#include "xd/inspect/iris.h"
#include "xd/planners/covering_tour.h"

namespace {

void require(bool ok) {
  if (!ok) __builtin_trap();
}

void solve(const xd::inspect::IrisInstance& inst) {
  if (inst.vertex_count > 512 || inst.poi_count > 32 || inst.neighbors.size() > 8192) return;
  std::vector<uint32_t> pois = xd::inspect::all_pois(inst);
  if (!pois.empty()) pois.push_back(pois.front());  // a repeat gets the same members
  const xd::inspect::GroupSet groups = xd::inspect::groups_for_pois(inst, pois);
  require(xd::planners::validate_vertex_groups(groups.view(), inst.vertex_count) == xd::Status::kOk);
  require(xd::planners::validate_cost_graph(inst.graph()) == xd::Status::kOk);
  if (pois.empty()) return;
  const xd::planners::TourLimits limits{inst.vertex_count, static_cast<uint32_t>(pois.size()),
                                        static_cast<uint32_t>(groups.members.size()) + 1,
                                        (inst.vertex_count + 1) * (static_cast<uint32_t>(pois.size()) + 2)};
  std::vector<uint8_t> buffer(xd::planners::CoveringTourSolver::arena_bytes(limits));
  xd::Arena arena(buffer.data(), buffer.size());
  xd::planners::CoveringTourSolver solver;
  xd::planners::TourResult r;
  xd::Budget budget;
  budget.max_iterations = 2000;
  require(solver.configure(limits, arena) == xd::Status::kOk);
  if (solver.solve(inst.graph(), groups.view(), 0, budget, &r) == xd::Status::kOk) {
    require(r.walk.size() >= 1 && r.walk[0] == 0 && r.cost == r.cost && r.cost < 3.0e38f);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const size_t a = text.find('\0');
  const std::string_view vertex = text.substr(0, a);
  const std::string_view rest = a == std::string_view::npos ? std::string_view() : text.substr(a + 1);
  const size_t b = rest.find('\0');
  const std::string_view edge = rest.substr(0, b);
  const std::string_view conf = b == std::string_view::npos ? std::string_view() : rest.substr(b + 1);
  xd::inspect::IrisInstance inst;
  std::string error;
  if (xd::inspect::parse_iris(vertex, edge, b == std::string_view::npos ? nullptr : &conf, "fuzz", &inst,
                              &error) != xd::Status::kOk) {
    require(!error.empty());
    return 0;
  }
  const xd::inspect::IrisText out = xd::inspect::format_iris(inst);
  const std::string_view out_conf(out.conf);
  xd::inspect::IrisInstance back;
  require(xd::inspect::parse_iris(out.vertex, out.edge, out.has_conf ? &out_conf : nullptr, "back", &back,
                                  &error) == xd::Status::kOk);
  require(back.vertex_count == inst.vertex_count && back.vertex_pois == inst.vertex_pois &&
          back.undirected_edge_count() == inst.undirected_edge_count() &&
          back.costs.size() == inst.costs.size());
  solve(inst);
  return 0;
}
