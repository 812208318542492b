// xdtool: the host-side command line of xdiffuser.
#include <cstdio>
#include <cstring>

#include "commands.h"

namespace {

void print_help() {
  std::printf(
      "xdtool: host tools for the xdiffuser onboard planner\n\n"
      "usage: xdtool <command> [options]     (xdtool <command> --help for its options)\n\n"
      "commands:\n");
  for (const xd::tool::Command* c = xd::tool::kCommands; c->name != nullptr; ++c) {
    std::printf("  %-14s %s\n", c->name, c->summary);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    print_help();
    return argc < 2 ? 2 : 0;
  }
  for (const xd::tool::Command* c = xd::tool::kCommands; c->name != nullptr; ++c) {
    if (std::strcmp(argv[1], c->name) == 0) return c->run(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "xdtool: unknown command '%s' (see xdtool --help)\n", argv[1]);
  return 2;
}
