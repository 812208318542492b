// The progress file of a make-pack run directory (DIR/make-pack.state): which stages are done,
// the step plan chosen from the measured throughput, and the time spent so far, so that an
// interrupted run resumes where it stopped with the same plan (and so the same pack, as long as
// no stage had to be cut short for time). A text file of "key value" lines, every value a
// decimal number; the file is written atomically after every stage and every training piece.
// Host only. Parsing never crashes on any input (tests/fuzz/make_pack_state_fuzz.cc).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace xd::make_pack {

// The stages in their order; `stage` in RunState is the last one completed.
enum class Stage : uint32_t {
  kNone = 0,
  kData = 1,      // DIR/data.xdds
  kPlan = 2,      // the step plan below
  kTdrEarly = 3,  // DIR/tdr.ckpt at tdr_early_steps (gamma 0.99)
  kTdr = 4,       // DIR/tdr.xdfn at tdr_steps (the rest at gamma 0.999)
  kGraph = 5,     // DIR/graph.xdg
  kDenoiser = 6,  // DIR/denoiser.xdfn
  kPack = 7,      // DIR/pack.xdp (int8, parity checked)
  kCheck = 8,     // DIR/problems.json, DIR/check.txt; --out written
};
constexpr uint32_t kStageCount = 9;
const char* stage_name(Stage stage);

struct RunState {
  uint64_t world_hash = 0;   // the map's walls and bounds (a run belongs to one map)
  uint64_t recipe_hash = 0;  // the options that shape the result (data sizes, seed, budget, ...)
  Stage stage = Stage::kNone;
  uint64_t tdr_early_steps = 0, tdr_steps = 0, denoiser_steps = 0;
  uint64_t tdr_milli_steps_per_s = 0, denoiser_milli_steps_per_s = 0;  // the probes' rates x 1000
  uint64_t spent_ms = 0;                                               // wall time of every session so far
};

std::string format_run_state(const RunState& state);
// "" or the reason (unknown or repeated key, missing key, a value out of range, a bad line).
std::string parse_run_state(const char* text, size_t size, RunState* out);

}  // namespace xd::make_pack
