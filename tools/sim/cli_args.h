// Tiny "--name value" option reading shared by the sim subcommands, and a progress bar.
#pragma once
#include <stdint.h>

#include <string>

namespace xd::tool {

// The value after --name, or fallback when the option is absent. A flag given as the last
// argument without a value yields fallback too (the caller's validation then reports it).
const char* arg_value(int argc, char** argv, const char* name, const char* fallback = nullptr);
bool arg_flag(int argc, char** argv, const char* name);
// Rejects options outside `known` (a nullptr-terminated list); prints the offender.
bool args_known(int argc, char** argv, const char* const* known, const char* command);
// A whole decimal number in 0 .. 2^64 - 1; false for anything else (overflow included).
bool parse_u64(const char* text, uint64_t* out);

// "\r[#####.....]  45%  2250/5000 episodes  3.1 s" on stderr, redrawn at most per percent.
class ProgressBar {
 public:
  explicit ProgressBar(const char* unit);
  void update(uint64_t done, uint64_t total);

 private:
  const char* unit_;
  int last_percent_ = -1;
  double start_s_;
};

double monotonic_s();

}  // namespace xd::tool
