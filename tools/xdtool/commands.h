// The subcommands of xdtool. Each lives in its own cmd_<name>.cc and is listed once in
// commands.cc. A command gets argv with argv[0] = its own name and returns the exit code.
#pragma once

namespace xd::tool {

struct Command {
  const char* name;
  const char* summary;  // one line for `xdtool --help`
  int (*run)(int argc, char** argv);
};

// The table, terminated by an entry with name == nullptr.
extern const Command kCommands[];

int run_bench(int argc, char** argv);
int run_inspect(int argc, char** argv);

}  // namespace xd::tool
