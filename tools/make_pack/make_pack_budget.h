// How `xdtool make-pack` fits its recipe to a time budget: from the measured throughput of the
// two trainers (steps per second, timed on a few steps first) and the estimated cost of the
// fixed stages, the step counts of the TDR (an early part at gamma 0.99, the rest at 0.999) and
// of the denoiser; and, while training, how far a trainer may still go in the time left.
// Pure functions (no clock, no I/O): the same inputs give the same plan.
#pragma once
#include <cstdint>
#include <string>

namespace xd::make_pack {

struct BudgetInputs {
  double budget_s = 3600.0;      // the whole recipe (--minutes x 60)
  double spent_s = 0.0;          // already spent (data, throughput probes)
  double reserve_s = 0.0;        // the stages after training: graph, export, closed-loop check
  double tdr_steps_per_s = 0.0;  // measured
  double denoiser_steps_per_s = 0.0;
  double tdr_share = 0.3;          // of the training time, at most, for the TDR
  uint32_t max_tdr_steps = 12000;  // the large-maze recipe: 5000 + 3000 steps are enough for a
                                   // 9 x 12 maze; more TDR steps buy little (docs/learning.md)
  uint32_t max_denoiser_steps = 100000;
  uint32_t min_steps = 20;  // below this a trainer has not learned anything: refuse
};

struct StepPlan {
  uint32_t tdr_early_steps = 0;  // at gamma 0.99 (5/8 of the TDR's steps, as 5000 of 8000)
  uint32_t tdr_steps = 0;        // in all; the rest at gamma 0.999
  uint32_t denoiser_steps = 0;
  double training_s = 0.0;  // the time the plan expects the two trainers to take
  // Non-empty when the budget cannot hold the recipe: the reason with the least budget that
  // would (in minutes); the plan's steps are then 0.
  std::string error;
  double minimum_minutes = 0.0;
};

// TDR steps: tdr_share of the training time (budget - spent - reserve) at the measured rate,
// capped by max_tdr_steps; the denoiser gets the rest, capped by max_denoiser_steps; the TDR
// then gets what a capped denoiser leaves. Counts above 1000 are rounded down to hundreds.
StepPlan plan_steps(const BudgetInputs& in);

// The total a trainer at `done` steps of a planned `total` may reach in seconds_left at
// steps_per_s: total when it fits, else done + what fits (hundreds above 1000), never below done.
uint32_t fit_total(uint32_t done, uint32_t total, double steps_per_s, double seconds_left);

// The total a trainer ahead of its plan (the machine got quieter than when it was timed) may
// raise its planned `total` to: done + 90 % of what fits in seconds_left at steps_per_s,
// capped at `cap`; with first_half_only (a decaying learning rate), only in the first half of
// the planned steps (a later raise would bend the curve where it matters). Never below `total`.
uint32_t extend_total(uint32_t done, uint32_t total, uint32_t cap, double steps_per_s, double seconds_left,
                      bool first_half_only = true);

}  // namespace xd::make_pack
