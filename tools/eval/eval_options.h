// The sampler options `xdtool eval` and `xdtool eval --agents` share, declared once (CLI11,
// host/include/xd/host/cli.h: each with its range in --help and in the error).
#pragma once
#include <cstdint>
#include <string>

#include "xd/planners/xdiffuser_planner.h"
#include "xd/host/cli.h"

namespace xd::eval {

struct SamplerOptions {
  std::string precision = "int8";
  uint64_t candidates = 0;  // 0: not given (1; cd: 40)
  uint64_t ddim_steps = 0;  // 0: the pack's
  float guidance = planners::kPackGuidance;  // the pack's unless given

  uint64_t candidates_or_default(bool cd) const { return candidates != 0 ? candidates : (cd ? 40 : 1); }
  planners::Precision precision_value() const {
    return precision == "float" ? planners::Precision::kFloat : planners::Precision::kInt8;
  }
};

inline void add_sampler_options(CLI::App& app, SamplerOptions* o) {
  const planners::PlannerConfig caps;
  app.add_option("--precision", o->precision, "int8 | float")
      ->check(CLI::IsMember({"int8", "float"}))
      ->capture_default_str();
  app.add_option("--candidates", o->candidates, "samples per denoise (default 1; cd: 40, as CompDiffuser)")
      ->transform(cli::integer(1, caps.max_candidates));
  app.add_option("--ddim-steps", o->ddim_steps, "DDIM steps (0: the pack's)")
      ->transform(cli::integer(0, 1000))
      ->capture_default_str();
  app.add_option("--guidance", o->guidance,
                 "waypoint guidance eta in [0, 1] (default: the pack's, 0.8 for a 20-step teacher)")
      ->check(cli::real(0.0, 1.0));
}

}  // namespace xd::eval
