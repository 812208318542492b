// The one command-line style of the host programs (xdtool eval, xdiffuserd, xd_vehicle_sim):
// CLI11 (Debian libcli11-dev), every number with its range in --help and in the error, and
// exit code 2 for a usage error, 0 after --help. Host only (CLI11 throws).
#pragma once
#include <cmath>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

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

// Parses; false when the caller must return *exit_code now (help printed: 0; a usage error
// printed as "<program>: <what>" with a pointer to --help: 2).
inline bool parse(CLI::App& app, int argc, char** argv, int* exit_code) {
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

}  // namespace xd::cli
