// Assembles a planner pack (planners/pack_format.h) from the trained pieces, and measures the
// int8-vs-float error on the golden rows with the onboard executor itself. Host only.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "float_net.h"
#include "graph_builder.h"
#include "xd/planners/planner_pack.h"

namespace xd::learn {

struct PackInputs {
  planners::PackMeta meta;
  FloatNet tdr, denoiser;  // golden rows inside come from LibTorch
  std::vector<float> tdr_calibration, denoiser_calibration;  // rows x input_dim
  Graph graph;
  std::vector<float> alphas_cumprod, time_embedding;
  bool float_weights = false;
  double activation_percentile = 99.999;  // hidden-activation calibration (quantizer.h)
  // Held-out rows (rows x input_dim) for the per-tensor percentile search (quantize_net_searched);
  // empty: one percentile for every hidden tensor.
  std::vector<float> tdr_holdout, denoiser_holdout;
};

struct PackReport {
  size_t total_bytes = 0;
  size_t tdr_bytes = 0, graph_bytes = 0, denoiser_bytes = 0, schedule_bytes = 0, golden_bytes = 0;
  float tdr_max_abs_error = 0.0f, denoiser_max_abs_error = 0.0f;  // int8 vs LibTorch float, golden rows
  std::string tdr_calibration, denoiser_calibration;  // the search's choices (describe_calibration), or ""
};

// "" and the file bytes (a version-2 pack whose SMPL section says: the free schedule with the
// guidance pair), or an error message.
std::string build_pack(const PackInputs& in, std::vector<uint8_t>* pack, PackReport* report);

// A distilled student's pack: the source pack's META (default_ddim_steps = the schedule's
// length, the student's training steps), TDRN, GRPH, SCHD and TDR golden records byte for
// byte; the student quantized into DNSN with its golden rows and measured int8 error; an SMPL
// section with the fixed schedule and the guidance folded.
struct StudentPackInputs {
  const std::vector<uint8_t>* source = nullptr;  // the teacher pack's bytes (4-byte aligned storage)
  FloatNet student;                              // with golden rows
  std::vector<float> calibration;                // rows x input_dim the sampler feeds it
  std::vector<uint32_t> timesteps;               // the fixed schedule
  float guidance_scale = 0.0f;                   // SMPL's tuned waypoint eta, in [0, 1] (0: none)
  double activation_percentile = 99.999;
  // Non-empty: the per-tensor percentile search (quantize_net_searched) on these held-out rows.
  std::vector<float> holdout;
};
std::string build_student_pack(const StudentPackInputs& in, std::vector<uint8_t>* pack, PackReport* report);

}  // namespace xd::learn
