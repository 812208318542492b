#include "xd/sim/car_expert.h"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <cmath>

#include "xd/rtcore/random.h"

namespace xd::sim {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Se2 = ob::SE2StateSpace::StateType;

constexpr double kPi = 3.14159265358979323846;
constexpr double kEnvStep_s = 0.1;

double sinc(double u) { return std::fabs(u) < 1e-4 ? 1.0 - u * u / 6.0 : std::sin(u) / u; }

// Uniform over the free cells (not the bounding box: most of a maze's box is wall), heading
// uniform; drawn from the expert's Pcg32 so that a plan depends only on its seed.
class FreeCellSampler : public ob::StateSampler {
 public:
  FreeCellSampler(const ob::StateSpace* space, const MazeLayout& layout, Pcg32* rng)
      : ob::StateSampler(space), layout_(layout), rng_xd_(rng) {}
  void sampleUniform(ob::State* state) override {
    const auto& cells = layout_.free_cells();
    const Vec2 c = MazeLayout::cell_center(cells[rng_xd_->bounded(static_cast<uint32_t>(cells.size()))]);
    set(state, c.x + rng_xd_->uniform(-2.0, 2.0), c.y + rng_xd_->uniform(-2.0, 2.0),
        rng_xd_->uniform(-kPi, kPi));
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const auto* n = near->as<Se2>();
    set(state, n->getX() + rng_xd_->uniform(-distance, distance),
        n->getY() + rng_xd_->uniform(-distance, distance), rng_xd_->uniform(-kPi, kPi));
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override {
    sampleUniformNear(state, mean, 2.0 * std_dev);
  }

 private:
  static void set(ob::State* state, double x, double y, double yaw) {
    auto* s = state->as<Se2>();
    s->setXY(x, y);
    s->setYaw(yaw);
  }
  const MazeLayout& layout_;
  Pcg32* rng_xd_;
};

// Reeds-Shepp with reversing and cusps priced in: the length of the shortest Reeds-Shepp
// curve with its reverse parts weighted and a cost per cusp. The curve between two states is
// still the shortest one; the weights steer which states the planner and the simplifier keep
// (a fleet mostly drives forward: the unweighted metric reverses half the time).
class WeightedReedsShepp : public ob::ReedsSheppStateSpace {
 public:
  WeightedReedsShepp(double radius_m, double reverse_factor, double cusp_m)
      : ob::ReedsSheppStateSpace(radius_m), reverse_factor_(reverse_factor), cusp_m_(cusp_m) {}
  double distance(const ob::State* a, const ob::State* b) const override {
    const ReedsSheppPath path = reedsShepp(a, b);
    double cost = 0.0;
    int previous = 0;
    for (int k = 0; k < 5; ++k) {
      const double len = path.length_[k];
      if (path.type_[k] == RS_NOP || std::fabs(len) < 1e-12) continue;
      const int gear = len < 0 ? -1 : 1;
      cost += rho_ * std::fabs(len) * (gear < 0 ? reverse_factor_ : 1.0);
      if (previous != 0 && gear != previous) cost += cusp_m_;
      previous = gear;
    }
    return cost;
  }

 private:
  double reverse_factor_, cusp_m_;
};

class SeededRrtConnect : public og::RRTConnect {
 public:
  explicit SeededRrtConnect(const ob::SpaceInformationPtr& si) : og::RRTConnect(si) {}
  void seed(uint32_t s) { rng_.setLocalSeed(s); }
};

class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, const ob::GoalPtr& goal)
      : og::PathSimplifier(si, goal) {}
  void seed(uint32_t s) { rng_.setLocalSeed(s); }
};

}  // namespace

CarPose advance_on_arc(const CarPose& from, double curvature_per_m, double distance_m) {
  const double dpsi = curvature_per_m * distance_m;
  const double chord = distance_m * sinc(0.5 * dpsi);
  const double mid = from.heading_rad + 0.5 * dpsi;
  return CarPose{from.x_m + chord * std::cos(mid), from.y_m + chord * std::sin(mid), from.heading_rad + dpsi};
}

struct CarExpert::Ompl {
  std::shared_ptr<WeightedReedsShepp> space;
  ob::SpaceInformationPtr si;
  Pcg32 rng;
};

CarExpert::CarExpert(const MazeLayout& layout, const planners::CarModel& model, const CarExpertParams& params)
    : layout_(layout), model_(model), params_(params), ompl_(new Ompl) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl_->space = std::make_shared<WeightedReedsShepp>(params_.turning_radius_m, params_.reverse_cost_factor,
                                                      params_.cusp_cost_m);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, layout.min_corner().x);
  bounds.setLow(1, layout.min_corner().y);
  bounds.setHigh(0, layout.max_corner().x);
  bounds.setHigh(1, layout.max_corner().y);
  ompl_->space->setBounds(bounds);
  Pcg32* rng = &ompl_->rng;
  const MazeLayout* maze = &layout_;
  ompl_->space->setStateSamplerAllocator([maze, rng](const ob::StateSpace* space) -> ob::StateSamplerPtr {
    return std::make_shared<FreeCellSampler>(space, *maze, rng);
  });
  ompl_->si = std::make_shared<ob::SpaceInformation>(ompl_->space);
  ompl_->si->setStateValidityChecker([this](const ob::State* state) {
    const auto* s = state->as<Se2>();
    return valid(CarPose{s->getX(), s->getY(), s->getYaw()});
  });
  ompl_->si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(ompl_->si));
  ompl_->si->setStateValidityCheckingResolution(params_.check_step_m / ompl_->space->getMaximumExtent());
  ompl_->si->setup();
}

CarExpert::~CarExpert() = default;

bool CarExpert::valid(const CarPose& pose) const {
  return !car_hits_walls(layout_, model_, pose, params_.clearance_m);
}

Status CarExpert::plan(const CarPose& start, double goal_x_m, double goal_y_m, uint64_t seed, CarPath* out) {
  if (out == nullptr || !valid(start)) return Status::kInvalidArgument;
  const ob::SpaceInformationPtr& si = ompl_->si;
  ompl_->rng = Pcg32(seed, 0xca7e4e7ULL);
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<ob::ReedsSheppStateSpace> s(ompl_->space);
  s->setXY(start.x_m, start.y_m);
  s->setYaw(start.heading_rad);
  pdef->addStartState(s);
  auto goal = std::make_shared<ob::GoalStates>(si);
  for (uint32_t k = 0; k < params_.goal_headings; ++k) {
    const double yaw = -kPi + 2.0 * kPi * k / params_.goal_headings;
    if (!valid(CarPose{goal_x_m, goal_y_m, yaw})) continue;
    ob::ScopedState<ob::ReedsSheppStateSpace> g(ompl_->space);
    g->setXY(goal_x_m, goal_y_m);
    g->setYaw(yaw);
    goal->addState(g);
  }
  if (goal->getStateCount() == 0) return Status::kInvalidArgument;
  pdef->setGoal(goal);

  auto planner = std::make_shared<SeededRrtConnect>(si);
  planner->seed(static_cast<uint32_t>(ompl_->rng.next_u32()));
  // Linear nearest neighbours: OMPL's default GNAT picks pivots with an RNG of its own, seeded
  // from a process-wide sequence, so two experts would not plan alike. The trees are small.
  planner->setNearestNeighbors<ompl::NearestNeighborsLinear>();
  planner->setRange(8.0);
  planner->setProblemDefinition(pdef);
  planner->setup();
  uint32_t iterations = 0;
  const uint32_t cap = params_.max_iterations;
  const ob::PlannerTerminationCondition ptc([&iterations, cap] { return ++iterations > cap; });
  const ob::PlannerStatus status = planner->solve(ptc);
  if (status != ob::PlannerStatus::EXACT_SOLUTION) return Status::kIterationLimit;
  og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
  if (params_.simplify) {
    SeededSimplifier simplifier(si, goal);
    simplifier.seed(static_cast<uint32_t>(ompl_->rng.next_u32()));
    simplifier.simplifyMax(path);
  }

  out->pieces.clear();
  out->length_m = 0.0;
  out->cusps = 0;
  out->reverse_m = 0.0;
  const double rho = params_.turning_radius_m;
  for (size_t i = 0; i + 1 < path.getStateCount(); ++i) {
    const auto* a = path.getState(i)->as<Se2>();
    const ob::ReedsSheppStateSpace::ReedsSheppPath rs =
        ompl_->space->reedsShepp(path.getState(i), path.getState(i + 1));
    CarPose pose{a->getX(), a->getY(), a->getYaw()};
    for (int k = 0; k < 5; ++k) {
      const double length = rho * rs.length_[k];
      if (rs.type_[k] == ob::ReedsSheppStateSpace::RS_NOP || std::fabs(length) < 1e-9) continue;
      const double curvature = rs.type_[k] == ob::ReedsSheppStateSpace::RS_LEFT    ? 1.0 / rho
                               : rs.type_[k] == ob::ReedsSheppStateSpace::RS_RIGHT ? -1.0 / rho
                                                                                   : 0.0;
      if (!out->pieces.empty() && (out->pieces.back().length_m < 0) != (length < 0)) ++out->cusps;
      out->pieces.push_back(CarPathPiece{pose, curvature, length});
      out->length_m += std::fabs(length);
      if (length < 0) out->reverse_m -= length;
      pose = advance_on_arc(pose, curvature, length);
    }
  }
  return Status::kOk;
}

namespace {

// A trapezoidal profile from rest to rest over distance_m: time, distance and speed.
struct Profile {
  double distance_m = 0, peak_mps = 0, accel = 0, cruise_s = 0;
  double duration_s() const { return peak_mps <= 0 ? 0 : 2.0 * peak_mps / accel + cruise_s; }
  void at(double t, double* s, double* v) const {
    const double ramp = peak_mps / accel;
    if (t <= ramp) {
      *v = accel * t;
      *s = 0.5 * accel * t * t;
    } else if (t <= ramp + cruise_s) {
      *v = peak_mps;
      *s = 0.5 * peak_mps * ramp + peak_mps * (t - ramp);
    } else {
      const double left = duration_s() - t > 0 ? duration_s() - t : 0;
      *v = accel * left;
      *s = distance_m - 0.5 * accel * left * left;
    }
  }
};

Profile make_profile(double distance_m, double max_speed, double accel) {
  Profile p;
  p.distance_m = distance_m;
  p.accel = accel;
  if (distance_m >= max_speed * max_speed / accel) {
    p.peak_mps = max_speed;
    p.cruise_s = (distance_m - max_speed * max_speed / accel) / max_speed;
  } else {
    p.peak_mps = std::sqrt(accel * distance_m);
  }
  return p;
}

// A run of one gear: pieces [first, last) of the path.
struct Segment {
  size_t first = 0, last = 0;
  int gear = 1;
  Profile profile;
};

CarPose pose_along(const CarPath& path, const Segment& seg, double s) {
  for (size_t k = seg.first; k < seg.last; ++k) {
    const CarPathPiece& p = path.pieces[k];
    const double len = std::fabs(p.length_m);
    if (s <= len || k + 1 == seg.last) {
      const double d = s < len ? s : len;
      return advance_on_arc(p.start, p.curvature_per_m, p.length_m < 0 ? -d : d);
    }
    s -= len;
  }
  return path.pieces[seg.first].start;
}

void push_state(const CarPose& pose, double v, std::vector<float>* out) {
  out->push_back(static_cast<float>(pose.x_m));
  out->push_back(static_cast<float>(pose.y_m));
  out->push_back(static_cast<float>(std::cos(pose.heading_rad)));
  out->push_back(static_cast<float>(std::sin(pose.heading_rad)));
  out->push_back(static_cast<float>(v));
}

}  // namespace

uint32_t time_car_path(const CarPath& path, const CarExpertParams& params, std::vector<float>* states) {
  states->clear();
  std::vector<Segment> segments;
  for (size_t k = 0; k < path.pieces.size(); ++k) {
    const int gear = path.pieces[k].length_m < 0 ? -1 : 1;
    if (segments.empty() || segments.back().gear != gear) segments.push_back(Segment{k, k, gear, Profile()});
    segments.back().last = k + 1;
  }
  double total_s = 0.0;
  for (Segment& seg : segments) {
    double length = 0.0;
    for (size_t k = seg.first; k < seg.last; ++k) length += std::fabs(path.pieces[k].length_m);
    seg.profile = make_profile(length, seg.gear > 0 ? params.forward_speed_mps : params.reverse_speed_mps,
                               params.accel_mps2);
    total_s += seg.profile.duration_s();
  }
  if (segments.empty()) return 0;
  const uint32_t steps = static_cast<uint32_t>(std::floor(total_s / kEnvStep_s)) + 1;
  size_t seg = 0;
  double seg_begin_s = 0.0;
  for (uint32_t k = 0; k < steps; ++k) {
    const double t = k * kEnvStep_s;
    while (seg + 1 < segments.size() && t > seg_begin_s + segments[seg].profile.duration_s()) {
      seg_begin_s += segments[seg].profile.duration_s();
      ++seg;
    }
    double s, v;
    segments[seg].profile.at(t - seg_begin_s, &s, &v);
    push_state(pose_along(path, segments[seg], s), segments[seg].gear * v, states);
  }
  // The end, at rest (one more state unless the last sample already was the end).
  const Segment& last = segments.back();
  push_state(pose_along(path, last, last.profile.distance_m), 0.0, states);
  return steps + 1;
}

}  // namespace xd::sim
