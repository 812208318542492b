// xd_plan_once: the C++ API in the fewest lines that a firmware integration needs, and the
// example the README shows. Reads a planner pack, configures a Planner in a static arena,
// plans one start -> goal and prints the outcome, the plan's length and its stage times.
//
//   xd_plan_once PACK.xdp SX SY GX GY      (metres, the pack's maze frame)
//
// Exit status: 0 for a plan that reaches the goal (outcome exact), 1 otherwise, 2 on usage.
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "xd/planners/xdiffuser_planner.h"

namespace {

// The planner reads time only through xd::Clock: firmware implements it on its timer.
class MonotonicClock final : public xd::Clock {
 public:
  uint64_t now_us() const override {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
  }
};

alignas(16) unsigned char g_pack[8u << 20];
alignas(16) unsigned char g_arena[1u << 20];

bool read_pack(const char* path, size_t* size) {
  FILE* f = fopen(path, "rb");
  if (f == nullptr) return false;
  *size = fread(g_pack, 1, sizeof(g_pack), f);
  const bool whole = *size > 0 && *size < sizeof(g_pack) && ferror(f) == 0;
  fclose(f);
  return whole;
}

bool parse_metres(const char* text, float* value) {
  char* end = nullptr;
  *value = strtof(text, &end);
  return end != text && *end == '\0';
}

}  // namespace

int main(int argc, char** argv) {
  float sx, sy, gx, gy;
  if (argc != 6 || !parse_metres(argv[2], &sx) || !parse_metres(argv[3], &sy) ||
      !parse_metres(argv[4], &gx) || !parse_metres(argv[5], &gy)) {
    fprintf(stderr, "usage: xd_plan_once PACK.xdp SX SY GX GY\n");
    return 2;
  }
  size_t pack_bytes = 0;
  if (!read_pack(argv[1], &pack_bytes)) {
    fprintf(stderr, "xd_plan_once: cannot read %s (or larger than %zu bytes)\n", argv[1], sizeof(g_pack));
    return 1;
  }

  // configure: validates the pack, carves every buffer from the arena, seals it. Not real-time.
  MonotonicClock clock;
  xd::Arena arena(g_arena, sizeof(g_arena));
  xd::planners::PlannerConfig config;
  config.max_candidates = 1;  // onboard xdiffuser: one sample
  xd::planners::Planner planner;
  const xd::ByteSpan pack(g_pack, pack_bytes);
  xd::Status status = planner.configure(pack, arena, config, &clock);
  if (status != xd::Status::kOk) {
    fprintf(stderr, "xd_plan_once: configure: %s\n", xd::status_name(status));
    return 1;
  }

  // plan: real-time (no heap, bounded by the budget's 50 ms deadline).
  xd::planners::PlanRequest request;
  request.start[0] = sx;
  request.start[1] = sy;
  request.goal[0] = gx;
  request.goal[1] = gy;
  request.seed = 1;
  xd::Budget budget;
  budget.clock = &clock;
  budget.deadline = xd::Deadline::after(clock, 50000);
  xd::planners::Plan plan;
  status = planner.plan(request, budget, &plan);
  if (status != xd::Status::kOk) {
    fprintf(stderr, "xd_plan_once: plan: %s\n", xd::status_name(status));
    return 1;
  }
  printf("outcome=%s source=%s steps=%u duration_s=%.1f total_us=%llu denoise_us=%llu\n",
         xd::planners::plan_outcome_name(plan.outcome), xd::planners::plan_source_name(plan.source),
         plan.steps, plan.steps > 0 ? plan.times_s[plan.steps - 1] : 0.0f,
         static_cast<unsigned long long>(plan.stats.total_us),
         static_cast<unsigned long long>(plan.stats.denoise_us));
  return plan.outcome == xd::planners::PlanOutcome::kExact ? 0 : 1;
}
