// The one command-line style of the host programs (every xdtool command, xdiffuserd,
// xd_vehicle_sim): CLI11 (Debian libcli11-dev), every number with its range in --help and in
// the error, and exit code 2 for a usage error, 0 after --help. Host only (CLI11 throws).
//
// Integers: integer() below (xd/host/decimal.h), never CLI::Range alone. CLI11 2.1 reads
// integers with strtoull base 0 and no overflow check (2^64 becomes 2^64 - 1, -1 wraps, 010 is
// octal 8). parse() refuses to run a command that declares an integer option without it, so a
// new option cannot slip past. Reals: real(), which also refuses NaN (CLI::Range lets it through:
// every comparison with it is false).
#pragma once
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

#include "xd/host/decimal.h"

namespace xd::cli {

// Rejects nan and +-inf (CLI::Range lets NaN through: every comparison with it is false).
inline const CLI::Validator& finite() {
  static const CLI::Validator v(
      [](std::string& text) -> std::string {
        try {
          size_t used = 0;
          const double x = std::stod(text, &used);
          if (used != text.size()) return "Value " + text + " is not a number";
          if (!std::isfinite(x)) return "Value " + text + " is not finite";
        } catch (const std::exception&) {
          return "Value " + text + " is not a number";
        }
        return std::string();
      },
      "FINITE");
  return v;
}

// The name integer() gives its validator; parse() looks for it on every integer option.
constexpr const char* kIntegerValidatorName = "XD_DECIMAL";

// A whole decimal number in [lo, hi] (xd::host::parse_decimal: no sign, no other base, no
// suffix, overflow refused). A transform (option->transform(integer(...))): it rewrites the text
// without leading zeros, so that CLI11's own conversion reads the same number; a range wider than
// the option's type is refused by that conversion, never wrapped. Errors: "Value X not in range
// LO to HI", "Value X not in range LO to HI: decimal digits only".
inline CLI::Validator integer(uint64_t lo, uint64_t hi) {
  CLI::Validator v(
      [lo, hi](std::string& text) -> std::string {
        uint64_t x = 0;
        const std::string why = xd::host::parse_decimal(text, lo, hi, &x);
        if (!why.empty()) return why;
        text = std::to_string(x);
        return std::string();
      },
      "[" + std::to_string(lo) + " - " + std::to_string(hi) + "]");
  v.name(kIntegerValidatorName);
  return v;
}

// The first option of `app` or its subcommands that CLI11 would read as an integer but that has
// no integer() validator, or nullptr.
inline const CLI::Option* unchecked_integer_option(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    const std::string type = option->get_type_name();
    if (type.rfind("INT", 0) != 0 && type.rfind("UINT", 0) != 0) continue;
    try {
      option->get_validator(kIntegerValidatorName);
    } catch (const CLI::OptionNotFound&) {
      return option;
    }
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    if (const CLI::Option* option = unchecked_integer_option(*sub)) return option;
  }
  return nullptr;
}

// A finite number in [lo, hi] (the whole text a decimal or exponent number). Errors: "Value X
// is not finite", "Value X not in range LO to HI".
inline CLI::Validator real(double lo, double hi) {
  char range[96];
  std::snprintf(range, sizeof(range), "%g to %g", lo, hi);
  const std::string range_text = range;
  std::snprintf(range, sizeof(range), "[%g - %g]", lo, hi);
  return CLI::Validator(
      [lo, hi, range_text](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double x = std::strtod(text.c_str(), &end);
        if (text.empty() || *end != '\0') return "Value " + text + " is not a number";
        if (!std::isfinite(x)) return "Value " + text + " is not finite";
        if (errno == ERANGE || x < lo || x > hi) return "Value " + text + " not in range " + range_text;
        return std::string();
      },
      range);
}

// Parses; false when the caller must return *exit_code now (help printed: 0; a usage error
// printed as "<program>: <what>" with a pointer to --help: 2; an integer option declared without
// integer(): 70).
inline bool parse(CLI::App& app, int argc, char** argv, int* exit_code) {
  if (const CLI::Option* option = unchecked_integer_option(app)) {
    // A programming error, found by any run of the command (its tests run it).
    std::fprintf(stderr, "%s: internal error: integer option %s is not read by xd::cli::integer\n",
                 app.get_name().c_str(), option->get_name().c_str());
    *exit_code = 70;  // EX_SOFTWARE
    return false;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    *exit_code = 0;
    return false;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", app.get_name().c_str(), e.what());
    *exit_code = 2;
    return false;
  }
  return true;
}

// One command's parse: declares its options with add(app) on an app named `name`, then parses.
// Returns kParsed to go on, else the exit code to return now (0 after --help, 2 on an error).
constexpr int kParsed = -1;
template <typename Add>
int parse_command(const char* name, Add&& add, int argc, char** argv) {
  CLI::App app("", name);
  add(app);
  int exit_code = 0;
  return parse(app, argc, argv, &exit_code) ? kParsed : exit_code;
}

}  // namespace xd::cli
