// Tests of the plan stage's last act (issue 21; paper, 2): the replay of a plan before it is written and the
// unplanning of the steps it rejects, on hand-made plans whose answers are derived by hand.
#include "core/plan_check.h"
#include "pipeline/plan_replay.h"
#include "tests/contacts_fixtures.h"

#include <gtest/gtest.h>

using namespace asmplan;
using namespace asmplan::test;

namespace {
TreeNode leaf(const std::string& p) {
  TreeNode n;
  n.parts = {p};
  return n;
}
TreeNode join(TreeNode base, TreeNode moving, int step) {
  TreeNode n;
  n.parts = tree_parts(base);
  for (const auto& p : tree_parts(moving)) n.parts.push_back(p);
  n.step = step;
  n.children = {std::move(base), std::move(moving)};
  return n;
}
Step step(int index, std::vector<std::string> moving, std::vector<std::string> base, Vec3 d) {
  Step s;
  s.index = index;
  s.moving = std::move(moving);
  s.base = std::move(base);
  s.insert_direction = d;
  return s;
}
// A stack: plate (base), block on it, lid on the block, a pin into the lid: steps 1, 2, 3 insert along -Z.
struct Stack {
  Assembly a;
  std::vector<Mesh> meshes;
  Plan plan;
  explicit Stack(Vec3 lid_direction) {
    meshes = {box({-10, -10, -2}, {10, 10, 0}), box({-5, -5, 0}, {5, 5, 4}), box({-5, -5, 4}, {5, 5, 6}),
              cylinder(1, 24, 6, 9)};
    a = assembly_of(meshes, 0.05);
    std::vector<std::string> n;
    for (const auto& p : a.parts) n.push_back(p.name);
    plan.steps = {step(1, {n[1]}, {n[0]}, -Vec3::UnitZ()), step(2, {n[2]}, {n[0], n[1]}, lid_direction),
                  step(3, {n[3]}, {n[0], n[1], n[2]}, -Vec3::UnitZ())};
    plan.tree = join(join(join(leaf(n[0]), leaf(n[1]), 1), leaf(n[2]), 2), leaf(n[3]), 3);
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& p : a.parts) n.push_back(p.name);
    return n;
  }
};
}  // namespace

// A plan whose every step is free replays clean; a step whose lid comes in sideways through the block it
// rests on... is free too (it slides on the block's top): the same lid from below, through the block, is not.
TEST(PlanReplay, RejectsOnlyTheStepThatCollides) {
  Stack ok(-Vec3::UnitZ());
  EXPECT_TRUE(replay_plan(ok.plan, ok.names(), ok.meshes, 0.05, {}).colliding.empty());
  Stack slide(Vec3::UnitX());
  EXPECT_TRUE(replay_plan(slide.plan, slide.names(), slide.meshes, 0.05, {}).colliding.empty());
  Stack up(Vec3::UnitZ());   // the lid inserted upwards: it comes from below, through the plate and the block
  ndbg::VerifyReport r = replay_plan(up.plan, up.names(), up.meshes, 0.05, {});
  ASSERT_EQ(r.colliding.size(), 1u);
  EXPECT_EQ(r.colliding.begin()->first, 2);
}

// Unplanning step 2 of the stack: its node becomes the locked leaf {plate, block, lid}, steps 1 and 2 go,
// step 3 becomes step 1, the plan is partial and still passes the readers' checks.
TEST(PlanReplay, UnplanTurnsTheNodeIntoALockedLeaf) {
  Stack s(Vec3::UnitZ());
  s.plan.status = "complete";
  EXPECT_EQ(unplan_steps(s.plan, {{2, "step 2: lid hits block"}}), 2);
  EXPECT_EQ(s.plan.status, "partial");
  ASSERT_EQ(s.plan.steps.size(), 1u);
  EXPECT_EQ(s.plan.steps[0].index, 1);
  EXPECT_EQ(s.plan.steps[0].moving, std::vector<std::string>{s.a.parts[3].name});
  EXPECT_EQ(s.plan.tree.step, 1);
  ASSERT_EQ(s.plan.tree.children.size(), 2u);
  EXPECT_TRUE(s.plan.tree.children[0].children.empty());
  EXPECT_EQ(s.plan.tree.children[0].parts.size(), 3u);
  ASSERT_EQ(s.plan.locked.size(), 1u);
  EXPECT_EQ(s.plan.locked[0].parts.size(), 3u);
  EXPECT_NE(s.plan.locked[0].reason.find("lid hits block"), std::string::npos);
  EXPECT_NO_THROW(validate_plan(s.a, s.plan, "plan.json"));
  // Nothing to unplan: nothing changes.
  Stack t(-Vec3::UnitZ());
  EXPECT_EQ(unplan_steps(t.plan, {}), 0);
  EXPECT_EQ(t.plan.steps.size(), 3u);
}

// A fastener threaded into what it fastens is an insertion, not a collision: insertion_pairs names the pair
// when contacts.json records their interference and plan.fasteners says the one fastens the other.
TEST(PlanReplay, FastenerInsertionsAreNotCollisions) {
  Plan p;
  FastenerUse f;
  f.name = "screw";
  f.fastens = {"plate"};
  p.fasteners = {f};
  ContactSet c;
  Interference x;
  x.a = 0;
  x.b = 3;
  x.a_name = "plate";
  x.b_name = "screw";
  c.interferences = {x};
  auto pairs = insertion_pairs(p, c);
  EXPECT_EQ(pairs.size(), 1u);
  EXPECT_TRUE(pairs.count({0, 3}));
  c.interferences[0].a_name = "other";
  EXPECT_TRUE(insertion_pairs(p, c).empty());
}
