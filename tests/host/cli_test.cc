// The host programs' command-line style: integer options go through the decimal reader, and a
// command that declares an integer option without it refuses to run.
#include "xd/host/cli.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace xd::cli {
namespace {

// Runs parse() on `args` (the program name first); returns the exit code (kParsed: parsed).
int run(CLI::App& app, std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(&a[0]);
  int exit_code = kParsed;
  if (!parse(app, static_cast<int>(argv.size()), argv.data(), &exit_code)) return exit_code;
  return kParsed;
}

TEST(Cli, IntegerOptionsAreDecimalAndRangeChecked) {
  CLI::App app("", "t");
  uint8_t mission = 0;
  app.add_option("--mission", mission)->transform(integer(0, 255));
  EXPECT_EQ(run(app, {"t", "--mission", "010"}), kParsed);
  EXPECT_EQ(mission, 10u);
  for (const char* bad : {"0x10", "256", "-1", "18446744073709551616", "7z"}) {
    CLI::App again("", "t");
    again.add_option("--mission", mission)->transform(integer(0, 255));
    EXPECT_EQ(run(again, {"t", "--mission", bad}), 2) << bad;
  }
}

TEST(Cli, ARangeWiderThanTheTypeIsRefusedNotWrapped) {
  CLI::App app("", "t");
  uint8_t small = 0;
  app.add_option("--n", small)->transform(integer(0, 1000));
  EXPECT_EQ(run(app, {"t", "--n", "300"}), 2);
}

TEST(Cli, AnIntegerOptionWithoutTheDecimalReaderIsAnInternalError) {
  CLI::App app("", "t");
  uint64_t n = 0;
  app.add_option("--n", n)->check(CLI::Range(uint64_t{0}, uint64_t{10}));
  EXPECT_EQ(run(app, {"t", "--n", "1"}), 70);
  CLI::App with_sub("", "t");
  int m = 0;
  with_sub.add_subcommand("sub", "")->add_option("--m", m);
  EXPECT_EQ(run(with_sub, {"t", "sub", "--m", "1"}), 70);
}

TEST(Cli, TextAndRealOptionsNeedNoDecimalReader) {
  CLI::App app("", "t");
  std::string name;
  double x = 0;
  app.add_option("--name", name);
  app.add_option("--x", x)->check(real(0, 1));
  EXPECT_EQ(run(app, {"t", "--name", "a", "--x", "0.5"}), kParsed);
  EXPECT_EQ(x, 0.5);
}

}  // namespace
}  // namespace xd::cli
