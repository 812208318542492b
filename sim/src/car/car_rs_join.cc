#include "xd/sim/car_rs_join.h"

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>

#include <cmath>
#include <memory>

#include "xd/planners/car_model.h"

namespace xd::sim {
namespace {

namespace ob = ompl::base;

constexpr double kEnvStep_s = 0.1;

// The pose `distance_m` (>= 0, clamped to the path) along the path's pieces, and the gear there.
CarPose pose_at(const CarPath& path, double distance_m, int* gear) {
  CarPose pose = path.pieces.empty() ? CarPose{} : path.pieces.front().start;
  *gear = 1;
  double left = distance_m;
  for (const CarPathPiece& piece : path.pieces) {
    const double length = std::fabs(piece.length_m);
    *gear = piece.length_m < 0 ? -1 : 1;
    if (left <= length) return advance_on_arc(piece.start, piece.curvature_per_m, *gear * left);
    left -= length;
    pose = advance_on_arc(piece.start, piece.curvature_per_m, piece.length_m);
  }
  return pose;
}

void push_state(const CarPose& pose, double v_mps, std::vector<float>* states) {
  states->push_back(static_cast<float>(pose.x_m));
  states->push_back(static_cast<float>(pose.y_m));
  states->push_back(static_cast<float>(std::cos(pose.heading_rad)));
  states->push_back(static_cast<float>(std::sin(pose.heading_rad)));
  states->push_back(static_cast<float>(v_mps));
}

bool finite_pose(const CarPose& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.heading_rad);
}

}  // namespace

CarPath reeds_shepp_leg(const CarPose& a, const CarPose& b, double turning_radius_m) {
  CarPath out;
  if (!(turning_radius_m > 0.0) || !finite_pose(a) || !finite_pose(b)) return out;
  auto space = std::make_shared<ob::ReedsSheppStateSpace>(turning_radius_m);
  ob::ScopedState<ob::ReedsSheppStateSpace> from(space), to(space);
  from->setXY(a.x_m, a.y_m);
  from->setYaw(a.heading_rad);
  to->setXY(b.x_m, b.y_m);
  to->setYaw(b.heading_rad);
  const ob::ReedsSheppStateSpace::ReedsSheppPath rs = space->reedsShepp(from.get(), to.get());
  CarPose pose = a;
  for (int k = 0; k < 5; ++k) {
    const double length = turning_radius_m * rs.length_[k];
    if (rs.type_[k] == ob::ReedsSheppStateSpace::RS_NOP || std::fabs(length) < 1e-9) continue;
    const double curvature = rs.type_[k] == ob::ReedsSheppStateSpace::RS_LEFT    ? 1.0 / turning_radius_m
                             : rs.type_[k] == ob::ReedsSheppStateSpace::RS_RIGHT ? -1.0 / turning_radius_m
                                                                                 : 0.0;
    if (!out.pieces.empty() && (out.pieces.back().length_m < 0) != (length < 0)) ++out.cusps;
    out.pieces.push_back(CarPathPiece{pose, curvature, length});
    out.length_m += std::fabs(length);
    if (length < 0) out.reverse_m -= length;
    pose = advance_on_arc(pose, curvature, length);
  }
  return out;
}

uint32_t reeds_shepp_timed_states(const CarPose* poses, const float* times_env_steps, uint32_t count,
                                  double turning_radius_m, std::vector<float>* states) {
  states->clear();
  if (poses == nullptr || times_env_steps == nullptr || count == 0 || !(turning_radius_m > 0.0)) return 0;
  for (uint32_t i = 0; i < count; ++i) {
    if (!finite_pose(poses[i]) || !std::isfinite(times_env_steps[i]) || times_env_steps[i] < 0.0f) return 0;
    if (i > 0 && times_env_steps[i] < times_env_steps[i - 1]) return 0;
  }
  std::vector<CarPath> legs;
  for (uint32_t i = 0; i + 1 < count; ++i)
    legs.push_back(reeds_shepp_leg(poses[i], poses[i + 1], turning_radius_m));
  const double end = times_env_steps[count - 1];
  const uint32_t steps = static_cast<uint32_t>(std::ceil(end));
  uint32_t leg = 0;
  for (uint32_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k);
    while (leg + 1 < legs.size() && t >= times_env_steps[leg + 1]) ++leg;
    if (legs.empty()) break;
    const double t0 = times_env_steps[leg], t1 = times_env_steps[leg + 1];
    const double duration = t1 - t0;
    const double u = duration > 0.0 ? std::fmin(std::fmax((t - t0) / duration, 0.0), 1.0) : 1.0;
    const CarPath& path = legs[leg];
    int gear = 1;
    const CarPose pose = path.pieces.empty() ? poses[leg] : pose_at(path, u * path.length_m, &gear);
    const double speed = duration > 0.0 ? path.length_m / (duration * kEnvStep_s) : 0.0;
    push_state(pose, gear * speed, states);
  }
  push_state(poses[count - 1], 0.0, states);  // the end at rest
  return steps + 1;
}

bool reeds_shepp_leg_clear(const MazeLayout& layout, const planners::CarModel& model, const CarPose& a,
                           const CarPose& b, double turning_radius_m, double margin_m, double step_m) {
  if (!(turning_radius_m > 0.0) || !(step_m > 0.0) || !finite_pose(a) || !finite_pose(b)) return false;
  if (car_hits_walls(layout, model, a, margin_m) || car_hits_walls(layout, model, b, margin_m)) return false;
  const CarPath path = reeds_shepp_leg(a, b, turning_radius_m);
  const uint32_t samples = static_cast<uint32_t>(std::ceil(path.length_m / step_m));
  int gear = 1;
  for (uint32_t i = 1; i < samples; ++i) {
    if (car_hits_walls(layout, model, pose_at(path, i * step_m, &gear), margin_m)) return false;
  }
  return true;
}

}  // namespace xd::sim
