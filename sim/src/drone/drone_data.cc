// Grid A* plus PID rollouts: the drone dataset generator.
#include "xd/sim/drone_data.h"

#include <math.h>

#include <algorithm>
#include <cstdio>
#include <queue>
#include <string>
#include <utility>

#include "xd/rtcore/random.h"

namespace xd::sim {
namespace {

// The 18 neighbours: 6 face and 12 edge offsets of the cube lattice.
struct Offset {
  int di, dj, dk;
};
constexpr Offset kOffsets[18] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, 0, 1},   {0, 0, -1},
                                 {1, 1, 0},  {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, 0, 1},  {1, 0, -1},
                                 {-1, 0, 1}, {-1, 0, -1}, {0, 1, 1}, {0, 1, -1}, {0, -1, 1}, {0, -1, -1}};
constexpr int kOpposite[18] = {1, 0, 3, 2, 5, 4, 9, 8, 7, 6, 13, 12, 11, 10, 17, 16, 15, 14};
constexpr uint32_t kNone = 0xFFFFFFFFu;
constexpr uint32_t kStartNode = 0xFFFFFFFEu;

float clampf(float x, float lo, float hi) { return std::min(hi, std::max(lo, x)); }

// The point at arc length s along the polyline and the unit tangent there.
void along(const std::vector<Vec3>& path, const std::vector<float>& cum, float s, Vec3* p, Vec3* tangent) {
  if (s >= cum.back()) {
    *p = path.back();
    *tangent = Vec3{};
    return;
  }
  const size_t i = static_cast<size_t>(std::upper_bound(cum.begin(), cum.end(), s) - cum.begin()) - 1;
  const float len = cum[i + 1] - cum[i];
  const Vec3 d = path[i + 1] - path[i];
  *p = path[i] + ((s - cum[i]) / len) * d;
  *tangent = (1.0f / len) * d;
}

}  // namespace

Vec3 PidTracker3::command(const DroneState& s, Vec3 p_ref, Vec3 v_ref, float dt_s) {
  const Vec3 e = p_ref - s.position_m;
  const float lim = gains_.integral_limit;
  integral_ = {clampf(integral_.x + dt_s * e.x, -lim, lim), clampf(integral_.y + dt_s * e.y, -lim, lim),
               clampf(integral_.z + dt_s * e.z, -lim, lim)};
  return gains_.kp * e + gains_.kd * (v_ref - s.velocity_mps) + gains_.ki * integral_;
}

FreeSpaceGrid::FreeSpaceGrid(const BridgeCollider& collider, float world_size_m, float resolution_m, float radius_m,
                             int edge_samples)
    : collider_(collider), resolution_m_(resolution_m), radius_m_(radius_m), edge_samples_(edge_samples) {
  n_ = static_cast<int>(floorf(world_size_m / resolution_m + 1e-4f)) - 1;
  const size_t count = static_cast<size_t>(n_) * n_ * n_;
  free_.assign(count, 0);
  for (uint32_t v = 0; v < count; ++v) {
    free_[v] = collider_.sphere_collides(position(v), radius_m_) ? 0 : 1;
    free_count_ += free_[v];
  }
  edge_state_.assign(count * 18, 0);
  g_.assign(count, INFINITY);
  parent_.assign(count, kNone);
}

Vec3 FreeSpaceGrid::position(uint32_t v) const {
  const int i = static_cast<int>(v % n_), j = static_cast<int>((v / n_) % n_), k = static_cast<int>(v / (n_ * n_));
  return {resolution_m_ * (i + 1), resolution_m_ * (j + 1), resolution_m_ * (k + 1)};
}

bool FreeSpaceGrid::edge_free(uint32_t v, int dir) {
  uint8_t& state = edge_state_[static_cast<size_t>(v) * 18 + dir];
  if (state == 0) {
    const int i = static_cast<int>(v % n_), j = static_cast<int>((v / n_) % n_), k = static_cast<int>(v / (n_ * n_));
    const Offset o = kOffsets[dir];
    const int ni = i + o.di, nj = j + o.dj, nk = k + o.dk;
    const bool in_grid = ni >= 0 && nj >= 0 && nk >= 0 && ni < n_ && nj < n_ && nk < n_;
    const uint32_t w = in_grid ? index(ni, nj, nk) : 0;
    const bool ok =
        in_grid && free_[v] && free_[w] && collider_.segment_free(position(v), position(w), radius_m_, edge_samples_);
    state = ok ? 1 : 2;
    if (in_grid) edge_state_[static_cast<size_t>(w) * 18 + kOpposite[dir]] = state;
  }
  return state == 1;
}

int FreeSpaceGrid::attach(Vec3 p, uint32_t* vertices, float* costs) const {
  // The 6 nearest lattice points lie within the 4x4x4 block around p.
  const auto cell = [&](float x) { return static_cast<int>(floorf(x / resolution_m_)) - 1; };
  std::pair<float, uint32_t> near[64];
  int count = 0;
  for (int dk = -1; dk <= 2; ++dk) {
    for (int dj = -1; dj <= 2; ++dj) {
      for (int di = -1; di <= 2; ++di) {
        const int i = cell(p.x) + di, j = cell(p.y) + dj, k = cell(p.z) + dk;
        if (i < 0 || j < 0 || k < 0 || i >= n_ || j >= n_ || k >= n_) continue;
        const uint32_t v = index(i, j, k);
        near[count++] = {distance(p, position(v)), v};
      }
    }
  }
  std::sort(near, near + count);
  int attached = 0;
  for (int c = 0; c < std::min(count, 6); ++c) {
    const uint32_t v = near[c].second;
    if (free_[v] && collider_.segment_free(p, position(v), radius_m_, edge_samples_)) {
      vertices[attached] = v;
      costs[attached++] = near[c].first;
    }
  }
  return attached;
}

bool FreeSpaceGrid::plan(Vec3 p, Vec3 q, std::vector<Vec3>* path) {
  uint32_t start_v[6], goal_v[6];
  float start_c[6], goal_c[6];
  const int ns = attach(p, start_v, start_c), ng = attach(q, goal_v, goal_c);
  if (ns == 0 || ng == 0) return false;
  for (uint32_t v : touched_) {
    g_[v] = INFINITY;
    parent_[v] = kNone;
  }
  touched_.clear();
  const auto h = [&](uint32_t v) { return distance(position(v), q); };
  using Item = std::pair<float, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  for (int s = 0; s < ns; ++s) {
    if (start_c[s] < g_[start_v[s]]) {
      if (g_[start_v[s]] == INFINITY) touched_.push_back(start_v[s]);
      g_[start_v[s]] = start_c[s];
      parent_[start_v[s]] = kStartNode;
      open.push({start_c[s] + h(start_v[s]), start_v[s]});
    }
  }
  float best_total = INFINITY;
  uint32_t best_end = kNone;
  while (!open.empty()) {
    const auto [f, v] = open.top();
    open.pop();
    if (f >= best_total) break;
    if (f > g_[v] + h(v) + 1e-5f) continue;  // a stale entry
    for (int gi = 0; gi < ng; ++gi) {
      if (goal_v[gi] == v && g_[v] + goal_c[gi] < best_total) {
        best_total = g_[v] + goal_c[gi];
        best_end = v;
      }
    }
    const Vec3 pv = position(v);
    for (int dir = 0; dir < 18; ++dir) {
      if (!edge_free(v, dir)) continue;
      const Offset o = kOffsets[dir];
      const uint32_t w = v + static_cast<uint32_t>((o.dk * n_ + o.dj) * n_ + o.di);
      const float g = g_[v] + distance(pv, position(w));
      if (g < g_[w]) {
        if (g_[w] == INFINITY) touched_.push_back(w);
        g_[w] = g;
        parent_[w] = v;
        open.push({g + h(w), w});
      }
    }
  }
  if (best_end == kNone) return false;
  path->clear();
  path->push_back(q);
  for (uint32_t v = best_end; v != kStartNode; v = parent_[v]) path->push_back(position(v));
  path->push_back(p);
  std::reverse(path->begin(), path->end());
  return true;
}

Status generate_drone_dataset(const Bridge& bridge, const DroneParams& drone, const DroneDataRecipe& recipe,
                              uint64_t seed, Dataset* out, DroneDataStats* stats, ProgressFn progress,
                              void* progress_user) {
  if (out == nullptr || recipe.episodes == 0 || recipe.rows_per_episode == 0 || recipe.edge_samples < 2 ||
      !(recipe.grid_resolution_m >= 0.05f && recipe.grid_resolution_m <= 2.0f) || !(recipe.plan_margin_m >= 0.0f) ||
      !(recipe.min_speed_mps > 0.0f && recipe.max_speed_mps >= recipe.min_speed_mps) ||
      static_cast<uint64_t>(recipe.episodes) * recipe.rows_per_episode > (1ull << 31)) {
    return Status::kInvalidArgument;
  }
  DroneDataStats local;
  DroneWorld world(bridge, drone, 1);
  const float size = bridge.params.world_size_m;
  FreeSpaceGrid grid(world.collider(), size, recipe.grid_resolution_m, drone.radius_m + recipe.plan_margin_m,
                     recipe.edge_samples);
  local.grid_vertices = grid.vertex_count();
  local.grid_free_vertices = grid.free_count();
  Dataset d;
  d.env = "drone-bridge-s" + std::to_string(bridge.params.seed);
  d.observation_dim = 6;
  d.action_dim = 3;
  d.observations.reserve(static_cast<size_t>(recipe.episodes) * recipe.rows_per_episode * 6);
  d.actions.reserve(static_cast<size_t>(recipe.episodes) * recipe.rows_per_episode * 3);
  Pcg32 rng(seed, 0xd20e);
  const uint32_t max_attempts = recipe.max_attempts != 0 ? recipe.max_attempts : 20u * recipe.episodes;
  const float margin = recipe.grid_resolution_m;
  std::vector<Vec3> path;
  std::vector<float> cum;
  std::vector<float> obs, act;
  const auto sample_free = [&](Vec3* p) {
    for (int tries = 0; tries < 1000; ++tries) {
      *p = {margin + (size - 2 * margin) * rng.uniform_f(), margin + (size - 2 * margin) * rng.uniform_f(),
            margin + (size - 2 * margin) * rng.uniform_f()};
      if (!world.collider().sphere_collides(*p, drone.radius_m + recipe.plan_margin_m)) return true;
    }
    return false;
  };
  while (d.episodes() < recipe.episodes) {
    if (local.attempts >= max_attempts) {
      if (stats != nullptr) *stats = local;
      return Status::kOutOfRange;
    }
    ++local.attempts;
    Vec3 start, goal;
    const float speed = recipe.min_speed_mps + (recipe.max_speed_mps - recipe.min_speed_mps) * rng.uniform_f();
    if (!sample_free(&start) || !sample_free(&goal) || !grid.plan(start, goal, &path)) {
      ++local.discarded_no_path;
      continue;
    }
    cum.assign(1, 0.0f);
    std::vector<Vec3> kept{path[0]};  // drop zero-length pieces (start on a vertex)
    for (size_t i = 1; i < path.size(); ++i) {
      const float len = distance(kept.back(), path[i]);
      if (len > 1e-6f) {
        kept.push_back(path[i]);
        cum.push_back(cum.back() + len);
      }
    }
    if (kept.size() < 2) {
      ++local.discarded_no_path;
      continue;
    }
    world.set_state(0, DroneState{start, Vec3{}});
    world.reset_counters();
    PidTracker3 pid(recipe.pid);
    obs.clear();
    act.clear();
    for (uint32_t r = 0; r < recipe.rows_per_episode; ++r) {
      Vec3 p_ref, tangent;
      along(kept, cum, speed * drone.dt_s * static_cast<float>(r), &p_ref, &tangent);
      const DroneState s = world.state(0);
      const Vec3 a = world.clip_accel(pid.command(s, p_ref, speed * tangent, drone.dt_s));
      const float row_obs[6] = {s.position_m.x, s.position_m.y, s.position_m.z,
                                s.velocity_mps.x, s.velocity_mps.y, s.velocity_mps.z};
      obs.insert(obs.end(), row_obs, row_obs + 6);
      act.insert(act.end(), {a.x, a.y, a.z});
      world.step(&a);
      if (world.contact_steps(0) > 0 || world.out_of_bounds_steps(0) > 0) break;
    }
    if (world.contact_steps(0) > 0) {
      ++local.discarded_contact;
      continue;
    }
    if (world.out_of_bounds_steps(0) > 0) {
      ++local.discarded_out_of_box;
      continue;
    }
    d.observations.insert(d.observations.end(), obs.begin(), obs.end());
    d.actions.insert(d.actions.end(), act.begin(), act.end());
    d.episode_ends.push_back(static_cast<uint32_t>(d.rows()));
    if (progress != nullptr) progress(static_cast<uint32_t>(d.episodes()), recipe.episodes, progress_user);
  }
  if (stats != nullptr) *stats = local;
  *out = std::move(d);
  return Status::kOk;
}

}  // namespace xd::sim
