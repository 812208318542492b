#include "xd/sim/problems_json.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "xd/sim/json.h"

namespace xd::sim {
namespace {

constexpr size_t kMaxProblems = 100000;

Status reject(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return Status::kCorrupt;
}

constexpr double kTwoPi = 6.283185307179586;

// [x, y], or with heading != nullptr also [x, y, heading] (*heading: whether it had one).
bool read_point(const json::Value& v, Vec2* out, bool* heading = nullptr, float* heading_rad = nullptr) {
  const size_t n = v.items.size();
  if (v.type != json::Type::kArray || !(n == 2 || (n == 3 && heading != nullptr))) return false;
  for (const json::Value& c : v.items) {
    if (c.type != json::Type::kNumber) return false;
  }
  const float x = static_cast<float>(v.items[0].number);
  const float y = static_cast<float>(v.items[1].number);
  if (!std::isfinite(x) || !std::isfinite(y)) return false;
  *out = {x, y};
  if (heading != nullptr) {
    *heading = n == 3;
    *heading_rad = n == 3 ? static_cast<float>(v.items[2].number) : 0.0f;
    if (n == 3 && !std::isfinite(*heading_rad)) return false;
  }
  return true;
}

}  // namespace

Status parse_problems_json(const char* text, size_t size, ProblemFile* out, std::string* error) {
  if (out == nullptr) return Status::kInvalidArgument;
  json::Value root;
  std::string why;
  if (!json::parse(text, size, &root, &why)) return reject(error, "not valid JSON: " + why);
  if (root.type != json::Type::kObject) return reject(error, "the top level must be an object");
  for (const auto& m : root.members) {
    if (m.first != "maze" && m.first != "problems") return reject(error, "unknown key \"" + m.first + "\"");
  }
  const json::Value* maze = root.find("maze");
  if (maze != nullptr && maze->type != json::Type::kString) return reject(error, "maze: expected a string");
  if (maze != nullptr && maze->string != "medium" && maze->string != "large" && maze->string != "giant") {
    return reject(error, "maze: \"" + maze->string + "\" is not medium, large or giant");
  }
  const json::Value* problems = root.find("problems");
  if (problems == nullptr || problems->type != json::Type::kArray) return reject(error, "problems: expected an array");
  if (problems->items.empty() || problems->items.size() > kMaxProblems) {
    return reject(error, "problems: expected 1 to 100000 entries");
  }
  ProblemFile result;
  if (maze != nullptr) result.maze = maze->string;
  for (size_t k = 0; k < problems->items.size(); ++k) {
    const json::Value& p = problems->items[k];
    const std::string where = "problems[" + std::to_string(k) + "]";
    if (p.type != json::Type::kObject) return reject(error, where + ": expected an object");
    for (const auto& m : p.members) {
      if (m.first != "start" && m.first != "goal" && m.first != "task") {
        return reject(error, where + ": unknown key \"" + m.first + "\"");
      }
    }
    Problem problem;
    const json::Value* start = p.find("start");
    const json::Value* goal = p.find("goal");
    if (start == nullptr ||
        !read_point(*start, &problem.start, &problem.has_start_heading, &problem.start_heading_rad)) {
      return reject(error,
                    where + ".start: expected [x, y] or, for a car, [x, y, heading_rad] with finite numbers");
    }
    if (k == 0) result.start_headings = problem.has_start_heading;
    if (problem.has_start_heading != result.start_headings) {
      return reject(error, where + ".start: " + (result.start_headings ? "no heading" : "a heading") +
                               ", unlike problems[0] (every start has a heading, or none does)");
    }
    if (std::fabs(problem.start_heading_rad) > kTwoPi) {
      char heading[32];
      std::snprintf(heading, sizeof(heading), "%.9g", static_cast<double>(problem.start_heading_rad));
      return reject(error, where + ".start: the heading " + heading + " rad is outside [-2 pi, 2 pi]");
    }
    if (goal == nullptr || !read_point(*goal, &problem.goal)) {
      return reject(error, where + ".goal: expected [x, y] with two finite numbers");
    }
    if (const json::Value* task = p.find("task")) {
      if (task->type != json::Type::kNumber || task->number != std::floor(task->number) || task->number < 0 ||
          task->number > 5) {
        return reject(error, where + ".task: expected an integer 0..5");
      }
      problem.task = static_cast<int>(task->number);
    }
    result.problems.push_back(problem);
  }
  *out = std::move(result);
  return Status::kOk;
}

std::string write_problems_json(const ProblemFile& file) {
  // float as the number type: each coordinate is written as the shortest text that reads back
  // as the same float (1.1, not 1.100000023841858).
  using FloatJson = nlohmann::basic_json<nlohmann::ordered_map, std::vector, std::string, bool, std::int64_t,
                                         std::uint64_t, float>;
  FloatJson problems = FloatJson::array();
  for (const Problem& p : file.problems) {
    FloatJson j;
    j["start"] = {p.start.x, p.start.y};
    if (p.has_start_heading) j["start"].push_back(p.start_heading_rad);
    j["goal"] = {p.goal.x, p.goal.y};
    if (p.task != 0) j["task"] = p.task;
    problems.push_back(std::move(j));
  }
  FloatJson root;
  if (!file.maze.empty()) root["maze"] = file.maze;
  root["problems"] = std::move(problems);
  return root.dump(2, ' ', false, FloatJson::error_handler_t::replace) + "\n";
}

}  // namespace xd::sim
