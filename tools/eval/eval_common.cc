#include "eval_common.h"

#include <cstring>

#include "closed_loop.h"
#include "xd/host/arena_sizing.h"
#include "xd/host/file_reader.h"

namespace xd::eval {

std::string load_planner(const std::string& pack_path, const planners::PlannerConfig& config,
                         const Clock* clock, LoadedPlanner* out, bool require_maze) {
  std::string err = host::read_whole_file(pack_path, host::kMaxPackFileBytes, &out->pack_bytes);
  if (!err.empty()) return err;
  const ByteSpan pack(out->pack_bytes.data(), out->pack_bytes.size());
  planners::PlannerPack probe;
  Status s = probe.open(pack);
  if (s != Status::kOk) {
    return pack_path + ": not a usable planner pack: " + probe.error() + " (" + status_name(s) + ")";
  }
  // The arena's size from a measuring dry run of configure, not from Planner::arena_bytes'
  // formula (that upper bound is for targets that must size a buffer before any memory exists).
  size_t bytes = 0;
  auto dry_run = std::make_unique<planners::Planner>();
  s = host::dry_run_arena_bytes([&](Arena& arena) { return dry_run->configure(pack, arena, config, clock); },
                                &bytes);
  if (s != Status::kOk) return pack_path + ": configure failed: " + status_name(s);
  out->arena_buffer.assign(bytes / sizeof(std::max_align_t) + 1,
                           std::max_align_t());  // aligned as the dry run's
  out->arena = std::make_unique<Arena>(out->arena_buffer.data(), bytes);
  s = out->planner.configure(pack, *out->arena, config, clock);
  if (s != Status::kOk) {
    return pack_path + ": configure failed: " + status_name(s) +
           (s == Status::kArenaFull ? " (short by " + std::to_string(out->arena->last_shortfall().missing_bytes()) + " bytes)"
                                    : std::string());
  }
  if (!maze_of_env(out->planner.pack().meta().env, &out->maze) && require_maze) {
    return pack_path + ": pack env '" + out->planner.pack().meta().env + "' names no known maze";
  }
  return "";
}

bool parse_method(const char* name, planners::Method* out) {
  if (name == nullptr) return false;
  if (std::strcmp(name, "xdiffuser") == 0) *out = planners::Method::kXDiffuser;
  else if (std::strcmp(name, "cd") == 0) *out = planners::Method::kCompositionalDiffusion;
  else if (std::strcmp(name, "graph") == 0) *out = planners::Method::kGraphOnly;
  else return false;
  return true;
}

}  // namespace xd::eval
