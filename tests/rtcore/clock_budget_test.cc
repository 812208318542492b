#include <gtest/gtest.h>

#include "xd/rtcore/clock.h"

namespace xd {
namespace {

TEST(Deadline, ExpiresAtItsTimeAndSaturates) {
  ManualClock clock(1000);
  const Deadline d = Deadline::after(clock, 500);
  EXPECT_FALSE(d.expired(clock.now_us()));
  EXPECT_EQ(d.remaining_us(clock.now_us()), 500u);
  clock.advance_us(500);
  EXPECT_TRUE(d.expired(clock.now_us()));
  EXPECT_EQ(d.remaining_us(clock.now_us()), 0u);
  EXPECT_EQ(Deadline::after(clock, UINT64_MAX).at_us, Deadline::kNever);
  EXPECT_FALSE(Deadline::never().expired(UINT64_MAX));
}

TEST(BudgetMeter, StopsAtIterationLimit) {
  Budget budget;
  budget.max_iterations = 3;
  BudgetMeter meter(budget);
  EXPECT_EQ(meter.poll(), Status::kOk);
  EXPECT_EQ(meter.poll(), Status::kOk);
  EXPECT_EQ(meter.poll(), Status::kOk);
  EXPECT_EQ(meter.poll(), Status::kIterationLimit);
  EXPECT_EQ(meter.iterations(), 3u);
  EXPECT_EQ(meter.stop_reason(), Status::kIterationLimit);
}

TEST(BudgetMeter, StopsAtDeadlineOnTheManualClock) {
  ManualClock clock;
  Budget budget;
  budget.clock = &clock;
  budget.deadline = Deadline::after(clock, 100);
  BudgetMeter meter(budget);
  EXPECT_EQ(meter.poll(), Status::kOk);
  clock.advance_us(100);
  EXPECT_EQ(meter.poll(), Status::kDeadlineExceeded);
  clock.set_us(0);  // the reason sticks even if time went back
  EXPECT_EQ(meter.poll(), Status::kDeadlineExceeded);
}

TEST(BudgetMeter, CancelFlagWins) {
  std::atomic<bool> cancel{false};
  Budget budget;
  budget.cancel = &cancel;
  BudgetMeter meter(budget);
  EXPECT_EQ(meter.poll(), Status::kOk);
  cancel.store(true);
  EXPECT_EQ(meter.poll(), Status::kCancelled);
}

}  // namespace
}  // namespace xd
