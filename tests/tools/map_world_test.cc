// A user's map as the evaluator's world: the map-aware optimum (against a breadth-first search
// done by hand, and one written here from scratch), the map-aware expert driving the Box2D point
// through the shipped test maze closed loop, random problem files in the map's frame, pictures,
// and a shipped pack evaluated on a map of its own maze with the same results as on the maze.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "closed_loop.h"
#include "eval_common.h"
#include "map_dataset.h"
#include "map_problems.h"
#include "optimal_steps.h"
#include "xd/hal/posix_clock.h"
#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/map_file.h"
#include "xd/sim/maze_world.h"
#include "xd/sim/movingai_map.h"
#include "xd/sim/problems_json.h"
#include "xd/sim/svg_plot.h"
#include "xd/sim/tasks.h"

namespace xd::eval {
namespace {

sim::LoadedMap movingai(const std::string& text, double cell_m) {
  sim::LoadedMap m;
  std::string error;
  EXPECT_EQ(sim::parse_movingai_map(text.data(), text.size(), cell_m, &m.grid, &error), Status::kOk) << error;
  EXPECT_EQ(sim::build_wall_map(m.grid, sim::kAgentRadius_m, &m.walls, &error), Status::kOk) << error;
  return m;
}

sim::LoadedMap test_maze() {
  sim::LoadedMap m;
  std::string error;
  EXPECT_EQ(sim::load_map_file(std::string(XD_TEST_MAP_DIR) + "/grid-maze-9x12.yaml", sim::MapFileOptions{},
                               &m, &error),
            Status::kOk)
      << error;
  return m;
}

// GIVEN a 3-cell corridor of 2 m cells (free x 2..8 m, y 2..4 m) WHEN the optimum from (3, 3) to
// (7, 3) is asked THEN it is the hand count: the 0.7 m disk keeps the lattice at x 2.8 .. 7.2;
// the goal's 1 m disk holds the nodes x >= 6.0; from 3.0 that is 15 steps of 0.2 m.
TEST(MapOptimum, CorridorMatchesTheHandCount) {
  const sim::LoadedMap m = movingai("type octile\nheight 3\nwidth 5\nmap\n@@@@@\n@...@\n@@@@@\n", 2.0);
  const OptimalSteps opt(m.walls);
  EXPECT_EQ(opt.steps({3.0f, 3.0f}, {7.0f, 3.0f}), 15);
  EXPECT_EQ(opt.steps({3.0f, 3.0f}, {3.5f, 3.0f}), 0);
  EXPECT_EQ(opt.steps({3.0f, 2.2f}, {7.0f, 3.0f}), -1) << "a start whose disk overlaps the wall has none";
}

// The same search written plainly here: BFS with king moves on the 0.2 m lattice, each move
// needing the clearance at its end and at its midpoint, the clearance from a scan of all boxes.
int reference_steps(const sim::WallMap& w, sim::Vec2 start, sim::Vec2 goal) {
  const sim::Vec2 lo = w.min_corner(), hi = w.max_corner();
  const float pitch = 0.2f;
  const int nx = static_cast<int>(std::floor((hi.x - lo.x) / pitch)) + 1;
  const int ny = static_cast<int>(std::floor((hi.y - lo.y) / pitch)) + 1;
  auto clear = [&](float x, float y) {
    if (!w.inside_bounds({x, y})) return false;
    float best = INFINITY;
    for (const sim::WallRect& b : w.walls()) {
      const float dx = std::fmax(std::fabs(x - b.center.x) - b.half_x_m, 0.0f);
      const float dy = std::fmax(std::fabs(y - b.center.y) - b.half_y_m, 0.0f);
      best = std::fmin(best, dx * dx + dy * dy);
    }
    return std::sqrt(best) >= 0.7f;
  };
  std::vector<int> dist(static_cast<size_t>(nx) * ny, -1);
  std::deque<int> queue;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      const float px = lo.x + 0.5f * pitch * (2 * x), py = lo.y + 0.5f * pitch * (2 * y);
      if (clear(px, py) && std::hypot(px - goal.x, py - goal.y) <= 1.0f) {
        dist[static_cast<size_t>(y) * nx + x] = 0;
        queue.push_back(y * nx + x);
      }
    }
  }
  const int sx = static_cast<int>(std::lround((start.x - lo.x) / pitch));
  const int sy = static_cast<int>(std::lround((start.y - lo.y) / pitch));
  while (!queue.empty()) {
    const int n = queue.front();
    queue.pop_front();
    const int x = n % nx, y = n / nx;
    if (x == sx && y == sy) return dist[static_cast<size_t>(n)];
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int mx = x + dx, my = y + dy;
        if ((dx == 0 && dy == 0) || mx < 0 || my < 0 || mx >= nx || my >= ny) continue;
        if (dist[static_cast<size_t>(my) * nx + mx] >= 0) continue;
        if (!clear(lo.x + 0.5f * pitch * (2 * mx), lo.y + 0.5f * pitch * (2 * my))) continue;
        if (!clear(lo.x + 0.5f * pitch * (2 * x + dx), lo.y + 0.5f * pitch * (2 * y + dy))) continue;
        dist[static_cast<size_t>(my) * nx + mx] = dist[static_cast<size_t>(n)] + 1;
        queue.push_back(my * nx + mx);
      }
    }
  }
  return -1;
}

// GIVEN a small L-shaped map with a U-turn WHEN the optimum is asked between lattice points
// THEN it equals the plain BFS above, which goes around the corners, never through them.
TEST(MapOptimum, EqualsAPlainBfsOnASmallMap) {
  const sim::LoadedMap m =
      movingai("type octile\nheight 5\nwidth 5\nmap\n@@@@@\n@...@\n@@@.@\n@...@\n@@@@@\n", 2.0);
  const OptimalSteps opt(m.walls);
  const sim::Vec2 points[] = {{3.0f, 7.0f}, {3.0f, 3.0f}, {7.0f, 5.0f}, {5.0f, 7.0f}, {7.0f, 3.0f}};
  for (const sim::Vec2& a : points) {
    for (const sim::Vec2& b : points) {
      EXPECT_EQ(opt.steps(a, b), reference_steps(m.walls, a, b))
          << a.x << "," << a.y << " -> " << b.x << "," << b.y;
    }
  }
  // Around the U: much more than the 4 m straight line through the wall (15 steps).
  EXPECT_GT(opt.steps({3.0f, 7.0f}, {3.0f, 3.0f}), 30);
}

std::vector<sim::Problem> maze_problems(const sim::LoadedMap& m, uint64_t seed, uint32_t count) {
  const OptimalSteps opt(m.walls);
  MapProblemOptions po;
  po.count = count;
  po.seed = seed;
  std::vector<sim::Problem> out;
  std::string error;
  EXPECT_EQ(sample_map_problems(m.walls, opt, po, &out, &error), Status::kOk) << error;
  return out;
}

// GIVEN random problems on the shipped test maze WHEN the map-aware expert (descending the
// optimum's field) drives the Box2D point closed loop THEN every problem is reached, never
// with the disk in a wall, in about the optimum's step count.
TEST(MapClosedLoop, TheExpertReachesEveryGoalInAboutTheOptimum) {
  const sim::LoadedMap m = test_maze();
  const OptimalSteps opt(m.walls);
  const std::vector<sim::Problem> problems = maze_problems(m, 1, 20);
  double ratio_sum = 0;
  for (const sim::Problem& p : problems) {
    sim::MazeWorld world(m.walls);
    ASSERT_EQ(world.set_position(0, p.start), Status::kOk);
    const std::vector<int32_t> field = opt.goal_field(p.goal);
    ASSERT_FALSE(field.empty());
    int steps = -1;
    for (int t = 0; t < sim::kEvalEpisodeSteps; ++t) {
      const sim::Vec2 d = opt.descent_step(field, world.position(0));
      ASSERT_EQ(world.step(sim::clip_action({d.x / sim::kActionScale_m, d.y / sim::kActionScale_m})),
                Status::kOk);
      ASSERT_GE(m.walls.distance_to_walls_m(world.position(0)), sim::kAgentRadius_m - 1e-3f) << "step " << t;
      if (sim::is_success(world.position(0), p.goal)) {
        steps = t + 1;
        break;
      }
    }
    const int best = opt.steps(p.start, p.goal);
    ASSERT_GT(steps, 0) << "not reached: optimum " << best << " from " << p.start.x << "," << p.start.y
                        << " to " << p.goal.x << "," << p.goal.y << ", at " << world.position(0).x << ","
                        << world.position(0).y;
    EXPECT_LE(steps, best + 3) << "the expert follows the optimum's own lattice";
    EXPECT_GE(steps, best - 2) << "nothing beats the optimum by more than the snapping";
    ratio_sum += static_cast<double>(steps) / best;
  }
  std::printf("expert on grid-maze-9x12: %zu problems, steps / optimum %.3f on average\n", problems.size(),
              ratio_sum / problems.size());
}

TEST(MapProblems, AreDeterministicFreeReachableAndRoundTripAsAFile) {
  const sim::LoadedMap m = test_maze();
  const OptimalSteps opt(m.walls);
  const std::vector<sim::Problem> a = maze_problems(m, 4, 50), b = maze_problems(m, 4, 50),
                                  c = maze_problems(m, 5, 50);
  ASSERT_EQ(a.size(), 50u);
  bool same = true, differs = false;
  for (size_t k = 0; k < a.size(); ++k) {
    same = same && a[k].start.x == b[k].start.x && a[k].goal.y == b[k].goal.y;
    differs = differs || a[k].start.x != c[k].start.x;
    EXPECT_EQ(problem_error(m.walls, a[k]), "");
    const int steps = opt.steps(a[k].start, a[k].goal);
    EXPECT_GE(steps, 20);
    EXPECT_LE(steps, 600);
  }
  EXPECT_TRUE(same);
  EXPECT_TRUE(differs);
  sim::ProblemFile file;
  file.problems = a;
  const std::string text = sim::write_problems_json(file);
  EXPECT_EQ(text.find("maze"), std::string::npos);
  sim::ProblemFile back;
  std::string error;
  ASSERT_EQ(sim::parse_problems_json(text.data(), text.size(), &back, &error), Status::kOk) << error;
  ASSERT_EQ(back.problems.size(), a.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(back.problems[k].goal.x, a[k].goal.x, 1e-4);
  // A point in a wall or outside the map is named.
  EXPECT_NE(problem_error(m.walls, {{-5.0f, 3.0f}, {6.0f, 6.0f}}).find("outside the map"), std::string::npos);
  EXPECT_NE(problem_error(m.walls, {{6.0f, 6.0f}, {2.0f, 2.0f}}).find("is in a wall"), std::string::npos);
}

TEST(MapPicture, DrawsEveryWallBoxButNotTheFrame) {
  const sim::LoadedMap m = test_maze();
  sim::PlotScene scene;
  scene.start_goal.push_back({{6.0f, 6.0f}, {42.0f, 30.0f}});
  const std::string svg = sim::render_svg(m.walls, scene);
  size_t rects = 0;
  for (size_t at = svg.find("<rect "); at != std::string::npos; at = svg.find("<rect ", at + 1)) ++rects;
  EXPECT_EQ(rects, m.walls.walls().size() - 4 + 1);  // boxes without the frame, + background
  EXPECT_NE(svg.find("<circle"), std::string::npos);
  // 48 m x 36 m at 12 px/m plus margins.
  EXPECT_NE(svg.find("width=\"596.0\""), std::string::npos) << svg.substr(0, 200);
}

// GIVEN OGBench large written as a ROS map (0.5 m pixels, origin (-6, -6): the maze's own frame)
// WHEN the shipped large pack runs the five tasks closed loop on the map's world THEN it reaches
// them as on the maze, with no heap: the map route changes where the world comes from, nothing else.
TEST(MapClosedLoop, AShippedPackOnAMapOfItsMazeReachesTheTasks) {
  const std::string pack = std::string(XD_PACK_DIR) + "/pointmaze-large-stitch.xdp";
  if (!std::filesystem::exists(pack)) GTEST_SKIP() << "no " << pack;
  const sim::MazeLayout& large = sim::MazeLayout::get(sim::MazeKind::kLarge);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "xd_map_world_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream pgm(dir / "large.pgm", std::ios::binary);
    pgm << "P5\n96 72\n255\n";
    for (int py = 0; py < 72; ++py) {
      for (int px = 0; px < 96; ++px) pgm.put(large.is_wall({8 - py / 8, px / 8}) ? '\0' : '\xfe');
    }
    std::ofstream(dir / "large.yaml") << "image: large.pgm\nresolution: 0.5\norigin: [-6.0, -6.0, 0.0]\n";
  }
  sim::LoadedMap m;
  std::string error;
  ASSERT_EQ(sim::load_map_file((dir / "large.yaml").string(), sim::MapFileOptions{}, &m, &error), Status::kOk)
      << error;
  EXPECT_EQ(m.walls.min_corner().x, large.min_corner().x);
  EXPECT_EQ(m.walls.max_corner().y, large.max_corner().y);
  hal::PosixClock clock;
  LoadedPlanner loaded;
  ASSERT_EQ(load_planner(pack, planners::PlannerConfig{}, &clock, &loaded), "");
  EpisodeConfig config;
  config.request.link_k = loaded.planner.pack().meta().graph_k;
  const OptimalSteps on_map(m.walls), on_maze(large);
  for (int task = 1; task <= sim::kTaskCount; ++task) {
    Pcg32 rng(task, 0x7e57);
    sim::Problem problem;
    ASSERT_EQ(sim::sample_task_problem(sim::MazeKind::kLarge, task, rng, &problem), Status::kOk);
    EXPECT_EQ(problem_error(m.walls, problem), "");
    EXPECT_EQ(on_map.steps(problem.start, problem.goal), on_maze.steps(problem.start, problem.goal));
    config.request.seed = static_cast<uint64_t>(task);
    const EpisodeResult r = run_episode(loaded.planner, m.walls, problem, config, clock);
    EXPECT_EQ(r.error, "");
    EXPECT_TRUE(r.success) << "task " << task;
    EXPECT_EQ(r.heap_allocations, 0u);
  }
  std::filesystem::remove_all(dir);
}

uint64_t dataset_hash(const sim::Dataset& d) {
  uint64_t h = fnv1a64(d.observations.data(), d.observations.size() * sizeof(float));
  return fnv1a64(d.actions.data(), d.actions.size() * sizeof(float), h);
}

// GIVEN the test maze WHEN stitch and explore datasets are generated THEN reruns are bit-identical,
// every row keeps the point's clearance, and without noise the stitch expert arrives (within the
// 120-step bound) and then holds still at its goal for the rest of the 201 rows.
TEST(MapDataset, StitchAndExploreAreDeterministicAndValid) {
  const sim::LoadedMap m = test_maze();
  const OptimalSteps opt(m.walls);
  for (sim::DatasetKind kind : {sim::DatasetKind::kStitch, sim::DatasetKind::kExplore}) {
    MapDatasetRecipe recipe = map_recipe(kind);
    recipe.episodes = 12;
    sim::Dataset a, b, c;
    std::string error;
    ASSERT_EQ(generate_map_dataset(m.walls, opt, "grid", recipe, 9, &a, &error), Status::kOk) << error;
    ASSERT_EQ(generate_map_dataset(m.walls, opt, "grid", recipe, 9, &b, &error), Status::kOk) << error;
    ASSERT_EQ(generate_map_dataset(m.walls, opt, "grid", recipe, 10, &c, &error), Status::kOk) << error;
    EXPECT_EQ(dataset_hash(a), dataset_hash(b));
    EXPECT_NE(dataset_hash(a), dataset_hash(c));
    EXPECT_EQ(a.env, std::string("pointmap-grid-") + sim::dataset_kind_name(kind));
    EXPECT_EQ(sim::validate_dataset(a, &error), Status::kOk) << error;
    EXPECT_EQ(a.rows(), 12u * recipe.rows_per_episode);
    for (size_t r = 0; r < a.rows(); ++r) {
      ASSERT_GE(m.walls.distance_to_walls_m({a.observation(r)[0], a.observation(r)[1]}),
                sim::kAgentRadius_m - 1e-3f);
    }
  }
  MapDatasetRecipe quiet = map_recipe(sim::DatasetKind::kStitch);
  quiet.episodes = 8;
  quiet.action_noise = 0.0f;
  sim::Dataset d;
  std::string error;
  ASSERT_EQ(generate_map_dataset(m.walls, opt, "grid", quiet, 3, &d, &error), Status::kOk) << error;
  for (size_t e = 0; e < d.episodes(); ++e) {
    const float* settled = d.observation(d.episode_begin(e) + 150);
    const float* last = d.observation(d.episode_end(e) - 1);
    EXPECT_LT(std::hypot(last[0] - settled[0], last[1] - settled[1]), 0.05) << "episode " << e;
  }
}

}  // namespace
}  // namespace xd::eval
