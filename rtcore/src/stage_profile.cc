#include "xd/rtcore/stage_profile.h"

namespace {

xd_profile_clock_fn g_clock = nullptr;
void* g_context = nullptr;
xd_stage_profile_totals g_totals = {};

}  // namespace

extern "C" {

void xd_stage_profile_enable(xd_profile_clock_fn clock, void* context) {
  g_clock = clock;
  g_context = context;
  g_totals = xd_stage_profile_totals{};
}

void xd_stage_profile_reset(void) { g_totals = xd_stage_profile_totals{}; }

void xd_stage_profile_read(xd_stage_profile_totals* out) {
  if (out != nullptr) *out = g_totals;
}

int xd_stage_profile_on(void) { return g_clock != nullptr ? 1 : 0; }

uint64_t xd_stage_profile_begin(void) { return g_clock != nullptr ? g_clock(g_context) : 0; }

void xd_stage_profile_end(xd_profile_stage stage, uint64_t mark) {
  if (g_clock == nullptr || static_cast<unsigned>(stage) >= XD_PROFILE_STAGE_COUNT) return;
  g_totals.ticks[stage] += g_clock(g_context) - mark;
}

void xd_stage_profile_add_macs(uint64_t macs) {
  if (g_clock != nullptr) g_totals.macs += macs;
}

uint64_t xd_stage_profile_ticks(xd_profile_stage stage) {
  if (g_clock == nullptr || static_cast<unsigned>(stage) >= XD_PROFILE_STAGE_COUNT) return 0;
  return g_totals.ticks[stage];
}

}  // extern "C"
