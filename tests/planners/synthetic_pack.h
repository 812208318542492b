// A planner pack for an open 10 m x 10 m square with no walls, built with the real exporter
// (tools/learn, no LibTorch) from hand-set networks, so that planner tests do not depend on
// training: the TDR encoder is linear with ||phi(a) - phi(b)|| = ||a - b|| in metres, and the
// denoiser predicts x0 = 0 (the square's centre) whatever its input, so every structure the
// plan has comes from inpainting, composition and waypoint guidance.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "pack_rewrite.h"  // with_sampler

namespace xd::test {

// Builds the pack into *bytes; returns "" or the exporter's error.
std::string build_open_square_pack(std::vector<uint8_t>* bytes, uint32_t vertices = 400, uint32_t segments = 3);

// The same in state_dim dimensions (2..8): the first min(D, 3) span a 10 m box as above, the
// rest are velocity-like (normalised over [-1, 1], near 0 in the data, 1 TDR unit per unit).
// With D = 6 it has the drone's (p, v) shape; the planner must handle it with no other change.
// diffusion_steps: the schedule's T (its time embedding is T x 32 floats: the planner-pack
// fuzzer's seeds use a small T to stay a few KB).
// The planner-pack fuzzer's smallest seeds (a few KB, so that one input costs microseconds):
// denoiser_hidden > 0 puts a ReLU layer that narrow between the denoiser's input and output (the
// output stays the constant bias, so the plans are those of the one-layer net); golden_rows is
// how many golden rows each network carries (its int8 check at export uses them all).
struct BoxPackSize {
  uint32_t denoiser_hidden = 0;
  uint32_t golden_rows = 16;
};
std::string build_open_box_pack(std::vector<uint8_t>* bytes, uint32_t vertices, uint32_t segments,
                                uint32_t state_dim, uint32_t diffusion_steps = 512, BoxPackSize size = {});

// A distilled-student pack of the open square made by the real writer (learn::build_student_pack):
// the teacher's constant-output denoiser re-quantized as the "student" (so it plans what the
// teacher plans at the same levels), these timesteps, guidance folded.
std::string build_open_square_student_pack(std::vector<uint8_t>* bytes,
                                           const std::vector<uint32_t>& timesteps, uint32_t vertices = 400);
// The same from any teacher pack made above (e.g. a few-KB build_open_box_pack).
std::string build_student_pack_from(const std::vector<uint8_t>& teacher, std::vector<uint8_t>* bytes,
                                    const std::vector<uint32_t>& timesteps);

}  // namespace xd::test
