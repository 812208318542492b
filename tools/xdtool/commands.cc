#include "commands.h"

namespace xd::tool {

// One line per subcommand, in the order `xdtool --help` lists them.
// Each area adds its sources to xdtool and defines its XD_TOOL_<AREA> switch (tools/<area>/).
const Command kCommands[] = {
#if defined(XD_TOOL_SIM)
    {"demo", "run the end-to-end demo in the giant maze (success, timing, picture)", run_demo},
    {"gen-data", "generate an offline dataset in a maze (stitch, navigate, explore) or the drone bridge",
     run_gen_data},
    {"plot", "draw a maze with datasets, graphs and trajectories to SVG/PNG", run_plot},
#endif
#if defined(XD_TOOL_INSPECT)
    {"mission", "build a drone inspection mission: graph, POIs, CGAL viewpoints, tour, pictures",
     run_mission},
    {"tour", "covering tour on an IRIS instance: onboard anytime solver vs Held-Karp and CBC MILP", run_tour},
    {"survey", "fly drone inspection missions on a drone pack: coverage, contact, tour and plan latency",
     run_survey},
#endif
#if defined(XD_TOOL_LEARN)
    {"train-tdr", "train the temporal-distance representation (HILP/GAS loss)", run_train_tdr},
    {"build-graph", "build the kNN connectivity graph in TDR space", run_build_graph},
    {"train-denoiser", "train the compositional segment denoiser", run_train_denoiser},
    {"export", "quantize and write a planner pack", run_export},
    {"probe-denoiser", "research: train a denoiser architecture for a time budget, measure wall crossings",
     run_probe_denoiser},
    {"unpack", "a pack's int8 networks back to float files in a run directory", run_unpack},
    {"distill", "distill a pack's denoiser into a few-step student with the guidance folded in", run_distill},
#endif
#if defined(XD_TOOL_EVAL)
    {"eval", "evaluate a planner pack closed loop in the maze or on a map (success, latency, heap)",
     run_eval},
    {"map", "check a user's map (ROS map_server YAML, MovingAI), write random problems, draw it", run_map},
#endif
#if defined(XD_TOOL_MAKE_PACK)
    {"make-pack", "a user's map to a planner pack in one command, within a time budget", run_make_pack},
#endif
    {"can", "operator tools: encode a mission command for cansend, decode a candump log", run_can},
    {"inspect", "validate an xdiffuser file (pack, dataset) and list its sections", run_inspect},
    {"bench", "benchmark the int8 kernels against the float path (GOP/s, ratios)", run_bench},
    {nullptr, nullptr, nullptr},
};

}  // namespace xd::tool
