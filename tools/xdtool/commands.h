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
int run_can(int argc, char** argv);
// tools/sim (XD_TOOL_SIM): maze world, datasets, pictures
int run_gen_data(int argc, char** argv);
int run_plot(int argc, char** argv);
int run_demo(int argc, char** argv);
// tools/inspect (XD_TOOL_INSPECT): drone bridge world, viewpoints, covering tours
int run_gen_data_drone(int argc, char** argv);  // `gen-data --world drone-bridge`
int run_mission(int argc, char** argv);
int run_tour(int argc, char** argv);
int run_survey(int argc, char** argv);
// tools/learn (XD_TOOL_LEARN): LibTorch training, graph, export
int run_train_tdr(int argc, char** argv);
int run_build_graph(int argc, char** argv);
int run_train_denoiser(int argc, char** argv);
int run_export(int argc, char** argv);
int run_probe_denoiser(int argc, char** argv);
int run_unpack(int argc, char** argv);
int run_distill(int argc, char** argv);
// tools/eval (XD_TOOL_EVAL): closed-loop evaluation and the planner benchmark
int run_eval(int argc, char** argv);
int run_plan_bench(int argc, char** argv);
int run_map(int argc, char** argv);
int run_gen_data_map(int argc, char** argv);  // `gen-data --map`
// tools/make_pack (XD_TOOL_MAKE_PACK): a user's map to a pack (learn and eval in one process)
int run_make_pack(int argc, char** argv);

}  // namespace xd::tool
