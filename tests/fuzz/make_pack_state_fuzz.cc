// Fuzzes the make-pack run-state reader (tools/make_pack/run_state.h). Whatever it accepts must
// round-trip: formatted and read again, it gives the same state; every refusal says why.
#include <stddef.h>
#include <stdint.h>

#include <string>

#include "run_state.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace xd::make_pack;
  RunState state;
  const std::string error = parse_run_state(reinterpret_cast<const char*>(data), size, &state);
  if (!error.empty()) return 0;
  const std::string text = format_run_state(state);
  RunState again;
  if (!parse_run_state(text.data(), text.size(), &again).empty()) __builtin_trap();
  if (format_run_state(again) != text) __builtin_trap();
  if (static_cast<uint32_t>(state.stage) >= kStageCount || state.tdr_early_steps > state.tdr_steps)
    __builtin_trap();
  return 0;
}
