// The diffusion schedule and time embedding shared by the denoiser trainer and the exporter
// (packed into the SCHD section, so the onboard sampler uses exactly the training values).
#pragma once
#include <cstdint>
#include <vector>

namespace xd::learn {

// Diffuser's cosine schedule (s = 0.008, betas clipped at 0.999): alpha_bar[t], t = 0..T-1.
std::vector<float> cosine_alphas_cumprod(uint32_t steps_t);

// Sinusoidal embedding of t = 0..T-1 (Diffuser's SinusoidalPosEmb): row t is
// [sin(t f_0) .. sin(t f_{E/2-1}), cos(t f_0) .. cos(t f_{E/2-1})], f_i = 10000^(-i/(E/2-1)).
// T x E, row-major. E even, >= 4.
std::vector<float> sinusoidal_time_embedding(uint32_t steps_t, uint32_t embed_dim);

}  // namespace xd::learn
