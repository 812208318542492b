// The inspect commands' inputs: decimal fields, the survey's counts, the tour's POI list, the
// bridge seed of an env, the mission's k-NN options, the IRIS text and the atomic output file.
#include "xd/inspect/inputs.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cfloat>
#include <cstdio>
#include <string>
#include <vector>

#include "xd/inspect/iris.h"
#include "xd/inspect/output_file.h"

namespace xd::inspect {
namespace {

std::string slurp(const std::string& path) {
  std::string out;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
    std::fclose(f);
  }
  return out;
}

TEST(ParseDecimal, DigitsOnlyInRangeNoOverflow) {
  uint64_t v = 0;
  EXPECT_TRUE(parse_decimal("010", 0, 100, &v));
  EXPECT_EQ(v, 10u);  // decimal, not octal
  EXPECT_TRUE(parse_decimal("18446744073709551615", 0, UINT64_MAX, &v));
  EXPECT_EQ(v, UINT64_MAX);
  for (const char* bad : {"", "18446744073709551616", "-1", "+1", " 1", "1 ", "0x10", "1e3", "1.0"}) {
    EXPECT_FALSE(parse_decimal(bad, 0, UINT64_MAX, &v)) << bad;
  }
  EXPECT_FALSE(parse_decimal("129", 1, 128, &v));
  EXPECT_FALSE(parse_decimal("0", 1, 128, &v));
}

// GIVEN the survey's --pois text WHEN it is empty, has an empty item or a repeat THEN it is
// refused with a reason (an empty list crashed the survey).
TEST(CountList, RefusesEmptyListsItemsAndRepeats) {
  std::vector<uint32_t> out;
  std::string error;
  ASSERT_TRUE(parse_count_list("4,8,128", 1, 128, &out, &error)) << error;
  EXPECT_EQ(out, (std::vector<uint32_t>{4, 8, 128}));
  EXPECT_FALSE(parse_count_list("", 1, 128, &out, &error));
  EXPECT_NE(error.find("empty list"), std::string::npos) << error;
  for (const char* bad : {",", "4,", ",4", "4,,8"}) {
    EXPECT_FALSE(parse_count_list(bad, 1, 128, &out, &error)) << bad;
    EXPECT_NE(error.find("empty item"), std::string::npos) << error;
  }
  EXPECT_FALSE(parse_count_list("4,8,4", 1, 128, &out, &error));
  EXPECT_NE(error.find("4 is listed twice"), std::string::npos) << error;
  EXPECT_FALSE(parse_count_list("4,0", 1, 128, &out, &error));
  EXPECT_NE(error.find("'0' is not a count in 1..128"), std::string::npos) << error;
}

// GIVEN the tour's --poi-list WHEN an id repeats THEN it is refused naming both lines (a
// repeat became an empty group counted as unreachable).
TEST(PoiIdList, KeepsOrderRefusesRepeatsAndStrangers) {
  const std::string repeated = slurp(std::string(XD_INSPECT_INPUTS) + "/poi_list_repeated_id.txt");
  ASSERT_FALSE(repeated.empty());
  std::vector<uint32_t> out;
  std::string error;
  EXPECT_FALSE(parse_poi_id_list(repeated, 3, &out, &error));
  EXPECT_NE(error.find("line 4: POI 0 is already listed on line 2"), std::string::npos) << error;
  ASSERT_TRUE(parse_poi_id_list("2\r\n0\n\n 1\t", 3, &out, &error)) << error;
  EXPECT_EQ(out, (std::vector<uint32_t>{2, 0, 1}));
  EXPECT_FALSE(parse_poi_id_list("3", 3, &out, &error));
  EXPECT_NE(error.find("(0..2)"), std::string::npos) << error;
  EXPECT_FALSE(parse_poi_id_list(" \n\n", 3, &out, &error));
  EXPECT_FALSE(parse_poi_id_list(std::string("1\0", 2), 3, &out, &error));
  EXPECT_FALSE(parse_poi_id_list("0", 0, &out, &error));  // an instance without POIs
}

TEST(BridgeSeedOfEnv, OnlyTheDroneBridgeNames) {
  uint64_t seed = 0;
  EXPECT_TRUE(bridge_seed_of_env("drone-bridge-s1", &seed));
  EXPECT_EQ(seed, 1u);
  EXPECT_TRUE(bridge_seed_of_env("drone-bridge-s18446744073709551615", &seed));
  EXPECT_EQ(seed, UINT64_MAX);
  for (const char* bad : {"drone-bridge", "drone-bridge-s", "drone-bridge-s1x", "drone-bridge-s-1", "drone",
                          "pointmaze-medium-stitch", "xdrone-bridge-s1"}) {
    EXPECT_FALSE(bridge_seed_of_env(bad, &seed)) << bad;
  }
}

// GIVEN mission options each in range WHEN K >= N or N > rows THEN refused (K > N read and
// wrote out of bounds); K = N - 1 gives every vertex all the others.
TEST(KnnGraphOptions, CheckedTogether) {
  std::string error;
  EXPECT_FALSE(check_knn_graph_options(20, 21, 100, &error));
  EXPECT_NE(error.find("--knn 21 needs 1 <= K < --vertices 20"), std::string::npos) << error;
  EXPECT_FALSE(check_knn_graph_options(3, 3, 100, &error));
  EXPECT_FALSE(check_knn_graph_options(200, 5, 100, &error));
  EXPECT_NE(error.find("more than the dataset's 100 rows"), std::string::npos) << error;
  EXPECT_FALSE(check_knn_graph_options(1, 1, 100, &error));
  EXPECT_TRUE(check_knn_graph_options(20, 19, 20, &error)) << error;
  const float xyz[] = {0, 0, 0, 1, 0, 0, 3, 0, 0, 0, 2, 0};
  const std::vector<KnnCandidate> c = knn_candidates(xyz, 4, 3);
  ASSERT_EQ(c.size(), 12u);
  EXPECT_EQ(c[0].to, 1u);  // nearest first
  EXPECT_EQ(c[1].to, 3u);
  EXPECT_EQ(c[2].to, 2u);
  for (const KnnCandidate& k : c) EXPECT_NE(k.from, k.to);
  EXPECT_TRUE(knn_candidates(xyz, 4, 4).empty());  // K >= n: nothing, never out of bounds
}

Status parse(const std::string& vertex, const std::string& edge, IrisInstance* out, std::string* error) {
  return parse_iris(vertex, edge, nullptr, "t", out, error);
}

TEST(IrisText, ParsesTheNamedInputsAndRefusesBadLines) {
  const std::string dir = XD_INSPECT_INPUTS;
  IrisInstance inst;
  std::string error;
  ASSERT_EQ(read_iris(dir + "/ring5", &inst, &error), Status::kOk) << error;
  EXPECT_EQ(inst.vertex_count, 5u);
  EXPECT_EQ(inst.poi_count, 3u);
  EXPECT_EQ(inst.undirected_edge_count(), 5u);
  EXPECT_TRUE(inst.conf.empty());
  EXPECT_EQ(parse("0 0 0\n0 0 0\n", "", &inst, &error), Status::kCorrupt);  // id repeated
  EXPECT_NE(error.find("t_vertex:2"), std::string::npos) << error;
  EXPECT_EQ(parse("0 0\n", "", &inst, &error), Status::kCorrupt);
  EXPECT_EQ(parse("0 0 0 +1\n", "", &inst, &error), Status::kCorrupt);  // POI ids are decimal digits
  EXPECT_EQ(parse("0 0 0 16777216\n", "", &inst, &error), Status::kCorrupt);
  EXPECT_EQ(parse("", "", &inst, &error), Status::kCorrupt);
  EXPECT_EQ(parse("0 0 0\n1 0 0\n", "0 1 nan\n", &inst, &error), Status::kCorrupt);
  EXPECT_EQ(parse("0 0 0\n1 0 0\n", "0 1 -1\n", &inst, &error), Status::kCorrupt);
  EXPECT_EQ(parse("0 0 0\n1 0 0\n", "0 1 1e39\n", &inst, &error), Status::kCorrupt);  // not a float
  EXPECT_EQ(parse("0 0 0\n1 0 0\n", "0 2 1\n", &inst, &error), Status::kCorrupt);
  // A self-loop is dropped; blank lines and tabs are fine.
  ASSERT_EQ(parse("\n0\t0 0 1\n\n1 0 0\n", "0 0 1\n0 1 1 1 0 0 2.5\n", &inst, &error), Status::kOk) << error;
  EXPECT_EQ(inst.undirected_edge_count(), 1u);
  EXPECT_FLOAT_EQ(inst.costs[0], 2.5f);
}

// GIVEN weights each finite but near FLT_MAX WHEN read THEN refused: their sums overflowed the
// solver to inf, which landed in the JSON. Just under the limit they are accepted.
TEST(IrisText, WeightSumsBeyondTheSolverLimitAreRefused) {
  const std::string dir = XD_INSPECT_INPUTS;
  IrisInstance inst;
  std::string error;
  EXPECT_EQ(read_iris(dir + "/float_max_weights", &inst, &error), Status::kCorrupt);
  EXPECT_NE(error.find("float_max_weights_edge:1: the edge weights sum to more than 1e+30"),
            std::string::npos)
      << error;
  ASSERT_EQ(parse("0 0 0\n1 0 0\n2 0 0\n", "0 1 2e29\n1 2 2e29\n", &inst, &error), Status::kOk) << error;
  EXPECT_EQ(planners::validate_cost_graph(inst.graph()), Status::kOk);
  EXPECT_EQ(parse("0 0 0\n1 0 0\n2 0 0\n", "0 1 3e29\n1 2 3e29\n", &inst, &error), Status::kCorrupt);
}

TEST(IrisText, FormatParseRoundTrip) {
  IrisInstance inst;
  std::string error;
  ASSERT_EQ(parse("0 0 0 2\n1 0 0 0 1\n2 0 0\n", "0 1 0.1\n0 2 1e-7\n1 2 3.25\n", &inst, &error),
            Status::kOk);
  inst.conf = {{1.5f, -2.0f}, {0.0f}, {3.0f}};
  const IrisText text = format_iris(inst);
  ASSERT_TRUE(text.has_conf);
  IrisInstance back;
  const std::string_view conf(text.conf);
  ASSERT_EQ(parse_iris(text.vertex, text.edge, &conf, "rt", &back, &error), Status::kOk) << error;
  EXPECT_EQ(back.vertex_pois, inst.vertex_pois);
  EXPECT_EQ(back.neighbors, inst.neighbors);
  EXPECT_EQ(back.costs, inst.costs);  // %.9g: every float exactly
  EXPECT_EQ(back.conf, inst.conf);
}

// GIVEN a POI selected twice WHEN grouped THEN both groups hold its viewers (was: the second
// entry overwrote the first and left an empty group).
TEST(GroupsForPois, RepeatedAndUnknownIds) {
  IrisInstance inst;
  std::string error;
  ASSERT_EQ(parse("0 0 0\n1 0 0 0\n2 0 0 0 1\n", "0 1 1\n1 2 1\n", &inst, &error), Status::kOk);
  const GroupSet g = groups_for_pois(inst, {0, 1, 0, 7});
  EXPECT_EQ(g.offsets, (std::vector<uint32_t>{0, 2, 3, 5, 5}));
  EXPECT_EQ(g.members, (std::vector<uint32_t>{1, 2, 2, 1, 2}));
  EXPECT_EQ(planners::validate_vertex_groups(g.view(), inst.vertex_count), Status::kOk);
}

// GIVEN an output path WHEN the directory is missing THEN open() fails at once; a device's
// failed write is reported; a commit replaces the old file whole; an abandoned file leaves no trace.
TEST(AtomicOutputFile, OpensFirstCommitsWholeCleansUp) {
  const std::string dir = ::testing::TempDir() + "atomic_output_" + std::to_string(getpid());
  ASSERT_EQ(mkdir(dir.c_str(), 0755), 0);
  const std::string path = dir + "/out.json";
  std::string error;
  {
    AtomicOutputFile f;
    EXPECT_FALSE(f.open(dir + "/missing/out.json", &error));
    EXPECT_NE(error.find("cannot create a temporary file beside it"), std::string::npos) << error;
    ASSERT_TRUE(f.open("/dev/full", &error)) << error;  // a device: written in place
    EXPECT_FALSE(f.commit("x", &error));
    EXPECT_NE(error.find("/dev/full: cannot write"), std::string::npos) << error;
    EXPECT_FALSE(f.open(dir, &error));
  }
  ASSERT_TRUE(write_file_atomically(path, "old\n", 4, &error)) << error;
  {
    AtomicOutputFile f;
    ASSERT_TRUE(f.open(path, &error)) << error;
    EXPECT_EQ(slurp(path), "old\n");  // untouched until the commit
    // Abandoned here: the temporary goes, the old file stays.
  }
  EXPECT_EQ(slurp(path), "old\n");
  AtomicOutputFile f;
  ASSERT_TRUE(f.open(path, &error)) << error;
  ASSERT_TRUE(f.commit(std::string("new\n"), &error)) << error;
  EXPECT_EQ(slurp(path), "new\n");
  struct stat st;
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  EXPECT_FALSE(f.commit(std::string("again"), &error));  // once
  ASSERT_EQ(unlink(path.c_str()), 0);
  EXPECT_EQ(rmdir(dir.c_str()), 0) << "a temporary file was left in " << dir;
}

}  // namespace
}  // namespace xd::inspect
