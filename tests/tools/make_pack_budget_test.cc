// make-pack's budget (tools/make_pack/make_pack_budget.h) and its run-state file
// (run_state.h): the step plan from measured throughput, the cut of a trainer behind its plan,
// and the state file's round trip and refusals.
#include <gtest/gtest.h>

#include <string>

#include "make_pack_budget.h"
#include "run_state.h"

namespace xd::make_pack {
namespace {

BudgetInputs hour(double tdr_rate, double den_rate) {
  BudgetInputs in;
  in.budget_s = 3600.0;
  in.spent_s = 60.0;
  in.reserve_s = 180.0;
  in.tdr_steps_per_s = tdr_rate;
  in.denoiser_steps_per_s = den_rate;
  return in;
}

// GIVEN an hour at the quiet machine's rates WHEN planned THEN the TDR gets its cap, the
// denoiser the rest, 5/8 of the TDR at gamma 0.99, and the plan fits the training time.
TEST(MakePackBudget, AnHourAtQuietRates) {
  const StepPlan plan = plan_steps(hour(24.0, 27.0));
  ASSERT_TRUE(plan.error.empty()) << plan.error;
  const double training_s = 3600.0 - 60.0 - 180.0;
  // 30 % of 3360 s at 24 steps/s = 24192 > the cap of 12000.
  EXPECT_EQ(plan.tdr_steps, 12000u);
  EXPECT_EQ(plan.tdr_early_steps, 7500u);
  // The rest: (3360 - 500) s x 27 = 77220 -> hundreds.
  EXPECT_EQ(plan.denoiser_steps, 77200u);
  EXPECT_LE(plan.training_s, training_s);
  EXPECT_GT(plan.training_s, training_s - 10.0);
}

// GIVEN a loaded machine (a third of the rates) WHEN planned THEN the TDR takes 30 % of the
// training time, not its cap, and the denoiser what is left.
TEST(MakePackBudget, SlowRatesShareTheTime) {
  const StepPlan plan = plan_steps(hour(8.0, 9.0));
  ASSERT_TRUE(plan.error.empty()) << plan.error;
  EXPECT_EQ(plan.tdr_steps, 8000u);        // floor(0.3 x 3360 x 8) = 8064 -> 8000
  EXPECT_EQ(plan.denoiser_steps, 21200u);  // (3360 - 1000) x 9 = 21240 -> 21200
}

// GIVEN a denoiser capped below its share WHEN planned THEN the TDR gets the time it leaves.
TEST(MakePackBudget, ACappedDenoiserLeavesTimeToTheTdr) {
  BudgetInputs in = hour(8.0, 27.0);
  in.max_denoiser_steps = 27000;  // 1000 s
  in.max_tdr_steps = 100000;
  const StepPlan plan = plan_steps(in);
  ASSERT_TRUE(plan.error.empty()) << plan.error;
  EXPECT_EQ(plan.denoiser_steps, 27000u);
  EXPECT_EQ(plan.tdr_steps, 18800u);  // (3360 - 1000) x 8 = 18880 -> 18800
}

// GIVEN a budget below the fixed stages or the trainers' minimum WHEN planned THEN a refusal
// naming a budget that would do, and no steps.
TEST(MakePackBudget, TooSmallABudgetIsRefusedWithTheMinimum) {
  BudgetInputs in = hour(20.0, 20.0);
  in.budget_s = 240.0;  // 60 s spent + 180 s reserve: nothing left to train
  const StepPlan plan = plan_steps(in);
  EXPECT_NE(plan.error.find("give --minutes"), std::string::npos) << plan.error;
  EXPECT_EQ(plan.tdr_steps, 0u);
  EXPECT_EQ(plan.denoiser_steps, 0u);
  // The minimum it names holds the recipe.
  in.budget_s = plan.minimum_minutes * 60.0;
  EXPECT_TRUE(plan_steps(in).error.empty()) << plan_steps(in).error;
  EXPECT_NE(plan_steps(hour(0.0, 20.0)).error, "");
}

// GIVEN a trainer behind its plan WHEN fitted to the time left THEN it stops at what fits,
// never below the steps done, and keeps its total when on time.
TEST(MakePackBudget, FitTotalCutsATrainerBehindItsPlan) {
  EXPECT_EQ(fit_total(10000, 60000, 20.0, 3000.0), 60000u);  // 50000 steps in 2500 s: fits
  EXPECT_EQ(fit_total(10000, 60000, 20.0, 1000.0), 30000u);
  EXPECT_EQ(fit_total(10000, 60000, 20.0, 12.34), 10200u);  // 246 more -> hundreds
  EXPECT_EQ(fit_total(10000, 60000, 20.0, -5.0), 10000u);
  EXPECT_EQ(fit_total(0, 40, 20.0, 1.0), 20u);
  EXPECT_EQ(fit_total(500, 400, 20.0, 100.0), 500u);
}

// GIVEN a trainer ahead of its plan WHEN asked how far it may go THEN it is raised to 90 % of
// what fits, within its cap, only in the first half of its planned steps, never lowered.
TEST(MakePackBudget, ExtendTotalRaisesATrainerAheadOfItsPlan) {
  EXPECT_EQ(extend_total(1000, 20000, 100000, 20.0, 2000.0), 37000u);   // 1000 + 0.9 x 40000
  EXPECT_EQ(extend_total(1000, 20000, 30000, 20.0, 2000.0), 30000u);    // the cap
  EXPECT_EQ(extend_total(10000, 20000, 100000, 20.0, 2000.0), 20000u);  // half-way: no more raises
  EXPECT_EQ(extend_total(1000, 20000, 100000, 20.0, 100.0), 20000u);    // behind: never lowered
  EXPECT_EQ(extend_total(1000, 20000, 100000, 20.0, -50.0), 20000u);
  // A constant learning rate (the TDR) may raise at any point.
  EXPECT_EQ(extend_total(1000, 1300, 4000, 20.0, 100.0, false), 2800u);  // 1000 + 0.9 x 2000
  EXPECT_EQ(extend_total(1000, 1300, 4000, 20.0, 100.0, true), 1300u);
}

RunState sample_state() {
  RunState s;
  s.world_hash = 0xfedcba9876543210ull;
  s.recipe_hash = 42;
  s.stage = Stage::kGraph;
  s.tdr_early_steps = 5000;
  s.tdr_steps = 8000;
  s.denoiser_steps = 60000;
  s.tdr_milli_steps_per_s = 23456;
  s.denoiser_milli_steps_per_s = 27000;
  s.spent_ms = 1234567;
  return s;
}

// GIVEN a state WHEN written and read back THEN every field is the same.
TEST(MakePackRunState, RoundTrip) {
  const std::string text = format_run_state(sample_state());
  RunState back;
  ASSERT_EQ(parse_run_state(text.data(), text.size(), &back), "");
  EXPECT_EQ(back.world_hash, 0xfedcba9876543210ull);
  EXPECT_EQ(back.recipe_hash, 42u);
  EXPECT_EQ(back.stage, Stage::kGraph);
  EXPECT_EQ(back.tdr_early_steps, 5000u);
  EXPECT_EQ(back.tdr_steps, 8000u);
  EXPECT_EQ(back.denoiser_steps, 60000u);
  EXPECT_EQ(back.tdr_milli_steps_per_s, 23456u);
  EXPECT_EQ(back.denoiser_milli_steps_per_s, 27000u);
  EXPECT_EQ(back.spent_ms, 1234567u);
  EXPECT_STREQ(stage_name(back.stage), "graph");
}

// GIVEN damaged state files WHEN read THEN each is refused with its reason and *out untouched.
TEST(MakePackRunState, DamagedFilesAreRefused) {
  const std::string good = format_run_state(sample_state());
  auto refused = [](const std::string& text, const char* why) {
    RunState out;
    out.recipe_hash = 7;
    const std::string err = parse_run_state(text.data(), text.size(), &out);
    EXPECT_FALSE(err.empty()) << text;
    EXPECT_NE(err.find(why), std::string::npos) << "'" << err << "' for:\n" << text;
    EXPECT_EQ(out.recipe_hash, 7u);
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  refused("", "empty");
  refused("hello 1\n", "not a make-pack state file");
  refused(replaced("make-pack 1", "make-pack 2"), "unsupported version");
  refused(replaced("stage 5", "stage 9"), "stage");
  refused(replaced("stage 5", "stage -1"), "stage");
  refused(replaced("tdr_steps 8000", "tdr_steps 0x10"), "tdr_steps");
  refused(replaced("tdr_steps 8000", "tdr_steps 100"), "tdr_early_steps is above tdr_steps");
  refused(replaced("spent_ms 1234567\n", ""), "missing key 'spent_ms'");
  refused(good + "stage 1\n", "given twice");
  refused(good + "colour blue\n", "unknown key");
  refused(good + "junk\n", "not 'key value'");
  refused(good.substr(0, good.size() / 2), "");  // truncated mid-line: some reason
}

}  // namespace
}  // namespace xd::make_pack
