#include "make_pack_budget.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace xd::make_pack {
namespace {

uint32_t steps_in(double seconds, double steps_per_s, uint32_t cap) {
  if (!(seconds > 0.0) || !(steps_per_s > 0.0)) return 0;
  const double steps = std::floor(seconds * steps_per_s);
  if (steps >= cap) return cap;
  const uint32_t n = static_cast<uint32_t>(steps);
  return n > 1000 ? n / 100 * 100 : n;
}

}  // namespace

StepPlan plan_steps(const BudgetInputs& in) {
  StepPlan plan;
  const double tdr_rate = in.tdr_steps_per_s, den_rate = in.denoiser_steps_per_s;
  if (!(tdr_rate > 0.0) || !(den_rate > 0.0) || !std::isfinite(tdr_rate) || !std::isfinite(den_rate)) {
    plan.error = "the trainers' throughput could not be measured";
    return plan;
  }
  const double training_s = in.budget_s - in.spent_s - in.reserve_s;
  uint32_t tdr = steps_in(in.tdr_share * training_s, tdr_rate, in.max_tdr_steps);
  const uint32_t den = steps_in(training_s - tdr / tdr_rate, den_rate, in.max_denoiser_steps);
  if (den == in.max_denoiser_steps) tdr = steps_in(training_s - den / den_rate, tdr_rate, in.max_tdr_steps);
  if (tdr < in.min_steps || den < in.min_steps) {
    const double need_s = in.spent_s + in.reserve_s + in.min_steps / tdr_rate / in.tdr_share +
                          in.min_steps / den_rate / (1.0 - in.tdr_share);
    plan.minimum_minutes = std::ceil(need_s / 6.0) / 10.0;
    char text[256];
    std::snprintf(text, sizeof text,
                  "%.1f minutes cannot hold the recipe: %.0f s are spent or needed besides training and the "
                  "trainers run %.1f (TDR) and %.1f (denoiser) steps/s here; give --minutes %.1f or more",
                  in.budget_s / 60.0, in.spent_s + in.reserve_s, tdr_rate, den_rate, plan.minimum_minutes);
    plan.error = text;
    return plan;
  }
  plan.tdr_steps = tdr;
  plan.tdr_early_steps = std::max<uint32_t>(1, static_cast<uint32_t>(std::lround(tdr * 5.0 / 8.0)));
  if (plan.tdr_early_steps > 1000) plan.tdr_early_steps = plan.tdr_early_steps / 100 * 100;
  plan.denoiser_steps = den;
  plan.training_s = tdr / tdr_rate + den / den_rate;
  return plan;
}

uint32_t fit_total(uint32_t done, uint32_t total, double steps_per_s, double seconds_left) {
  if (total <= done) return done;
  const uint32_t more = steps_in(seconds_left, steps_per_s, total - done);
  if (more >= total - done) return total;
  const uint32_t reach = done + more;
  return reach > 1000 ? std::max(done, reach / 100 * 100) : reach;
}

uint32_t extend_total(uint32_t done, uint32_t total, uint32_t cap, double steps_per_s, double seconds_left,
                      bool first_half_only) {
  if ((first_half_only && done >= total / 2) || total >= cap || done >= cap) return total;
  const uint32_t more = steps_in(0.9 * seconds_left, steps_per_s, cap - done);
  const uint32_t reach =
      done + more >= cap ? cap : (done + more > 1000 ? (done + more) / 100 * 100 : done + more);
  return std::max(total, reach);
}

}  // namespace xd::make_pack
