#include "schedule.h"

#include <algorithm>
#include <cmath>

namespace xd::learn {

std::vector<float> cosine_alphas_cumprod(uint32_t steps_t) {
  const double s = 0.008;
  const uint32_t n = steps_t + 1;
  std::vector<double> ac(n);
  for (uint32_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(i) * n / (n - 1);  // linspace(0, n, n)
    const double c = std::cos((x / n + s) / (1.0 + s) * M_PI * 0.5);
    ac[i] = c * c;
  }
  std::vector<float> out(steps_t);
  double prod = 1.0;
  for (uint32_t t = 0; t < steps_t; ++t) {
    const double beta = std::clamp(1.0 - (ac[t + 1] / ac[0]) / (ac[t] / ac[0]), 0.0, 0.999);
    prod *= 1.0 - beta;
    out[t] = static_cast<float>(prod);
  }
  return out;
}

std::vector<float> sinusoidal_time_embedding(uint32_t steps_t, uint32_t embed_dim) {
  const uint32_t half = embed_dim / 2;
  std::vector<float> out(static_cast<size_t>(steps_t) * embed_dim);
  for (uint32_t t = 0; t < steps_t; ++t) {
    for (uint32_t i = 0; i < half; ++i) {
      const double f = std::exp(-std::log(10000.0) * i / (half - 1));
      out[static_cast<size_t>(t) * embed_dim + i] = static_cast<float>(std::sin(t * f));
      out[static_cast<size_t>(t) * embed_dim + half + i] = static_cast<float>(std::cos(t * f));
    }
  }
  return out;
}

}  // namespace xd::learn
