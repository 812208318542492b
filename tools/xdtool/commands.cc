#include "commands.h"

namespace xd::tool {

// One line per subcommand, in the order `xdtool --help` lists them.
const Command kCommands[] = {
    {"inspect", "validate an xdiffuser file (pack, dataset) and list its sections", run_inspect},
    {"bench", "benchmark the int8 kernels against the float path (GOP/s, ratios)", run_bench},
    {nullptr, nullptr, nullptr},
};

}  // namespace xd::tool
