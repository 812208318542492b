// xdtool eval --agents N (see multi_agent_eval.cc). argv as for run_eval.
#pragma once

namespace xd::tool {

int run_multi_agent_eval(int argc, char** argv);

}  // namespace xd::tool
