// Test helper: a shipped pack (packs/*.xdp) read into memory and a Planner configured on it in
// an arena of exactly Planner::arena_bytes.
#pragma once
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "xd/planners/xdiffuser_planner.h"

namespace xd::test {

inline std::vector<uint8_t> read_shipped_pack(const std::string& name) {
  std::ifstream in(std::string(XD_PACK_DIR) + "/" + name, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

struct ShippedPlanner {
  std::vector<uint8_t> bytes, buffer;
  std::unique_ptr<Arena> arena;
  planners::Planner planner;
  size_t arena_bytes = 0;

  // kOk when the pack opened and the planner configured in an arena of arena_bytes.
  Status open(const std::string& pack_name, const planners::PlannerConfig& config) {
    bytes = read_shipped_pack(pack_name);
    const ByteSpan span(bytes.data(), bytes.size());
    XD_RETURN_IF_ERROR(planners::Planner::arena_bytes(span, config, &arena_bytes));
    buffer.assign(arena_bytes, 0);
    arena = std::make_unique<Arena>(buffer.data(), buffer.size());
    return planner.configure(span, *arena, config);
  }
  // A request with the pack's graph k for link_k.
  planners::PlanRequest request(float sx, float sy, float gx, float gy) const {
    planners::PlanRequest r;
    r.start[0] = sx;
    r.start[1] = sy;
    r.goal[0] = gx;
    r.goal[1] = gy;
    r.link_k = planner.pack().meta().graph_k;
    return r;
  }
};

}  // namespace xd::test
