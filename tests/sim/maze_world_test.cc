// Box2D dynamics of the point maze: free steps, pushes into walls and corners, long random
// walks, several agents, bad input, and a determinism hash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "xd/rtcore/hash.h"
#include "xd/rtcore/random.h"
#include "xd/sim/maze_world.h"

namespace xd::sim {
namespace {

// Float32 positions up to |x| = 54 m have a 4e-6 m ulp; five substep increments and the
// velocity division round a few times, so a free step matches s + 0.2 a to ~1e-5 m.
constexpr float kFreeStepTolerance_m = 1e-5f;

const MazeLayout& giant() { return MazeLayout::get(MazeKind::kGiant); }

Vec2 random_action(Pcg32& rng, float range) {
  return {static_cast<float>(rng.uniform(-range, range)), static_cast<float>(rng.uniform(-range, range))};
}

TEST(MazeWorld, FreeStepIsDisplacementOfClippedAction) {
  MazeWorld world(giant());
  Pcg32 rng(7);
  for (int n = 0; n < 500; ++n) {
    // Anywhere within 1 m of a free cell's centre is > 0.2 + 0.7 m from every wall.
    const Cell c = giant().free_cells()[rng.bounded(static_cast<uint32_t>(giant().free_cells().size()))];
    const Vec2 s = MazeLayout::cell_center(c) + Vec2{static_cast<float>(rng.uniform(-1, 1)),
                                                     static_cast<float>(rng.uniform(-1, 1))};
    const Vec2 a = random_action(rng, 2.0f);  // half of them need clipping
    ASSERT_EQ(world.set_position(0, s), Status::kOk);
    ASSERT_EQ(world.step(a), Status::kOk);
    const Vec2 expected = s + kActionScale_m * clip_action(a);
    const Vec2 got = world.position(0);
    ASSERT_NEAR(got.x, expected.x, kFreeStepTolerance_m) << "from (" << s.x << ", " << s.y << ")";
    ASSERT_NEAR(got.y, expected.y, kFreeStepTolerance_m);
  }
}

TEST(MazeWorld, ClipsEachAxisToUnit) {
  const Vec2 c = clip_action({3.0f, -7.0f});
  EXPECT_EQ(c.x, 1.0f);
  EXPECT_EQ(c.y, -1.0f);
  const Vec2 in = clip_action({0.25f, -0.5f});
  EXPECT_EQ(in.x, 0.25f);
  EXPECT_EQ(in.y, -0.5f);
}

// Pushes the point from a cell centre in direction `a` for 60 steps (12 m: far past the wall).
Vec2 push(MazeWorld& world, Vec2 start, Vec2 a, int steps = 60) {
  EXPECT_EQ(world.set_position(0, start), Status::kOk);
  for (int k = 0; k < steps; ++k) {
    EXPECT_EQ(world.step(a), Status::kOk);
    // Never inside, not even in the step that first reaches the wall.
    EXPECT_GE(world.walls().distance_to_walls_m(world.position(0)), kAgentRadius_m) << "step " << k;
  }
  return world.position(0);
}

TEST(MazeWorld, PushIntoEachWallFaceStopsJustOutsideTheRadius) {
  MazeWorld world(giant());
  // Every free cell with a wall neighbour, pushed straight into that wall face.
  float min_gap = 1e9f, max_gap = 0.0f;
  int faces = 0;
  const int di[4] = {-1, 0, 1, 0}, dj[4] = {0, -1, 0, 1};
  for (const Cell& c : giant().free_cells()) {
    for (int k = 0; k < 4; ++k) {
      if (!giant().is_wall({c.i + di[k], c.j + dj[k]})) continue;
      const Vec2 centre = MazeLayout::cell_center(c);
      const Vec2 end = push(world, centre, {static_cast<float>(dj[k]), static_cast<float>(di[k])});
      // The face lies 2 m from the centre along the push; the gap is centre-to-face.
      const float gap = dj[k] != 0 ? 2.0f - std::fabs(end.x - centre.x) : 2.0f - std::fabs(end.y - centre.y);
      const float sideways = dj[k] != 0 ? end.y - centre.y : end.x - centre.x;
      EXPECT_GE(gap, kAgentRadius_m) << "inside the wall at cell (" << c.i << ", " << c.j << ")";
      EXPECT_LE(gap, kAgentRadius_m + 0.02f) << "stopped short at cell (" << c.i << ", " << c.j << ")";
      EXPECT_NEAR(sideways, 0.0f, 1e-4f);
      min_gap = std::fmin(min_gap, gap);
      max_gap = std::fmax(max_gap, gap);
      ++faces;
    }
  }
  EXPECT_GT(faces, 100);
  // The figure quoted in docs/maze-world.md comes from this line.
  std::printf("stop distance from a wall face over %d faces: min %.5f m, max %.5f m\n", faces, min_gap, max_gap);
}

TEST(MazeWorld, ConcaveCornerStopsOnBothAxes) {
  MazeWorld world(giant());
  // Cell (1,1): walls left (1,0) and below (0,1); its corner is at (-2, -2).
  const Vec2 end = push(world, MazeLayout::cell_center({1, 1}), {-1.0f, -1.0f});
  EXPECT_GE(end.x + 2.0f, kAgentRadius_m);
  EXPECT_GE(end.y + 2.0f, kAgentRadius_m);
  EXPECT_LE(end.x + 2.0f, kAgentRadius_m + 0.02f);
  EXPECT_LE(end.y + 2.0f, kAgentRadius_m + 0.02f);
}

TEST(MazeWorld, SlidesAlongAWallWithoutFriction) {
  MazeWorld world(giant());
  // Cell (1,3) of giant opens to the right along row 1; the wall below is (0,3).
  // Push down and right: down is blocked, the right component must keep its 0.2 m/step.
  const Vec2 start = MazeLayout::cell_center({1, 3});
  ASSERT_EQ(world.set_position(0, start), Status::kOk);
  for (int k = 0; k < 15; ++k) ASSERT_EQ(world.step({1.0f, -1.0f}), Status::kOk);  // now on the wall
  const Vec2 before = world.position(0);
  for (int k = 0; k < 10; ++k) ASSERT_EQ(world.step({1.0f, -1.0f}), Status::kOk);
  const Vec2 after = world.position(0);
  EXPECT_NEAR(after.x - before.x, 10 * kActionScale_m, 1e-3f);
  EXPECT_NEAR(after.y, before.y, 1e-3f);
  EXPECT_GE(after.y + 2.0f, kAgentRadius_m);
}

TEST(MazeWorld, ConvexCornerIsRoundedNotEntered) {
  MazeWorld world(giant());
  // Giant cell (2,3) is free with the wall (2,4) to its right; (1,4) below that wall is
  // free. Starting just left of the wall's lower-left corner (10, 2) and pushing right and
  // up, the disk meets the corner, slides up the wall's left face and ends in the concave
  // corner of cell (3,3): it must keep 0.7 m from every wall throughout.
  ASSERT_TRUE(giant().is_free({2, 3}));
  ASSERT_TRUE(giant().is_wall({2, 4}));
  ASSERT_TRUE(giant().is_free({1, 4}));
  ASSERT_EQ(world.set_position(0, {9.0f, 2.0f}), Status::kOk);
  for (int k = 0; k < 80; ++k) {
    ASSERT_EQ(world.step({1.0f, 0.3f}), Status::kOk);
    const Vec2 p = world.position(0);
    ASSERT_GE(giant().distance_to_walls_m(p), kAgentRadius_m) << "step " << k;
  }
}

TEST(MazeWorld, LongRandomWalkNeverLeavesFreeSpace) {
  for (MazeKind kind : {MazeKind::kMedium, MazeKind::kLarge, MazeKind::kGiant}) {
    const MazeLayout& m = MazeLayout::get(kind);
    MazeWorld world(m);
    Pcg32 rng(11, static_cast<uint64_t>(kind));
    ASSERT_EQ(world.set_position(0, MazeLayout::cell_center(m.free_cells().front())), Status::kOk);
    float min_clearance = 1e9f;
    Vec2 a;
    for (int k = 0; k < 20000; ++k) {
      if (k % 10 == 0) a = random_action(rng, 1.5f);  // persistent pushes, often into walls
      ASSERT_EQ(world.step(a), Status::kOk);
      const Vec2 p = world.position(0);
      const float clearance = m.distance_to_walls_m(p);
      min_clearance = std::fmin(min_clearance, clearance);
      ASSERT_GE(clearance, kAgentRadius_m) << maze_kind_name(kind) << " step " << k << " at " << p.x << ", " << p.y << " action " << a.x << ", " << a.y;
      ASSERT_TRUE(m.is_free(MazeLayout::cell_of(p)));
    }
    std::printf("%s: min clearance over 20000 random steps %.5f m\n", maze_kind_name(kind), min_clearance);
  }
}

TEST(MazeWorld, AgentsCollideWithEachOther) {
  // Two agents in giant's row-1 corridor (cells (1,3)..(1,8)), driven at each other.
  MazeWorld world(giant(), MazeWorldDef{2, 5, true});
  ASSERT_EQ(world.set_position(0, MazeLayout::cell_center({1, 3})), Status::kOk);
  ASSERT_EQ(world.set_position(1, MazeLayout::cell_center({1, 6})), Status::kOk);
  const Vec2 actions[2] = {{1.0f, 0.0f}, {-1.0f, 0.0f}};
  float min_separation = 1e9f;
  for (int k = 0; k < 60; ++k) {
    ASSERT_EQ(world.step(actions, 2), Status::kOk);
    const Vec2 d = world.position(1) - world.position(0);
    min_separation = std::fmin(min_separation, std::sqrt(d.x * d.x + d.y * d.y));
  }
  EXPECT_GE(min_separation, 2 * kAgentRadius_m - 0.02f);
  EXPECT_LT(world.position(0).x, world.position(1).x);  // nobody passed through
}

TEST(MazeWorld, AgentContactsCanBeSwitchedOff) {
  MazeWorld world(giant(), MazeWorldDef{2, 5, false});
  ASSERT_EQ(world.set_position(0, MazeLayout::cell_center({1, 3})), Status::kOk);
  ASSERT_EQ(world.set_position(1, MazeLayout::cell_center({1, 6})), Status::kOk);
  const Vec2 actions[2] = {{1.0f, 0.0f}, {-1.0f, 0.0f}};
  for (int k = 0; k < 60; ++k) ASSERT_EQ(world.step(actions, 2), Status::kOk);
  EXPECT_GT(world.position(0).x, world.position(1).x);  // they passed through each other
}

TEST(MazeWorld, RejectsBadInput) {
  MazeWorld world(giant());
  EXPECT_EQ(world.set_position(0, {4.0f, 0.0f}), Status::kInvalidArgument);  // wall cell (1,2)
  EXPECT_EQ(world.set_position(0, {1.5f, 0.0f}), Status::kInvalidArgument);  // disk overlaps it
  EXPECT_EQ(world.set_position(0, {NAN, 0.0f}), Status::kInvalidArgument);
  EXPECT_EQ(world.set_position(1, {0.0f, 0.0f}), Status::kOutOfRange);
  ASSERT_EQ(world.set_position(0, {0.0f, 0.0f}), Status::kOk);
  EXPECT_EQ(world.step({NAN, 1.0f}), Status::kInvalidArgument);
  const Vec2 two[2] = {};
  EXPECT_EQ(world.step(two, 2), Status::kInvalidArgument);
  EXPECT_EQ(world.position(0).x, 0.0f);
  EXPECT_EQ(world.position(0).y, 0.0f);
}

uint64_t random_walk_hash(uint64_t seed, int agents) {
  MazeWorld world(giant(), MazeWorldDef{agents, 5, true});
  const Cell starts[3] = {{1, 3}, {1, 5}, {1, 7}};
  for (int k = 0; k < agents; ++k) EXPECT_EQ(world.set_position(k, MazeLayout::cell_center(starts[k])), Status::kOk);
  Pcg32 rng(seed);
  uint64_t h = kFnv1a64Offset;
  Vec2 actions[3];
  for (int step = 0; step < 3000; ++step) {
    for (int k = 0; k < agents; ++k) actions[k] = random_action(rng, 1.2f);
    EXPECT_EQ(world.step(actions, agents), Status::kOk);
    const uint64_t s = world.state_hash();
    h = fnv1a64(&s, sizeof(s), h);
  }
  return h;
}

TEST(MazeWorld, SameSeedAndActionsGiveBitIdenticalStates) {
  const uint64_t a = random_walk_hash(3, 3);
  const uint64_t b = random_walk_hash(3, 3);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, random_walk_hash(4, 3));  // the hash does see the states
  std::printf("determinism hash (seed 3, 3 agents, 3000 steps): %016llx\n", static_cast<unsigned long long>(a));
}

}  // namespace
}  // namespace xd::sim
