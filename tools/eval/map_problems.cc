#include "map_problems.h"

#include <cmath>

#include "xd/rtcore/random.h"

namespace xd::eval {
namespace {

// One free point by rejection; false when the draws run out.
bool draw_free_point(const sim::WallMap& walls, float need_m, Pcg32& rng, uint32_t* draws_left,
                     sim::Vec2* out) {
  const sim::Vec2 lo = walls.min_corner(), hi = walls.max_corner();
  while (*draws_left > 0) {
    --*draws_left;
    const sim::Vec2 p{static_cast<float>(rng.uniform(lo.x, hi.x)),
                      static_cast<float>(rng.uniform(lo.y, hi.y))};
    if (walls.distance_to_walls_m(p) >= need_m) {
      *out = p;
      return true;
    }
  }
  return false;
}

}  // namespace

Status sample_map_problems(const sim::WallMap& walls, const OptimalSteps& optimum,
                           const MapProblemOptions& options, std::vector<sim::Problem>* out,
                           std::string* error) {
  if (out == nullptr || options.count == 0 || options.count > 100000 || !std::isfinite(options.margin_m) ||
      options.margin_m < 0.0f || !(options.clearance_m > 0.0f) || options.min_steps < 1 ||
      options.max_steps < options.min_steps) {
    return Status::kInvalidArgument;
  }
  out->clear();
  Pcg32 rng(options.seed, 0x3a9b1e5ULL);
  uint32_t draws_left = options.max_draws;
  const float need_m = options.clearance_m + options.margin_m;
  while (out->size() < options.count) {
    sim::Problem p;
    if (!draw_free_point(walls, need_m, rng, &draws_left, &p.start) ||
        !draw_free_point(walls, need_m, rng, &draws_left, &p.goal)) {
      if (error != nullptr) {
        *error = "found " + std::to_string(out->size()) + " of " + std::to_string(options.count) +
                 " problems in " + std::to_string(options.max_draws) +
                 " draws: the map has too little room for "
                 "starts and goals " +
                 std::to_string(options.min_steps) + ".." + std::to_string(options.max_steps) +
                 " steps apart";
      }
      return Status::kNotFound;
    }
    const int steps = optimum.steps(p.start, p.goal);
    if (steps >= options.min_steps && steps <= options.max_steps) out->push_back(p);
  }
  return Status::kOk;
}

}  // namespace xd::eval
