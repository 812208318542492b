// End to end in seconds on the synthetic corridor: train the TDR and the denoiser with
// LibTorch (tiny sizes), check what the TDR learned (rank correlation with the true arc-length
// distance; the two legs on either side of the wall come out far apart), build the graph,
// export a pack, and check int8 parity against the LibTorch golden rows.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <unistd.h>
#include <string>

#include <unistd.h>

#include "graph_builder.h"
#include "pack_export.h"
#include "pack_test_util.h"
#include "parity_check.h"
#include "quantizer.h"
#include "schedule.h"
#include "trainers.h"
#include "xd/planners/denoiser_layout.h"

namespace xd::learn::test {
namespace {

class LearnSmoke : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One directory per process: CTest runs each test of this suite as its own process, in
    // parallel, and a shared directory would be removed under a running neighbour.
    dir_ = new std::string(std::filesystem::temp_directory_path() / ("xd_learn_smoke_" + std::to_string(getpid())));
    std::filesystem::remove_all(*dir_);
    std::filesystem::create_directories(*dir_);
    data_ = new sim::Dataset(make_corridor_dataset(300, 200, 11));
    TdrTrainOptions t;
    t.common.steps = 4000;
    t.common.batch = 256;
    t.common.out_dir = *dir_;
    t.common.quiet = true;
    t.width = 64;
    t.depth = 2;
    t.dim = 16;
    phi_ = new FloatNet;
    tdr_error_ = new std::string(train_tdr(*data_, t, phi_));
    DenoiserTrainOptions d;
    d.common.steps = 300;
    d.common.batch = 64;
    d.common.out_dir = *dir_;
    d.common.quiet = true;
    d.width = 64;
    d.blocks = 2;
    denoiser_ = new FloatNet;
    denoiser_error_ = new std::string(train_denoiser(*data_, d, denoiser_));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete data_;
    delete phi_;
    delete denoiser_;
    delete tdr_error_;
    delete denoiser_error_;
  }
  static void TdrTracksTrueTemporalDistance();
  static void StatesAcrossTheWallComeOutFarApart();
  static void ExportedPackPassesInt8ParityWithLibTorch();
  static void ResumeContinuesFromTheCheckpoint();
  static void DistilledStudentPackPlansItsOwnSchedule();
  static void FakeQuantForwardTracksTheInt8Network();
  static void QuantAwareFineTuningLowersTheInt8Error();
  static void QuantAwareOptionsOffChangeNothing();
  static std::vector<uint8_t> teacher_pack();
  // Denoiser input rows from a stream of their own (not the calibration or golden rows).
  static std::vector<float> sample_rows(const Limits& lim, uint32_t rows) {
    const std::vector<float> ac = cosine_alphas_cumprod(planners::denoiser::kDiffusionSteps);
    const std::vector<float> emb =
        sinusoidal_time_embedding(planners::denoiser::kDiffusionSteps, planners::denoiser::kTimeEmbedDim);
    Pcg32 rng(4242, 31);
    Gaussian gauss;
    DenoiserBatch batch;
    sample_denoiser_batch(*data_, lim, static_cast<uint32_t>(data_->episodes()), ac, emb, rows, rng, gauss,
                          &batch);
    return batch.input;
  }
  static float tdr_distance(float ax, float ay, float bx, float by) {
    const Limits lim = compute_limits(*data_);
    float in[4], raw[4] = {ax, ay, bx, by}, z[64];
    normalize_row(lim, raw, in);
    normalize_row(lim, raw + 2, in + 2);
    phi_->forward(in, 2, z);
    double d2 = 0;
    for (uint32_t k = 0; k < phi_->output_dim(); ++k) d2 += std::pow(z[k] - z[phi_->output_dim() + k], 2);
    return static_cast<float>(std::sqrt(d2));
  }
  static std::string* dir_;
  static sim::Dataset* data_;
  static FloatNet* phi_;
  static FloatNet* denoiser_;
  static std::string* tdr_error_;
  static std::string* denoiser_error_;
};
std::string* LearnSmoke::dir_;
sim::Dataset* LearnSmoke::data_;
FloatNet* LearnSmoke::phi_;
FloatNet* LearnSmoke::denoiser_;
std::string* LearnSmoke::tdr_error_;
std::string* LearnSmoke::denoiser_error_;

void LearnSmoke::TdrTracksTrueTemporalDistance() {
  ASSERT_EQ(*tdr_error_, "");
  // True distance = arc length along the corridor (the test knows the world; phi does not).
  Pcg32 rng(5, 5);
  std::vector<double> tdr, arc;
  for (int i = 0; i < 400; ++i) {
    const size_t a = rng.bounded(static_cast<uint32_t>(data_->rows())), b = rng.bounded(static_cast<uint32_t>(data_->rows()));
    const float* sa = data_->observation(a);
    const float* sb = data_->observation(b);
    tdr.push_back(tdr_distance(sa[0], sa[1], sb[0], sb[1]));
    arc.push_back(std::fabs(corridor_arc_m(sa[0], sa[1]) - corridor_arc_m(sb[0], sb[1])));
  }
  const double rho = spearman(tdr, arc);
  std::printf("corridor: spearman(TDR distance, arc distance) = %.3f\n", rho);
  EXPECT_GT(rho, 0.8);
}

void LearnSmoke::StatesAcrossTheWallComeOutFarApart() {
  ASSERT_EQ(*tdr_error_, "");
  // (0, 0.5) and (4, 0.5): 4 m apart through the wall, 11 m (~55 steps) along the corridor.
  // (0, 0.5) and (0, 4): 3.5 m apart in the plane and along the corridor.
  const float across = tdr_distance(0.0f, 0.5f, 4.0f, 0.5f);
  const float along = tdr_distance(0.0f, 0.5f, 0.0f, 4.0f);
  std::printf("corridor: TDR across the wall %.2f, same distance along the corridor %.2f\n", across, along);
  EXPECT_GT(across, 1.4f * along);  // measured 1.65 (16.9 vs 10.2) at 4000 steps
}

std::vector<uint8_t> LearnSmoke::teacher_pack() {
  PackInputs in = make_pack_inputs(*data_, 1, false);
  in.tdr = *phi_;
  in.denoiser = *denoiser_;
  const Limits lim = compute_limits(*data_);
  GraphOptions go;
  go.vertices_n = 500;
  go.knn_k = 30;
  if (!build_graph(*data_, *phi_, lim.min.data(), lim.max.data(), go, &in.graph).empty()) return {};
  in.meta.tdr_dim = phi_->output_dim();
  in.meta.graph_alpha = in.graph.alpha;
  in.meta.graph_k = go.knn_k;
  in.meta.default_ddim_steps = 8;
  std::vector<uint8_t> bytes;
  PackReport rep;
  if (!build_pack(in, &bytes, &rep).empty()) return {};
  return bytes;
}

// Two rounds (8 -> 4 -> 2 steps) on the corridor: the schedule halves as documented, the
// student's pack opens with it, passes int8 parity against its LibTorch rows, and a resume of
// the finished run returns the same student without training.
void LearnSmoke::DistilledStudentPackPlansItsOwnSchedule() {
  ASSERT_EQ(*denoiser_error_, "");
  const std::vector<std::vector<uint32_t>> twenty = distill_schedules(
      {475, 450, 425, 400, 375, 350, 325, 300, 275, 250, 225, 200, 175, 150, 125, 100, 75, 50, 25, 0}, 4);
  ASSERT_EQ(twenty.size(), 4u);  // 20 -> 10 -> 5 -> 4
  EXPECT_EQ(twenty[2], (std::vector<uint32_t>{475, 375, 275, 175, 75}));
  EXPECT_EQ(twenty[3], (std::vector<uint32_t>{475, 275, 175, 75}));  // the pair merged at the noisiest level

  const std::vector<uint8_t> teacher = teacher_pack();
  ASSERT_FALSE(teacher.empty());
  DistillOptions o;
  o.common.steps = 40;
  o.common.batch = 64;
  o.common.learning_rate = 1e-4f;
  o.common.out_dir = *dir_;
  o.common.quiet = true;
  o.target_steps = 2;
  o.teacher_timesteps = {448, 384, 320, 256, 192, 128, 64, 0};
  o.calibration_rows = 512;
  DistillResult result;
  ASSERT_EQ(distill_denoiser(*data_, *denoiser_, o, &result), "");
  EXPECT_EQ(result.timesteps, (std::vector<uint32_t>{448, 192}));
  EXPECT_EQ(result.student.train_steps, denoiser_->train_steps + 2 * 40);
  StudentPackInputs in;
  in.source = &teacher;
  in.student = result.student;
  in.calibration = result.calibration;
  in.timesteps = result.timesteps;
  std::vector<uint8_t> bytes;
  PackReport rep;
  ASSERT_EQ(build_student_pack(in, &bytes, &rep), "");
  AlignedBytes b(bytes);
  planners::PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk) << pack.error();
  EXPECT_TRUE(pack.sampler().guidance_folded);
  ASSERT_EQ(pack.sampler().step_count, 2u);
  EXPECT_EQ(pack.sampler().timesteps[1], 192u);
  expect_golden_parity(pack);

  o.common.resume = true;
  DistillResult resumed;
  ASSERT_EQ(distill_denoiser(*data_, *denoiser_, o, &resumed), "");
  EXPECT_EQ(resumed.student.golden_output, result.student.golden_output);
}

void LearnSmoke::ExportedPackPassesInt8ParityWithLibTorch() {
  ASSERT_EQ(*tdr_error_, "");
  ASSERT_EQ(*denoiser_error_, "");
  PackInputs in = make_pack_inputs(*data_, 1, false);
  in.tdr = *phi_;
  in.denoiser = *denoiser_;
  const Limits lim = compute_limits(*data_);
  GraphOptions go;
  go.vertices_n = 500;
  go.knn_k = 30;
  ASSERT_EQ(build_graph(*data_, *phi_, lim.min.data(), lim.max.data(), go, &in.graph), "");
  EXPECT_EQ(in.graph.components, 1u);
  in.meta.tdr_dim = phi_->output_dim();
  in.meta.graph_alpha = in.graph.alpha;
  in.meta.graph_k = go.knn_k;
  in.meta.tdr_train_steps = phi_->train_steps;
  in.meta.denoiser_train_steps = denoiser_->train_steps;
  std::vector<uint8_t> bytes;
  PackReport rep;
  ASSERT_EQ(build_pack(in, &bytes, &rep), "");
  AlignedBytes b(bytes);
  planners::PlannerPack pack;
  ASSERT_EQ(pack.open(b.span()), Status::kOk) << pack.error();
  EXPECT_EQ(pack.meta().tdr_train_steps, 4000u);
  expect_golden_parity(pack);
}

void LearnSmoke::ResumeContinuesFromTheCheckpoint() {
  ASSERT_EQ(*denoiser_error_, "");
  DenoiserTrainOptions d;
  d.common.steps = 320;  // 300 done by the suite setup: 20 more
  d.common.batch = 64;
  d.common.out_dir = *dir_;
  d.common.quiet = true;
  d.common.resume = true;
  d.width = 64;
  d.blocks = 2;
  FloatNet resumed;
  ASSERT_EQ(train_denoiser(*data_, d, &resumed), "");
  EXPECT_EQ(resumed.train_steps, 320u);
  d.width = 32;  // a checkpoint of another shape is refused with a message, not a crash
  d.common.steps = 340;
  EXPECT_NE(train_denoiser(*data_, d, &resumed), "");
}

// The int8 error of `net` exported at percentile p (quantize_net on the exporter's calibration
// rows, run by QuantizedMlp) against its float rows: the max over rows.
float int8_error_at(const FloatNet& net, const sim::Dataset& data, double p, const std::vector<float>& input,
                    uint32_t rows, const std::vector<float>& expected) {
  const std::vector<float> calibration = denoiser_calibration_rows(data);
  QuantizeOptions qo;
  qo.activation_percentile = p;
  std::vector<uint8_t> section;
  EXPECT_EQ(quantize_net(net, calibration, static_cast<uint32_t>(calibration.size() / net.input_dim()), qo,
                         &section),
            "");
  float error = -1.0f;
  EXPECT_EQ(int8_max_abs_error(section, input, rows, expected, &error), "");
  return error;
}

// The hidden-activation percentile of these checks: 99.9 clips enough of the tiny corridor
// denoiser's activations that its int8 error is well above the float rounding noise.
constexpr double kQatPercentile = 99.9;

// The fake-quantized forward of quantization-aware training is what the exported int8
// network computes, up to bias and requantization rounding: on 256 rows that are neither
// calibration nor golden rows, its distance from the int8 outputs is a small part of the
// float forward's.
void LearnSmoke::FakeQuantForwardTracksTheInt8Network() {
  ASSERT_EQ(*denoiser_error_, "");
  const Limits lim = compute_limits(*data_);
  const std::vector<float> rows = sample_rows(lim, 256);
  const std::vector<float> calibration = denoiser_calibration_rows(*data_);
  const uint32_t calibration_rows = static_cast<uint32_t>(calibration.size() / denoiser_->input_dim());
  std::vector<float> fake, plain(static_cast<size_t>(256) * denoiser_->output_dim());
  ASSERT_EQ(fake_quant_forward(*denoiser_, calibration, calibration_rows, kQatPercentile, rows, 256, &fake),
            "");
  denoiser_->forward(rows.data(), 256, plain.data());
  const float fake_error = int8_error_at(*denoiser_, *data_, kQatPercentile, rows, 256, fake);
  const float float_error = int8_error_at(*denoiser_, *data_, kQatPercentile, rows, 256, plain);
  std::printf("corridor denoiser, int8 at p %g: max |int8 - fake-quant| %.5f, max |int8 - float| %.5f\n",
              kQatPercentile, fake_error, float_error);
  EXPECT_LT(fake_error, 0.2f * float_error);
}

// A short quantization-aware fine-tuning from the suite's denoiser lowers its int8 error at the
// same percentile, on 256 rows that are neither calibration nor golden rows (the max over 16
// golden rows of this small net moves by chance as much as by training). The start is
// measured with its weights snapped to their grid, as the fine-tuned net's are, so the gain is
// the training's, not the snapping's. Measured: 0.104 -> 0.061 (golden rows 0.034 -> 0.037).
void LearnSmoke::QuantAwareFineTuningLowersTheInt8Error() {
  ASSERT_EQ(*denoiser_error_, "");
  const std::vector<float> rows = sample_rows(compute_limits(*data_), 256);
  auto other_rows_error = [&](const FloatNet& net) {
    std::vector<float> expected(static_cast<size_t>(256) * net.output_dim());
    net.forward(rows.data(), 256, expected.data());
    return int8_error_at(net, *data_, kQatPercentile, rows, 256, expected);
  };
  FloatNet start = *denoiser_;
  snap_weights_to_int8_grid(&start);
  const float before = other_rows_error(start);
  DenoiserTrainOptions d;
  d.common.steps = 300;
  d.common.batch = 64;
  d.common.learning_rate = 1e-4f;
  d.common.out_dir = *dir_ + "/qat";
  d.common.quiet = true;
  d.width = 64;
  d.blocks = 2;
  d.init = denoiser_;
  d.quant_aware.enabled = true;
  d.quant_aware.activation_percentile = kQatPercentile;
  d.quant_aware.range_every = 50;
  d.quant_aware.consistency = 1000.0f;
  std::filesystem::create_directories(d.common.out_dir);
  FloatNet tuned;
  ASSERT_EQ(train_denoiser(*data_, d, &tuned), "");
  ASSERT_EQ(tuned.golden_input, denoiser_->golden_input);  // the same golden rows
  const float after = other_rows_error(tuned);
  const float golden_before = int8_error_at(*denoiser_, *data_, kQatPercentile, denoiser_->golden_input,
                                            denoiser_->golden_batch, denoiser_->golden_output);
  const float golden_after = int8_error_at(tuned, *data_, kQatPercentile, tuned.golden_input,
                                           tuned.golden_batch, tuned.golden_output);
  std::printf(
      "corridor denoiser, int8 error at p %g after 300 quantization-aware steps: 256 rows %.5f -> %.5f, "
      "golden rows %.5f -> %.5f\n",
      kQatPercentile, before, after, golden_before, golden_after);
  EXPECT_LT(after, 0.8f * before);
  // With the starting net as the teacher the int8 error comes down too, and the float net
  // stays nearer the one it started from (max |output difference| on the 256 rows). Measured:
  // 0.057, and 0.382 from the start against the x0 target's 0.440.
  auto distance_from_start = [&](const FloatNet& net) {
    std::vector<float> a(static_cast<size_t>(256) * net.output_dim()), b(a.size());
    net.forward(rows.data(), 256, a.data());
    denoiser_->forward(rows.data(), 256, b.data());
    float most = 0.0f;
    for (size_t k = 0; k < a.size(); ++k) most = std::fmax(most, std::fabs(a[k] - b[k]));
    return most;
  };
  d.quant_aware.teacher = true;
  d.common.out_dir = *dir_ + "/qat-teacher";
  std::filesystem::create_directories(d.common.out_dir);
  FloatNet taught;
  ASSERT_EQ(train_denoiser(*data_, d, &taught), "");
  const float taught_error = other_rows_error(taught);
  std::printf(
      "corridor denoiser, quantization-aware with the start as teacher: 256 rows int8 error %.5f; "
      "max |float - start| %.5f (x0 target: %.5f)\n",
      taught_error, distance_from_start(taught), distance_from_start(tuned));
  EXPECT_LT(taught_error, 0.8f * before);
  EXPECT_LT(distance_from_start(taught), distance_from_start(tuned));
  d.quant_aware.teacher = false;

  // The fine-tuned weights sit on their int8 grid: snapping them again changes nothing.
  FloatNet again = tuned;
  snap_weights_to_int8_grid(&again);
  for (size_t i = 0; i < tuned.layers.size(); ++i)
    EXPECT_EQ(again.layers[i].weights, tuned.layers[i].weights);

  // Deterministic for a seed, also in pieces: stopped at a step that is no multiple of the range
  // interval (its ranges come back from the checkpoint) and resumed, twice, the same weights.
  std::vector<float> pieces_golden;
  for (int run = 0; run < 2; ++run) {
    d.common.out_dir = *dir_ + "/qat-pieces-" + std::to_string(run);
    std::filesystem::create_directories(d.common.out_dir);
    d.common.resume = false;
    d.common.stop_at_step = 175;
    FloatNet piece;
    ASSERT_EQ(train_denoiser(*data_, d, &piece), "");
    EXPECT_EQ(piece.train_steps, 175u + denoiser_->train_steps);
    d.common.stop_at_step = 0;
    d.common.resume = true;
    ASSERT_EQ(train_denoiser(*data_, d, &piece), "");
    EXPECT_EQ(piece.train_steps, 300u + denoiser_->train_steps);
    if (run == 0)
      pieces_golden = piece.golden_output;
    else
      EXPECT_EQ(piece.golden_output, pieces_golden);
  }
}

// With quant_aware.enabled false, its other fields change nothing: the weights are those of the
// plain trainer bit for bit.
void LearnSmoke::QuantAwareOptionsOffChangeNothing() {
  DenoiserTrainOptions d;
  d.common.steps = 30;
  d.common.batch = 64;
  d.common.quiet = true;
  d.width = 32;
  d.blocks = 1;
  FloatNet plain, off;
  d.common.out_dir = *dir_ + "/plain";
  std::filesystem::create_directories(d.common.out_dir);
  ASSERT_EQ(train_denoiser(*data_, d, &plain), "");
  d.common.out_dir = *dir_ + "/off";
  std::filesystem::create_directories(d.common.out_dir);
  d.quant_aware.activation_percentile = 90.0;
  d.quant_aware.range_every = 7;
  d.quant_aware.consistency = 50.0f;
  ASSERT_EQ(train_denoiser(*data_, d, &off), "");
  for (size_t i = 0; i < plain.layers.size(); ++i) EXPECT_EQ(plain.layers[i].weights, off.layers[i].weights);
  EXPECT_EQ(plain.golden_output, off.golden_output);
}

// One test (CTest runs each test in its own process: the training happens once, in seconds).
TEST_F(LearnSmoke, TrainTdrAndDenoiserThenExportWithInt8Parity) {
  {
    SCOPED_TRACE("TDR tracks true temporal distance");
    TdrTracksTrueTemporalDistance();
  }
  {
    SCOPED_TRACE("states across the wall come out far apart");
    StatesAcrossTheWallComeOutFarApart();
  }
  {
    SCOPED_TRACE("exported pack passes int8 parity with LibTorch");
    ExportedPackPassesInt8ParityWithLibTorch();
  }
  {
    SCOPED_TRACE("resume continues from the checkpoint");
    ResumeContinuesFromTheCheckpoint();
  }
  {
    SCOPED_TRACE("a distilled student's pack carries its schedule");
    DistilledStudentPackPlansItsOwnSchedule();
  }
  {
    SCOPED_TRACE("the fake-quantized forward tracks the int8 network");
    FakeQuantForwardTracksTheInt8Network();
  }
  {
    SCOPED_TRACE("quantization-aware fine-tuning lowers the int8 error");
    QuantAwareFineTuningLowersTheInt8Error();
  }
  {
    SCOPED_TRACE("quantization-aware options off change nothing");
    QuantAwareOptionsOffChangeNothing();
  }
}

}  // namespace
}  // namespace xd::learn::test
