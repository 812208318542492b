#include "run_state.h"

#include <cstring>
#include <vector>

#include "xd/host/decimal.h"

namespace xd::make_pack {
namespace {

constexpr const char* kMagic = "xdiffuser-make-pack";
constexpr uint64_t kVersion = 1;
constexpr uint64_t kMaxSteps = 100000000;

struct Field {
  const char* key;
  uint64_t hi;
  uint64_t RunState::*value;  // null: the stage
};

const Field kFields[] = {
    {"world_hash", UINT64_MAX, &RunState::world_hash},
    {"recipe_hash", UINT64_MAX, &RunState::recipe_hash},
    {"stage", kStageCount - 1, nullptr},
    {"tdr_early_steps", kMaxSteps, &RunState::tdr_early_steps},
    {"tdr_steps", kMaxSteps, &RunState::tdr_steps},
    {"denoiser_steps", kMaxSteps, &RunState::denoiser_steps},
    {"tdr_milli_steps_per_s", 1000000000000ull, &RunState::tdr_milli_steps_per_s},
    {"denoiser_milli_steps_per_s", 1000000000000ull, &RunState::denoiser_milli_steps_per_s},
    {"spent_ms", 1000000000000ull, &RunState::spent_ms},
};
constexpr size_t kFieldCount = sizeof(kFields) / sizeof(kFields[0]);

}  // namespace

const char* stage_name(Stage stage) {
  static const char* const kNames[kStageCount] = {"none",  "data",     "plan", "tdr-early", "tdr",
                                                  "graph", "denoiser", "pack", "check"};
  const uint32_t i = static_cast<uint32_t>(stage);
  return i < kStageCount ? kNames[i] : "?";
}

std::string format_run_state(const RunState& state) {
  std::string text = std::string(kMagic) + " " + std::to_string(kVersion) + "\n";
  for (const Field& f : kFields) {
    const uint64_t v = f.value != nullptr ? state.*f.value : static_cast<uint64_t>(state.stage);
    text += std::string(f.key) + " " + std::to_string(v) + "\n";
  }
  return text;
}

std::string parse_run_state(const char* text, size_t size, RunState* out) {
  RunState state;
  std::vector<bool> seen(kFieldCount, false);
  bool header = false;
  size_t line_no = 0;
  for (size_t pos = 0; pos < size;) {
    const char* end = static_cast<const char*>(std::memchr(text + pos, '\n', size - pos));
    const size_t len = end != nullptr ? static_cast<size_t>(end - (text + pos)) : size - pos;
    const std::string line(text + pos, len);
    pos += len + 1;
    ++line_no;
    const size_t space = line.find(' ');
    if (space == std::string::npos) return "line " + std::to_string(line_no) + ": not 'key value'";
    const std::string key = line.substr(0, space), value = line.substr(space + 1);
    uint64_t number = 0;
    if (!header) {
      if (key != kMagic) return "not a make-pack state file";
      const std::string why = host::parse_decimal(value, kVersion, kVersion, &number);
      if (!why.empty()) return "unsupported version: " + why;
      header = true;
      continue;
    }
    size_t i = 0;
    while (i < kFieldCount && key != kFields[i].key) ++i;
    if (i == kFieldCount) return "line " + std::to_string(line_no) + ": unknown key '" + key + "'";
    if (seen[i]) return "line " + std::to_string(line_no) + ": '" + key + "' given twice";
    const std::string why = host::parse_decimal(value, 0, kFields[i].hi, &number);
    if (!why.empty()) return "line " + std::to_string(line_no) + ": " + key + ": " + why;
    seen[i] = true;
    if (kFields[i].value != nullptr) {
      state.*kFields[i].value = number;
    } else {
      state.stage = static_cast<Stage>(number);
    }
  }
  if (!header) return "empty state file";
  for (size_t i = 0; i < kFieldCount; ++i) {
    if (!seen[i]) return std::string("missing key '") + kFields[i].key + "'";
  }
  if (state.tdr_early_steps > state.tdr_steps) return "tdr_early_steps is above tdr_steps";
  *out = state;
  return "";
}

}  // namespace xd::make_pack
