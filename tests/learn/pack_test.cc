// Planner pack and QuantizedMlp: validation of damaged packs, zero heap after configure,
// int8 vs float, kernel paths bit-identical, graph determinism. No LibTorch needed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "alloc_counter.h"
#include "pack_test_util.h"
#include "xd/planners/planner_pack.h"
#include "xd/planners/quantized_mlp.h"
#include "xd/rtcore/hash.h"

namespace xd::learn::test {
namespace {

using planners::PlannerPack;
using planners::QuantizedMlp;

class PackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    data_ = make_corridor_dataset(60, 200, 3);
    const PackInputs in = make_pack_inputs(data_, 5, true);
    ASSERT_EQ(build_pack(in, &bytes_, &report_), "");
  }
  sim::Dataset data_;
  std::vector<uint8_t> bytes_;
  PackReport report_;
};

TEST_F(PackTest, OpensAndExposesEverySection) {
  AlignedBytes b(bytes_);
  PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk) << pack.error();
  EXPECT_TRUE(pack.is_for_env("synthetic-corridor"));
  EXPECT_FALSE(pack.is_for_env("pointmaze-giant-stitch"));
  EXPECT_EQ(pack.graph().vertex_count, 300u);
  EXPECT_EQ(pack.graph().embed_dim, 16u);
  EXPECT_EQ(pack.alphas_cumprod().size(), 512u);
  EXPECT_EQ(pack.time_embedding().size(), 512u * 32u);
  EXPECT_EQ(pack.denoiser_info().input_dim, planners::denoiser::layout_for(2).input_dim);
  EXPECT_EQ(pack.golden_count(), 2u);
  // The graph is undirected: every edge u->v has v->u with the same cost.
  const planners::GraphView& g = pack.graph();
  for (uint32_t u = 0; u < g.vertex_count; ++u) {
    for (uint32_t e = g.row_offsets[u]; e < g.row_offsets[u + 1]; ++e) {
      const uint32_t v = g.neighbors[e];
      bool found = false;
      for (uint32_t f = g.row_offsets[v]; f < g.row_offsets[v + 1]; ++f) {
        found |= g.neighbors[f] == u && g.costs[f] == g.costs[e];
      }
      ASSERT_TRUE(found) << u << "->" << v;
    }
  }
  float raw[2] = {1.5f, 2.5f}, n[2], back[2];
  pack.normalize(raw, n);
  pack.denormalize(n, back);
  EXPECT_NEAR(back[0], raw[0], 1e-5f);
  EXPECT_NEAR(back[1], raw[1], 1e-5f);
}

TEST_F(PackTest, EveryTruncationIsRejected) {
  AlignedBytes b(bytes_);
  PlannerPack pack;
  for (size_t n = 0; n < bytes_.size(); n += (n < 512 ? 1 : 997)) {
    EXPECT_NE(pack.open(b.span(n)), Status::kOk) << "length " << n;
    EXPECT_FALSE(pack.is_open());
  }
}

TEST_F(PackTest, FlippedBytesAreRejected) {
  Pcg32 rng(17, 1);
  for (int i = 0; i < 200; ++i) {
    AlignedBytes b(bytes_);
    const size_t at = rng.bounded(static_cast<uint32_t>(bytes_.size()));
    b.data()[at] ^= static_cast<uint8_t>(1u << rng.bounded(8));
    PlannerPack pack;
    EXPECT_NE(pack.open(b.span()), Status::kOk) << "byte " << at;
  }
}

TEST_F(PackTest, WrongVersionAndMagicAreNamed) {
  AlignedBytes v(bytes_);
  store_le16(v.data() + 4, planners::kPackVersion + 1);
  reseal(v.data(), v.size);
  PlannerPack pack;
  EXPECT_EQ(pack.open(v.span()), Status::kUnsupportedVersion);
  AlignedBytes m(bytes_);
  m.data()[0] = 'Z';
  reseal(m.data(), m.size);
  EXPECT_EQ(pack.open(m.span()), Status::kBadMagic);
}

TEST_F(PackTest, StructuralDamageBehindValidCrcsIsRejected) {
  const size_t graph = section_offset(bytes_.data(), planners::kSectionGraph);
  const uint32_t v = load_le32(bytes_.data() + graph), sd = load_le32(bytes_.data() + graph + 4);
  const uint32_t ed = load_le32(bytes_.data() + graph + 8);
  const size_t offsets = graph + 16 + 4ull * v * (sd + ed);
  const size_t neighbors = offsets + 4ull * (v + 1);
  struct Edit {
    const char* what;
    size_t at;
    uint32_t value;
  } edits[] = {
      {"neighbor index past V", neighbors, v + 3},
      {"row offsets not from 0", offsets, 1},
      {"vertex count", graph, v + 1},
      {"NaN state", graph + 16, 0x7fc00000u},
      {"negative cost", neighbors + 4ull * load_le32(bytes_.data() + graph + 12), 0xbf800000u},
      {"meta state dim", section_offset(bytes_.data(), planners::kSectionMeta) + planners::kEnvNameBytes, 9},
      {"tdr layer count", section_offset(bytes_.data(), planners::kSectionTdr) + 4, 0},
      {"tdr layer in-dim", section_offset(bytes_.data(), planners::kSectionTdr) + planners::kNetHeaderBytes, 3},
      {"schedule T", section_offset(bytes_.data(), planners::kSectionSchedule), 100},
  };
  for (const Edit& e : edits) {
    AlignedBytes b(bytes_);
    store_le32(b.data() + e.at, e.value);
    reseal(b.data(), b.size);
    PlannerPack pack;
    const Status s = pack.open(b.span());
    EXPECT_NE(s, Status::kOk) << e.what;
    EXPECT_NE(std::string(pack.error()), "ok") << e.what;
  }
}

TEST_F(PackTest, MisalignedBufferIsRefused) {
  std::vector<uint32_t> words(bytes_.size() / 4 + 2);
  uint8_t* p = reinterpret_cast<uint8_t*>(words.data()) + 1;
  std::memcpy(p, bytes_.data(), bytes_.size());
  PlannerPack pack;
  EXPECT_EQ(pack.open(ByteSpan(p, bytes_.size())), Status::kInvalidArgument);
}

TEST_F(PackTest, QuantizedMlpRunsWithoutHeapAndMatchesFloat) {
  AlignedBytes b(bytes_);
  PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk);
  size_t need = 0;
  ASSERT_EQ(QuantizedMlp::arena_bytes(pack.denoiser_network(), 16, &need), Status::kOk);
  std::vector<uint8_t> buf(need);
  Arena arena(buf.data(), buf.size());
  QuantizedMlp mlp;
  ASSERT_EQ(mlp.configure(pack.denoiser_network(), arena, 16), Status::kOk);
  arena.seal();
  EXPECT_LE(arena.high_water_bytes(), need);
  planners::GoldenRecord g;
  ASSERT_EQ(pack.golden(1, &g), Status::kOk);
  ASSERT_EQ(g.network, planners::kSectionDenoiser);
  std::vector<float> q(g.float_output.size()), f(g.float_output.size());
  {
    xd::test::AllocCounter counter;
    ASSERT_EQ(mlp.run(g.input.data(), q.data(), g.batch), Status::kOk);
    ASSERT_EQ(mlp.run(g.input.data(), f.data(), g.batch, planners::Precision::kFloat), Status::kOk);
    EXPECT_EQ(counter.allocations(), 0u);
  }
  float max_ref = 0, err_q = 0, err_f = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    max_ref = std::fmax(max_ref, std::fabs(g.float_output[i]));
    err_q = std::fmax(err_q, std::fabs(q[i] - g.float_output[i]));
    err_f = std::fmax(err_f, std::fabs(f[i] - g.float_output[i]));
  }
  EXPECT_LT(err_f, 1e-4f * std::fmax(1.0f, max_ref));  // same float model, other summation order
  EXPECT_LT(err_q, 0.05f * std::fmax(1.0f, max_ref));   // int8 budget (docs/learning.md)
  EXPECT_FLOAT_EQ(err_q, g.int8_max_abs_error);          // the exporter measured the same thing
  EXPECT_EQ(mlp.run(g.input.data(), q.data(), 17), Status::kInvalidArgument);
}

TEST_F(PackTest, KernelPathsAreBitIdentical) {
  AlignedBytes b(bytes_);
  PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk);
  std::vector<uint8_t> buf(1 << 20);
  Arena arena(buf.data(), buf.size());
  QuantizedMlp ref, fast;
  ASSERT_EQ(ref.configure(pack.denoiser_network(), arena, 8), Status::kOk);
  ASSERT_EQ(fast.configure(pack.denoiser_network(), arena, 8), Status::kOk);
  ref.set_kernel_path(nn::KernelPath::kReference);
  planners::GoldenRecord g;
  ASSERT_EQ(pack.golden(1, &g), Status::kOk);
  std::vector<float> a(g.float_output.size()), c(g.float_output.size());
  ASSERT_EQ(ref.run(g.input.data(), a.data(), g.batch), Status::kOk);
  ASSERT_EQ(fast.run(g.input.data(), c.data(), g.batch), Status::kOk);
  EXPECT_EQ(fnv1a64(a.data(), a.size() * 4), fnv1a64(c.data(), c.size() * 4));
}

TEST_F(PackTest, ArenaFullIsReported) {
  AlignedBytes b(bytes_);
  PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk);
  std::vector<uint8_t> buf(256);
  Arena arena(buf.data(), buf.size());
  QuantizedMlp mlp;
  EXPECT_EQ(mlp.configure(pack.denoiser_network(), arena, 4), Status::kArenaFull);
  EXPECT_FALSE(mlp.configured());
  float x = 0, y = 0;
  EXPECT_EQ(mlp.run(&x, &y, 1), Status::kNotConfigured);
}

TEST(GraphDeterminism, SameDataAndSeedGiveTheSameGraph) {
  const sim::Dataset data = make_corridor_dataset(80, 200, 9);
  const PackInputs a = make_pack_inputs(data, 21, false);
  const PackInputs b = make_pack_inputs(data, 21, false);
  const PackInputs c = make_pack_inputs(data, 22, false);
  EXPECT_EQ(graph_hash(a.graph), graph_hash(b.graph));
  EXPECT_NE(graph_hash(a.graph), graph_hash(c.graph));
  std::vector<uint8_t> pa, pb;
  ASSERT_EQ(build_pack(a, &pa, nullptr), "");
  ASSERT_EQ(build_pack(b, &pb, nullptr), "");
  EXPECT_EQ(pa, pb);  // the whole pack is reproducible
}

TEST(GraphBuilder, AutoAlphaReachesOneComponent) {
  const sim::Dataset data = make_corridor_dataset(80, 200, 9);
  PackInputs in = make_pack_inputs(data, 3, false);
  const Limits lim = compute_limits(data);
  GraphOptions go;
  go.vertices_n = 400;
  go.knn_k = 30;
  go.alpha = 0.05f;  // far too small: many components
  go.auto_alpha = false;
  Graph fixed, autod;
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &fixed), "");
  EXPECT_GT(fixed.components, 1u);
  go.auto_alpha = true;
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &autod), "");
  EXPECT_EQ(autod.components, 1u);
  EXPECT_DOUBLE_EQ(autod.largest_share(), 1.0);
  EXPECT_GE(autod.alpha, fixed.alpha);
}

// An edge check refuses pairs at every alpha: no stored edge joins two refused states, the
// refusals are counted, and without a check the same pairs are edges.
TEST(GraphBuilder, RefusedPairsNeverBecomeEdges) {
  const sim::Dataset data = make_corridor_dataset(80, 200, 9);
  PackInputs in = make_pack_inputs(data, 3, false);
  const Limits lim = compute_limits(data);
  GraphOptions go;
  go.vertices_n = 300;
  go.knn_k = 20;
  go.alpha = 0.05f;
  go.auto_alpha = true;
  // A cut at x = 2 (the corridor runs from x = 0 to x = 4): pairs on opposite sides are refused.
  auto crosses = [](const float* a, const float* b) { return (a[0] < 2.0f) != (b[0] < 2.0f); };
  Graph free_graph, checked;
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &free_graph), "");
  go.edge_allowed = [&](const float* a, const float* b) { return !crosses(a, b); };
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &checked), "");
  auto crossing_edges = [&](const Graph& g) {
    uint32_t n = 0;
    for (uint32_t v = 0; v < g.vertex_count(); ++v) {
      for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) {
        n += crosses(&g.states[v * g.state_dim], &g.states[g.neighbors[e] * g.state_dim]) ? 1 : 0;
      }
    }
    return n;
  };
  EXPECT_GT(crossing_edges(free_graph), 0u);
  EXPECT_EQ(free_graph.refused_pairs, 0u);
  EXPECT_EQ(crossing_edges(checked), 0u);
  EXPECT_GT(checked.refused_pairs, 0u);
  EXPECT_GE(checked.components, 2u);  // the ladder cannot join the two sides
}

// The farthest position of the data from its nearest graph vertex (the graph's covering radius).
double covering_radius_m(const sim::Dataset& data, const Graph& g) {
  double worst = 0;
  for (size_t r = 0; r < data.rows(); r += 7) {
    const float* p = data.observation(r);
    double best = INFINITY;
    for (uint32_t v = 0; v < g.vertex_count(); ++v) {
      const float* q = &g.states[static_cast<size_t>(v) * g.state_dim];
      best = std::min(best, std::hypot(static_cast<double>(p[0]) - q[0], static_cast<double>(p[1]) - q[1]));
    }
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(GraphBuilder, SpreadSamplingCoversWhatUniformSamplingMisses) {
  const sim::Dataset data = make_corridor_dataset(80, 200, 9);
  PackInputs in = make_pack_inputs(data, 3, false);
  const Limits lim = compute_limits(data);
  GraphOptions go;
  go.vertices_n = 60;
  go.knn_k = 10;
  Graph uniform, spread, again, zero;
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &uniform), "");
  go.spread_share = 0.5f;
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &spread), "");
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &again), "");
  EXPECT_EQ(graph_hash(spread), graph_hash(again));
  EXPECT_NE(graph_hash(spread), graph_hash(uniform));
  const double r_uniform = covering_radius_m(data, uniform), r_spread = covering_radius_m(data, spread);
  std::printf("covering radius: uniform %.3f m, half spread %.3f m\n", r_uniform, r_spread);
  EXPECT_LT(r_spread, 0.8 * r_uniform);
  go.spread_share = 0.0f;  // share 0 is the uniform sample, bit for bit
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &zero), "");
  EXPECT_EQ(graph_hash(zero), graph_hash(uniform));
  go.spread_share = 1.0f;  // all by farthest points, from the pool's first row
  Graph all_spread;
  ASSERT_EQ(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &all_spread), "");
  EXPECT_EQ(all_spread.vertex_count(), go.vertices_n);
  EXPECT_LT(covering_radius_m(data, all_spread), r_uniform);
  go.spread_share = 1.5f;
  EXPECT_NE(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &zero), "");
  go.spread_share = NAN;
  EXPECT_NE(build_graph(data, in.tdr, lim.min.data(), lim.max.data(), go, &zero), "");
}

TEST(Schedule, CosineScheduleDecreasesInsideUnitInterval) {
  const std::vector<float> ac = cosine_alphas_cumprod(512);
  ASSERT_EQ(ac.size(), 512u);
  EXPECT_GT(ac.front(), 0.99f);
  EXPECT_LT(ac.back(), 1e-3f);
  for (size_t i = 1; i < ac.size(); ++i) EXPECT_LE(ac[i], ac[i - 1]);
}

// ---- The sampler section (SMPL, pack version 2).

TEST_F(PackTest, ATeacherPackCarriesTheFreeSampler) {
  AlignedBytes b(bytes_);
  PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk) << pack.error();
  EXPECT_EQ(pack.format_version(), planners::kPackVersion);
  EXPECT_FALSE(pack.sampler().fixed_schedule());
  EXPECT_FALSE(pack.sampler().guidance_folded);
}

class StudentPackTest : public PackTest {
 protected:
  void SetUp() override {
    PackTest::SetUp();
    ASSERT_EQ(build_student_pack(student_inputs(), &student_, &student_report_), "");
  }
  // A 3-step student of the fixture's teacher (its own denoiser stands in for a distilled one).
  StudentPackInputs student_inputs() const {
    const PackInputs in = make_pack_inputs(data_, 5, true);
    StudentPackInputs s;
    s.source = &bytes_;
    s.student = in.denoiser;
    s.calibration = in.denoiser_calibration;
    s.timesteps = {300, 120, 40};
    return s;
  }
  // The student with one 4-byte field of a section rewritten and the CRCs resealed.
  Status open_edited(uint32_t section, size_t at, uint32_t value, std::string* error) {
    AlignedBytes b(student_);
    store_le32(b.data() + section_offset(b.data(), section) + at, value);
    reseal(b.data(), b.size);
    PlannerPack pack;
    const Status s = pack.open(b.span());
    *error = pack.error();
    return s;
  }
  std::vector<uint8_t> student_;
  PackReport student_report_;
};

TEST_F(StudentPackTest, KeepsTheTeachersSectionsAndCarriesItsSchedule) {
  AlignedBytes b(student_), t(bytes_);
  PlannerPack pack, teacher;
  ASSERT_EQ(pack.open(b.span()), Status::kOk) << pack.error();
  ASSERT_EQ(teacher.open(t.span()), Status::kOk);
  const planners::PackSampler& smpl = pack.sampler();
  ASSERT_TRUE(smpl.fixed_schedule());
  EXPECT_TRUE(smpl.guidance_folded);
  ASSERT_EQ(smpl.step_count, 3u);
  EXPECT_EQ(smpl.timesteps[0], 300u);
  EXPECT_EQ(smpl.timesteps[1], 120u);
  EXPECT_EQ(smpl.timesteps[2], 40u);
  EXPECT_EQ(pack.meta().default_ddim_steps, 3u);
  EXPECT_EQ(smpl.guidance_scale, 0.8f) << "none stored: the teachers' eta";
  auto same = [](ByteSpan a, ByteSpan c) {
    return a.size() == c.size() && std::memcmp(a.data(), c.data(), a.size()) == 0;
  };
  EXPECT_TRUE(same(pack.tdr_network(), teacher.tdr_network()));
  EXPECT_EQ(pack.graph().vertex_count, teacher.graph().vertex_count);
  EXPECT_EQ(std::memcmp(pack.graph().states.data(), teacher.graph().states.data(),
                        teacher.graph().states.size() * sizeof(float)),
            0);
  EXPECT_EQ(std::memcmp(pack.alphas_cumprod().data(), teacher.alphas_cumprod().data(), 512 * sizeof(float)),
            0);
  EXPECT_EQ(pack.golden_count(), 2u);
  EXPECT_GT(student_report_.denoiser_max_abs_error, 0.0f);
  EXPECT_LE(student_report_.denoiser_max_abs_error, 0.05f * 4.0f);
}

TEST_F(StudentPackTest, ItsTunedGuidanceIsStoredAndRead) {
  StudentPackInputs s = student_inputs();
  s.guidance_scale = 0.95f;
  std::vector<uint8_t> tuned;
  ASSERT_EQ(build_student_pack(s, &tuned, nullptr), "");
  AlignedBytes b(tuned);
  PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk) << pack.error();
  EXPECT_EQ(pack.sampler().guidance_scale, 0.95f);
  s.guidance_scale = 1.5f;
  EXPECT_NE(build_student_pack(s, &tuned, nullptr), "") << "outside [0, 1]";
}

TEST_F(StudentPackTest, ADamagedSamplerSectionIsCorrupt) {
  const struct {
    const char* what;
    uint32_t section;
    size_t at;
    uint32_t value;
  } edits[] = {
      {"format", planners::kSectionSampler, 0, 2},
      {"unknown flag", planners::kSectionSampler, 4, 3},
      {"step count past the section", planners::kSectionSampler, 8, 4},
      {"step count over the cap", planners::kSectionSampler, 8, planners::kMaxSamplerSteps + 1},
      {"guidance scale above 1", planners::kSectionSampler, 12, 0x3fc00000u},   // 1.5f
      {"guidance scale negative", planners::kSectionSampler, 12, 0xbf800000u},  // -1.0f
      {"guidance scale NaN", planners::kSectionSampler, 12, 0x7fc00000u},
      {"timestep at T", planners::kSectionSampler, 16, 512},
      {"timesteps not decreasing", planners::kSectionSampler, 20, 300},
      {"timesteps increasing", planners::kSectionSampler, 24, 130},
      {"default steps not the schedule's", planners::kSectionMeta, planners::kEnvNameBytes + 40, 5},
  };
  for (const auto& e : edits) {
    std::string error;
    EXPECT_EQ(open_edited(e.section, e.at, e.value, &error), Status::kCorrupt) << e.what;
    EXPECT_EQ(error.rfind("SMPL", 0), 0u) << e.what << ": " << error;
  }
  // A free schedule cannot be folded (the teacher's SMPL with the folded flag set).
  AlignedBytes t(bytes_);
  store_le32(t.data() + section_offset(t.data(), planners::kSectionSampler) + 4,
             planners::kSamplerFlagGuidanceFolded);
  reseal(t.data(), t.size);
  PlannerPack pack;
  EXPECT_EQ(pack.open(t.span()), Status::kCorrupt);
}

TEST_F(StudentPackTest, VersionOneOpensWithoutASamplerAndVersionTwoNeedsOne) {
  // Version 1 is read as before: any SMPL section is not looked at, the sampler is the teacher's.
  AlignedBytes v1(student_);
  store_le16(v1.data() + 4, planners::kPackVersionNoSampler);
  reseal(v1.data(), v1.size);
  PlannerPack pack;
  ASSERT_EQ(pack.open(v1.span()), Status::kOk) << pack.error();
  EXPECT_EQ(pack.format_version(), planners::kPackVersionNoSampler);
  EXPECT_FALSE(pack.sampler().fixed_schedule());
  EXPECT_FALSE(pack.sampler().guidance_folded);
  // Version 2 without SMPL: the section table's entry renamed.
  AlignedBytes v2(student_);
  const uint16_t count = load_le16(v2.data() + 6);
  for (uint16_t i = 0; i < count; ++i) {
    uint8_t* entry = v2.data() + kBlobHeaderBytes + kBlobSectionEntryBytes * i;
    if (load_le32(entry) == planners::kSectionSampler) store_le32(entry, fourcc("SMPZ"));
  }
  reseal(v2.data(), v2.size);
  EXPECT_EQ(pack.open(v2.span()), Status::kNotFound);
  EXPECT_STREQ(pack.error(), "no SMPL section");
}

}  // namespace
}  // namespace xd::learn::test
