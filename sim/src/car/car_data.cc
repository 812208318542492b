#include "xd/sim/car_data.h"

#include <cmath>
#include <string>
#include <vector>

#include "xd/planners/plan_follower.h"
#include "xd/rtcore/random.h"
#include "xd/sim/car_world.h"
#include "xd/sim/tasks.h"

namespace xd::sim {
namespace {

using planners::CarControl;
using planners::kCarStateDim;

constexpr double kPi = 3.14159265358979323846;
constexpr uint64_t kEnvStep_us = 100000;
constexpr float kReversing_mps = -0.05f;
constexpr int kMaxReplans = 3;
constexpr int kPoseDraws = 50;
constexpr int kExploreDraws = 20;
constexpr double kExploreMargin_m = 0.1;

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

template <typename T>
const T& pick(const std::vector<T>& items, Pcg32& rng) {
  return items[rng.bounded(static_cast<uint32_t>(items.size()))];
}

planners::Plan plan_view(const std::vector<float>& states) {
  planners::Plan plan;
  plan.outcome = planners::PlanOutcome::kExact;
  plan.source = planners::PlanSource::kDenoiser;
  plan.state_dim = kCarStateDim;
  plan.steps = static_cast<uint32_t>(states.size() / kCarStateDim);
  plan.states = Span<const float>(states.data(), states.size());
  return plan;
}

// One rollout's rows, kept only if it ends without contact.
struct Rollout {
  std::vector<float> obs, act;
  void clear() {
    obs.clear();
    act.clear();
  }
  void add(const float* s, const CarControl& c) {
    obs.insert(obs.end(), s, s + kCarStateDim);
    act.push_back(c.accel_mps2);
    act.push_back(c.steer_rad);
  }
};

class Generator {
 public:
  Generator(MazeKind maze, const CarDatasetRecipe& recipe, uint64_t seed)
      : layout_(MazeLayout::get(maze)),
        recipe_(recipe),
        world_(layout_),
        expert_(layout_, world_.model(), recipe.expert),
        rng_(seed, 0xca7da7aULL) {}

  // One rollout into *r; false when it touched a wall (or, for stitch, had no plan: *planned false).
  bool stitch(Rollout* r, CarDatasetStats* stats, bool* planned) {
    *planned = false;
    CarState start;
    if (!draw_start(&start)) return false;
    const Cell from = MazeLayout::cell_of(Vec2{start.x_m, start.y_m});
    goals_.clear();
    for (const Cell& c : layout_.free_cells()) {
      if (layout_.bfs_distance(from, c) == recipe_.stitch_goal_cells) goals_.push_back(c);
    }
    const Vec2 goal = noisy_cell_point(goals_.empty() ? from : pick(goals_, rng_), rng_);
    CarPath path;
    if (expert_.plan(CarPose{start.x_m, start.y_m, start.heading_rad}, goal.x, goal.y, rng_.next_u32(),
                     &path) != Status::kOk) {
      ++stats->failed_plans;
      return false;
    }
    *planned = true;
    time_car_path(path, expert_.params(), &states_);
    (void)world_.set_state(0, start);
    planners::FollowerParams params;
    params.distance_dims = 2;
    planners::PlanFollower follower(params);
    const float goal_state[kCarStateDim] = {goal.x, goal.y, 1.0f, 0.0f, 0.0f};
    follower.begin_mission(goal_state, kCarStateDim);
    follower.follow(plan_view(states_), 0);
    bool reached = false;
    int replans = 0;
    for (uint32_t t = 0; t < recipe_.rows_per_episode; ++t) {
      const uint64_t now_us = t * kEnvStep_us;
      float s[kCarStateDim];
      car_plan_state(world_.state(0), s);
      const planners::FollowDecision d =
          reached ? planners::FollowDecision::kReached : follower.check(s, now_us);
      reached = reached || d == planners::FollowDecision::kReached;
      if (!reached && d != planners::FollowDecision::kFollow && replans < kMaxReplans) {
        const CarState here = world_.state(0);
        ++replans;
        ++stats->replans;
        if (expert_.plan(CarPose{here.x_m, here.y_m, here.heading_rad}, goal.x, goal.y, rng_.next_u32(),
                         &path) == Status::kOk) {
          time_car_path(path, expert_.params(), &states_);
          follower.follow(plan_view(states_), now_us);
        }
      }
      const planners::CarCommand cmd =
          reached ? planners::brake_car(s, params.car) : follower.car_command(s, now_us);
      const CarControl c = noisy(cmd.control);
      r->add(s, c);
      (void)world_.step(c);
      if (world_.contact(0)) return false;
    }
    if (reached) ++stats->reached;
    return true;
  }

  bool explore(Rollout* r) {
    CarState start;
    if (!draw_start(&start)) return false;
    (void)world_.set_state(0, start);
    const planners::CarTrackerParams loop;
    float target_speed = 0.0f, steer = 0.0f;
    for (uint32_t t = 0; t < recipe_.rows_per_episode; ++t) {
      const CarState here = world_.state(0);
      if (t % static_cast<uint32_t>(recipe_.explore_hold_steps) == 0)
        choose_drive(here, &target_speed, &steer);
      float s[kCarStateDim];
      car_plan_state(here, s);
      const CarControl c = noisy(CarControl{speed_loop(loop, target_speed, here.speed_mps), steer});
      r->add(s, c);
      (void)world_.step(c);
      if (world_.contact(0)) return false;
    }
    return true;
  }

 private:
  // A start anywhere free (OGBench's noise about a random free cell), a random heading, at
  // rest, with the expert's clearance.
  bool draw_start(CarState* out) {
    for (int k = 0; k < kPoseDraws; ++k) {
      const Vec2 p = noisy_cell_point(pick(layout_.free_cells(), rng_), rng_);
      const double heading = rng_.uniform(-kPi, kPi);
      if (!expert_.valid(CarPose{p.x, p.y, heading})) continue;
      *out = CarState{p.x, p.y, static_cast<float>(heading), 0.0f};
      return true;
    }
    return false;
  }

  float speed_loop(const planners::CarTrackerParams& p, float target, float v) const {
    const planners::CarModel& m = world_.model();
    return clampf(p.accel_gain_per_s * (target - v), -m.max_accel_mps2, m.max_accel_mps2);
  }

  CarControl noisy(CarControl c) {
    const planners::CarModel& m = world_.model();
    c.accel_mps2 += recipe_.accel_noise_mps2 * gaussian_.next_f(rng_);
    c.steer_rad += recipe_.steer_noise_rad * gaussian_.next_f(rng_);
    return CarControl{clampf(c.accel_mps2, -m.max_accel_mps2, m.max_accel_mps2),
                      clampf(c.steer_rad, -m.max_steer_rad, m.max_steer_rad)};
  }

  // Whether holding (target, steer) for the hold and then braking to rest keeps the body
  // kExploreMargin_m off the walls (the bicycle alone, 0.1 s steps).
  bool safe(CarState s, float target, float steer) const {
    const planners::CarTrackerParams loop;
    for (int k = 0; k < recipe_.explore_hold_steps + 20; ++k) {
      const bool braking = k >= recipe_.explore_hold_steps;
      const CarControl c{speed_loop(loop, braking ? 0.0f : target, s.speed_mps), braking ? 0.0f : steer};
      s = car_kinematic_step(world_.model(), s, c, 0.1);
      if (car_hits_walls(layout_, world_.model(), CarPose{s.x_m, s.y_m, s.heading_rad}, kExploreMargin_m))
        return false;
    }
    return true;
  }

  void choose_drive(const CarState& here, float* target, float* steer) {
    const planners::CarModel& m = world_.model();
    for (int k = 0; k < kExploreDraws; ++k) {
      const bool reverse = rng_.bounded(4) == 0;
      const float v = reverse ? static_cast<float>(rng_.uniform(m.min_speed_mps, -0.3))
                              : static_cast<float>(rng_.uniform(0.5, m.max_speed_mps));
      const float d = static_cast<float>(rng_.uniform(-m.max_steer_rad, m.max_steer_rad));
      if (safe(here, v, d)) {
        *target = v;
        *steer = d;
        return;
      }
    }
    *target = 0.0f;
    *steer = 0.0f;
  }

  const MazeLayout& layout_;
  CarDatasetRecipe recipe_;
  CarWorld world_;
  CarExpert expert_;
  Pcg32 rng_;
  Gaussian gaussian_;
  std::vector<Cell> goals_;
  std::vector<float> states_;
};

}  // namespace

CarDatasetRecipe car_recipe(DatasetKind kind) {
  CarDatasetRecipe r;
  r.kind = kind;
  if (kind != DatasetKind::kStitch) {
    r.episodes = 2000;
    r.rows_per_episode = 501;
  }
  return r;
}

Status generate_car_dataset(MazeKind maze, const CarDatasetRecipe& recipe, uint64_t seed, Dataset* out,
                            CarDatasetStats* stats_out, ProgressFn progress, void* progress_user) {
  if (out == nullptr || recipe.kind == DatasetKind::kNavigate || recipe.episodes == 0 ||
      recipe.rows_per_episode == 0 || recipe.max_attempts == 0 || recipe.explore_hold_steps <= 0 ||
      recipe.stitch_goal_cells < 0) {
    return Status::kInvalidArgument;
  }
  if (!std::isfinite(recipe.accel_noise_mps2) || recipe.accel_noise_mps2 < 0.0f ||
      !std::isfinite(recipe.steer_noise_rad) || recipe.steer_noise_rad < 0.0f) {
    return Status::kInvalidArgument;
  }
  const uint64_t total_rows = static_cast<uint64_t>(recipe.episodes) * recipe.rows_per_episode;
  if (total_rows > (1ull << 31)) return Status::kOutOfRange;

  Generator gen(maze, recipe, seed);
  CarDatasetStats stats;
  out->env = std::string("carmaze-") + maze_kind_name(maze) + "-" + dataset_kind_name(recipe.kind);
  out->observation_dim = kCarStateDim;
  out->action_dim = 2;
  out->observations.clear();
  out->actions.clear();
  out->episode_ends.clear();
  out->observations.reserve(total_rows * kCarStateDim);
  out->actions.reserve(total_rows * 2);
  Rollout r;
  for (uint32_t e = 0; e < recipe.episodes; ++e) {
    bool kept = false;
    for (uint32_t attempt = 0; attempt < recipe.max_attempts && !kept; ++attempt) {
      r.clear();
      bool planned = true;
      kept = recipe.kind == DatasetKind::kStitch ? gen.stitch(&r, &stats, &planned) : gen.explore(&r);
      if (!kept && planned) ++stats.discarded_contact;
    }
    if (!kept) return Status::kIterationLimit;
    out->observations.insert(out->observations.end(), r.obs.begin(), r.obs.end());
    out->actions.insert(out->actions.end(), r.act.begin(), r.act.end());
    out->episode_ends.push_back(static_cast<uint32_t>(out->observations.size() / kCarStateDim));
    for (size_t k = 0; k < r.obs.size(); k += kCarStateDim) {
      const float v = r.obs[k + planners::kCarSpeed];
      stats.speed_sum_mps += std::fabs(v);
      if (v < kReversing_mps) ++stats.reversing_rows;
    }
    stats.rows += r.obs.size() / kCarStateDim;
    ++stats.episodes;
    if (progress != nullptr) progress(e + 1, recipe.episodes, progress_user);
  }
  if (stats_out != nullptr) *stats_out = stats;
  return Status::kOk;
}

}  // namespace xd::sim
