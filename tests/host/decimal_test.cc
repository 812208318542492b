// The one decimal reader of integer options: what CLI11 2.1 and strtoull took wrongly (octal,
// hex, a wrapped sign, a clamped overflow, a suffix) is refused or read as decimal.
#include "xd/host/decimal.h"

#include <gtest/gtest.h>

namespace xd::host {
namespace {

uint64_t read_ok(const char* text, uint64_t lo = 0, uint64_t hi = UINT64_MAX) {
  uint64_t v = 12345;
  EXPECT_EQ(parse_decimal(text, lo, hi, &v), "") << text;
  return v;
}

std::string refusal(const char* text, uint64_t lo = 0, uint64_t hi = UINT64_MAX) {
  uint64_t v = 12345;
  const std::string why = parse_decimal(text, lo, hi, &v);
  EXPECT_EQ(v, 12345u) << text << ": the value changed on a refusal";
  return why;
}

TEST(Decimal, ReadsDecimalOnlyLeadingZerosIncluded) {
  EXPECT_EQ(read_ok("0"), 0u);
  EXPECT_EQ(read_ok("10"), 10u);
  EXPECT_EQ(read_ok("010"), 10u);  // not octal 8
  EXPECT_EQ(read_ok("050"), 50u);  // not octal 40
  EXPECT_EQ(read_ok("18446744073709551615"), UINT64_MAX);
  EXPECT_EQ(read_ok("255", 0, 255), 255u);
}

TEST(Decimal, RefusesOtherBasesSignsSuffixesAndSpace) {
  for (const char* text : {"", "0x10", "-1", "+1", "1k", "1.0", " 1", "1 ", "1e3", "abc"}) {
    EXPECT_NE(refusal(text, 0, 255).find("not in range 0 to 255: decimal digits only"), std::string::npos)
        << text;
  }
}

TEST(Decimal, RefusesOverflowAndOutOfRange) {
  EXPECT_EQ(refusal("18446744073709551616"),
            "Value 18446744073709551616 not in range 0 to 18446744073709551615");
  EXPECT_EQ(refusal("99999999999999999999999"),
            "Value 99999999999999999999999 not in range 0 to 18446744073709551615");
  EXPECT_EQ(refusal("256", 0, 255), "Value 256 not in range 0 to 255");
  EXPECT_EQ(refusal("0", 1, 8), "Value 0 not in range 1 to 8");
}

}  // namespace
}  // namespace xd::host
