// The JSON problem file: round trip and clear rejection of malformed files.
#include <gtest/gtest.h>

#include <cstring>

#include "xd/sim/problems_json.h"
#include "xd/sim/tasks.h"

namespace xd::sim {
namespace {

Status parse(const char* text, ProblemFile* out, std::string* error) {
  return parse_problems_json(text, std::strlen(text), out, error);
}

TEST(ProblemsJson, RoundTripKeepsFloatsExactly) {
  ProblemFile f;
  f.maze = "giant";
  Pcg32 rng(1);
  for (int t = 1; t <= 5; ++t) {
    Problem p;
    ASSERT_EQ(sample_task_problem(MazeKind::kGiant, t, rng, &p), Status::kOk);
    f.problems.push_back(p);
  }
  f.problems.push_back({{1.5f, -0.25f}, {3.0f, 4.0f}, 0});
  const std::string text = write_problems_json(f);
  ProblemFile back;
  std::string error;
  ASSERT_EQ(parse_problems_json(text.data(), text.size(), &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.maze, "giant");
  ASSERT_EQ(back.problems.size(), f.problems.size());
  for (size_t k = 0; k < f.problems.size(); ++k) {
    EXPECT_EQ(back.problems[k].start.x, f.problems[k].start.x);
    EXPECT_EQ(back.problems[k].start.y, f.problems[k].start.y);
    EXPECT_EQ(back.problems[k].goal.x, f.problems[k].goal.x);
    EXPECT_EQ(back.problems[k].goal.y, f.problems[k].goal.y);
    EXPECT_EQ(back.problems[k].task, f.problems[k].task);
  }
}

TEST(ProblemsJson, AcceptsTheIssueExample) {
  ProblemFile f;
  std::string error;
  ASSERT_EQ(parse("{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0.5], \"goal\": [52, 36]}]}", &f, &error),
            Status::kOk)
      << error;
  EXPECT_EQ(f.problems[0].task, 0);
  EXPECT_EQ(f.problems[0].goal.x, 52.0f);
}

TEST(ProblemsJson, ACarFileHasAStartHeadingAndRoundTrips) {
  ProblemFile f;
  std::string error;
  ASSERT_EQ(parse("{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0.5, -1.25], \"goal\": [52, 36]},"
                  " {\"start\": [4, 0, 3.14159], \"goal\": [8, 8], \"task\": 2}]}",
                  &f, &error),
            Status::kOk)
      << error;
  EXPECT_TRUE(f.start_headings);
  ASSERT_EQ(f.problems.size(), 2u);
  EXPECT_TRUE(f.problems[0].has_start_heading);
  EXPECT_EQ(f.problems[0].start_heading_rad, -1.25f);
  EXPECT_EQ(f.problems[1].start_heading_rad, 3.14159f);
  EXPECT_EQ(f.problems[1].task, 2);
  const std::string text = write_problems_json(f);
  ProblemFile back;
  ASSERT_EQ(parse_problems_json(text.data(), text.size(), &back, &error), Status::kOk) << error;
  EXPECT_TRUE(back.start_headings);
  EXPECT_EQ(back.problems[1].start_heading_rad, 3.14159f);
  EXPECT_EQ(back.problems[0].start.y, 0.5f);
  // A point file has none.
  ASSERT_EQ(
      parse("{\"maze\": \"large\", \"problems\": [{\"start\": [0, 0], \"goal\": [4, 4]}]}", &back, &error),
      Status::kOk);
  EXPECT_FALSE(back.start_headings);
  EXPECT_FALSE(back.problems[0].has_start_heading);
}

TEST(ProblemsJson, AMapFrameFileHasNoMazeAndRoundTrips) {
  ProblemFile f;
  std::string error;
  ASSERT_EQ(parse("{\"problems\": [{\"start\": [-3.25, 7], \"goal\": [10.5, 2]}]}", &f, &error), Status::kOk)
      << error;
  EXPECT_EQ(f.maze, "");
  EXPECT_EQ(f.problems[0].start.x, -3.25f);
  const std::string text = write_problems_json(f);
  EXPECT_EQ(text.find("maze"), std::string::npos) << text;
  ProblemFile back;
  ASSERT_EQ(parse(text.c_str(), &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.problems[0].goal.x, 10.5f);
  EXPECT_EQ(back.maze, "");
}

TEST(ProblemsJson, RejectsMalformedFilesWithAClearMessage) {
  struct Case {
    const char* text;
    const char* message_part;
  };
  const Case cases[] = {
      {"", "not valid JSON"},
      {"[1, 2]", "top level"},
      {"{\"maze\": \"huge\", \"problems\": []}", "not medium, large or giant"},
      {"{\"maze\": 3, \"problems\": [{\"start\": [0, 0], \"goal\": [1, 1]}]}", "maze: expected a string"},
      {"{\"maze\": \"giant\"}", "problems: expected an array"},
      {"{\"maze\": \"giant\", \"problems\": []}", "1 to 100000"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0], \"goal\": [1, 1]}]}", "problems[0].start"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0], \"goal\": [1, \"a\"]}]}",
       "problems[0].goal"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0], \"goal\": [1, 1], \"task\": 7}]}", "task"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0], \"goal\": [1, 1], \"tsak\": 1}]}",
       "unknown key"},
      {"{\"maze\": \"giant\", \"maze\": \"large\", \"problems\": []}", "duplicate key"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0], \"goal\": [1, 1]}]} x",
       "byte 68: syntax error"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [1e999, 0], \"goal\": [1, 1]}]}", "number overflow"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0], \"goal\": [1, 1]}",
       "unexpected end of input; expected ']'"},
      // Car files: a heading on every start or none, within +-2 pi; goals have none.
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0, 1], \"goal\": [1, 1]}, {\"start\": [0, 0], "
       "\"goal\": [1, 1]}]}",
       "problems[1].start: no heading, unlike problems[0]"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0], \"goal\": [1, 1]}, {\"start\": [0, 0, 1], "
       "\"goal\": [1, 1]}]}",
       "problems[1].start: a heading, unlike problems[0]"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0, 7], \"goal\": [1, 1]}]}",
       "outside [-2 pi, 2 pi]"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0, 1, 2], \"goal\": [1, 1]}]}",
       "[x, y, heading_rad]"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0, \"n\"], \"goal\": [1, 1]}]}",
       "problems[0].start"},
      {"{\"maze\": \"giant\", \"problems\": [{\"start\": [0, 0, 1], \"goal\": [1, 1, 0]}]}",
       "problems[0].goal"},
  };
  for (const Case& c : cases) {
    ProblemFile f;
    std::string error;
    EXPECT_EQ(parse(c.text, &f, &error), Status::kCorrupt) << c.text;
    EXPECT_NE(error.find(c.message_part), std::string::npos) << c.text << " -> " << error;
  }
}

// 64 MiB of "0," is 32 Mi values (about 4 GB as trees): a document's value count is bounded, and
// the limit is met while parsing, before the tree is built.
TEST(ProblemsJson, RefusesMoreValuesThanTheLimit) {
  std::string text = "{\"maze\": \"giant\", \"problems\": [";
  const size_t zeros = (size_t{1} << 22) + 1;
  text.reserve(text.size() + 2 * zeros + 4);
  for (size_t i = 0; i < zeros; ++i) text += i ? ",0" : "0";
  text += "]}";
  ProblemFile f;
  std::string error;
  EXPECT_EQ(parse(text.c_str(), &f, &error), Status::kCorrupt);
  EXPECT_NE(error.find("more than 4194304 values"), std::string::npos) << error;
}

}  // namespace
}  // namespace xd::sim
