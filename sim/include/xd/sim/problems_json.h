// The JSON problem file that the evaluator reads and the tools write:
//
//   {"maze": "giant", "problems": [{"start": [x, y], "goal": [x, y], "task": 1}, ...]}
//   {"problems": [{"start": [x, y], "goal": [x, y]}, ...]}      (a user's map: map-frame metres)
//
// maze is "medium", "large" or "giant", or absent for a file in a map's frame (maze = "");
// problems has 1 .. 100000 entries; start and goal are
// two finite numbers (metres); task (optional) is an integer 0..5 (0 = not an OGBench task).
// A car's file gives every start a third number, the heading in radians within [-2 pi, 2 pi]:
//
//   {"maze": "giant", "problems": [{"start": [x, y, heading_rad], "goal": [x, y]}, ...]}
//
// Either every start has a heading or none does (ProblemFile::start_headings).
// Any other key, a missing key or a wrong type is an error: typos must not pass silently.
// Whether the points lie in free space is the maze's business: see validate_problem (tasks.h).
// Host-only (allocates). Never throws.
#pragma once
#include <stddef.h>

#include <string>
#include <vector>

#include "xd/rtcore/status.h"
#include "xd/sim/problem.h"

namespace xd::sim {

struct ProblemFile {
  std::string maze;
  std::vector<Problem> problems;
  bool start_headings = false;  // a car's file: every start has a heading
};

// kCorrupt with *error = "<what>: <why>" (e.g. "problems[3].goal: expected [x, y]") for any
// malformed input. The writer writes a heading for a problem with has_start_heading.
Status parse_problems_json(const char* text, size_t size, ProblemFile* out, std::string* error);
std::string write_problems_json(const ProblemFile& file);

}  // namespace xd::sim
