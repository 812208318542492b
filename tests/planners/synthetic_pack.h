// A planner pack for an open 10 m x 10 m square with no walls, built with the real exporter
// (tools/learn, no LibTorch) from hand-set networks, so that planner tests do not depend on
// training: the TDR encoder is linear with ||phi(a) - phi(b)|| = ||a - b|| in metres, and the
// denoiser predicts x0 = 0 (the square's centre) whatever its input, so every structure the
// plan has comes from inpainting, composition and waypoint guidance.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace xd::test {

// Builds the pack into *bytes; returns "" or the exporter's error.
std::string build_open_square_pack(std::vector<uint8_t>* bytes, uint32_t vertices = 400, uint32_t segments = 3);

}  // namespace xd::test
