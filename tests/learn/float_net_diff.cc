// float_net_diff A.xdfn B.xdfn TOLERANCE: the largest absolute difference between two float
// networks' weights and biases (same shape required). Prints it; exit 0 when it is at most
// TOLERANCE, 1 when larger or the shapes differ, 2 on usage or unreadable files. Used by the
// data-parallel test to compare N ranks with one process on the same global batch.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "float_net.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: float_net_diff A.xdfn B.xdfn TOLERANCE\n");
    return 2;
  }
  xd::learn::FloatNet a, b;
  for (auto [path, net] : {std::pair{argv[1], &a}, std::pair{argv[2], &b}}) {
    const std::string error = xd::learn::load_float_net(path, net);
    if (!error.empty()) {
      std::fprintf(stderr, "float_net_diff: %s\n", error.c_str());
      return 2;
    }
  }
  if (a.layers.size() != b.layers.size()) {
    std::printf("layer counts differ: %zu vs %zu\n", a.layers.size(), b.layers.size());
    return 1;
  }
  double largest = 0.0, scale = 0.0;
  for (size_t l = 0; l < a.layers.size(); ++l) {
    const auto& la = a.layers[l];
    const auto& lb = b.layers[l];
    if (la.weights.size() != lb.weights.size() || la.bias.size() != lb.bias.size()) {
      std::printf("layer %zu shapes differ\n", l);
      return 1;
    }
    for (size_t i = 0; i < la.weights.size(); ++i) {
      largest = std::fmax(largest, std::fabs(double{la.weights[i]} - lb.weights[i]));
      scale = std::fmax(scale, std::fabs(double{la.weights[i]}));
    }
    for (size_t i = 0; i < la.bias.size(); ++i) {
      largest = std::fmax(largest, std::fabs(double{la.bias[i]} - lb.bias[i]));
    }
  }
  const double tolerance = std::strtod(argv[3], nullptr);
  std::printf("max_abs_diff=%.3g largest_weight=%.3g tolerance=%.3g\n", largest, scale, tolerance);
  return largest <= tolerance && std::isfinite(largest) ? 0 : 1;
}
