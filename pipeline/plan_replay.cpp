// Replaying a plan before it is written, and unplanning what collides (see plan_replay.h; issue 21).
#include "pipeline/plan_replay.h"

#include "core/parallel.h"
#include "geom/overlap.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <thread>

namespace asmplan {

std::set<std::pair<int, int>> insertion_pairs(const Plan& plan, const ContactSet& c) {
  std::map<std::string, std::set<std::string>> into;
  for (const auto& f : plan.fasteners) into[f.name].insert(f.fastens.begin(), f.fastens.end());
  for (const auto& f : plan.fasteners)
    for (const auto& g : plan.fasteners) into[f.name].insert(g.name);
  std::set<std::pair<int, int>> out;
  for (const auto& x : c.interferences)
    if (x.inserted >= 0 ||   // a recorded insertion (contacts.json): its overlap is the fit, not a collision
        (into.count(x.a_name) && into[x.a_name].count(x.b_name)) || (into.count(x.b_name) && into[x.b_name].count(x.a_name)))
      out.insert({std::min(x.a, x.b), std::max(x.a, x.b)});
  return out;
}

namespace {

// The questions verify_plan asks of the replay, in its order (a pair sweep or a path), and their answers.
struct Question {
  bool is_path = false;
  int i = -1, j = -1;                   // a pair sweep: part i removed along d, against j
  Vec3 d = Vec3::Zero();
  std::vector<int> moving, staying;     // a path step's parts and its densified path
  std::vector<Pose> path;
  ReplayHit answer;
};

bool same_question(const Question& q, int i, int j, const Vec3& d) { return !q.is_path && q.i == i && q.j == j && q.d == d; }
bool same_question(const Question& q, const std::vector<int>& mv, const std::vector<int>& st, const std::vector<Pose>& path) {
  return q.is_path && q.moving == mv && q.staying == st && q.path.size() == path.size();
}

}  // namespace

// verify_plan asks the same questions in the same order whatever the sweeps answer (only the overlaps, which
// are answered at once, steer it): a first pass records them, the replay answers them on `threads` threads,
// a second pass reads the answers back in order. The report does not depend on `threads`.
ndbg::VerifyReport replay_plan(const Plan& plan, const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                               double tolerance, const std::set<std::pair<int, int>>& skip, int threads) {
  Replayer replayer(meshes, tolerance);
  for (const auto& [a, b] : skip) replayer.allow(a, b);
  auto key = [](int i, int j) { return std::make_pair(std::min(i, j), std::max(i, j)); };
  std::vector<Question> asked;
  std::size_t next = 0;
  bool answering = false;
  auto answer = [&](auto&&... args) -> const ReplayHit& {
    if (next >= asked.size() || !same_question(asked[next], args...))
      throw std::logic_error("replay_plan: verify_plan asked other questions in its second pass (a bug)");
    return asked[next++].answer;
  };
  ndbg::PairSweep sweep = [&](int i, int j, const Vec3& d, double& dist, Vec3& at) {
    if (skip.count(key(i, j))) return false;
    if (!answering) {
      asked.push_back(Question{false, i, j, d, {}, {}, {}, {}});
      return false;
    }
    const ReplayHit& h = answer(i, j, d);
    dist = h.travel;
    at = h.at;
    return h.hit;
  };
  ndbg::MotionReplay motion;
  motion.collisions = [&](const std::vector<int>& mv, const std::vector<int>& st, const std::vector<Pose>& path) {
    std::vector<std::pair<int, int>> out;
    if (!answering) {
      asked.push_back(Question{true, -1, -1, Vec3::Zero(), mv, st, path, {}});
      return out;
    }
    const ReplayHit& h = answer(mv, st, path);
    if (h.hit) out.push_back({h.moving, h.staying});
    return out;
  };
  for (const auto& m : meshes) motion.boxes.push_back(bounds(m));
  motion.tolerance = tolerance;
  OverlapCache overlaps(meshes, tolerance);   // duplicates: coincident solids that no sweep sees cross
  std::map<std::pair<int, int>, std::pair<bool, Vec3>> overlap_answers;   // asked once, the same answer twice
  motion.overlap = [&](int i, int j, Vec3& at) {
    if (skip.count(key(i, j))) return false;
    auto it = overlap_answers.find({i, j});
    if (it == overlap_answers.end()) {
      Vec3 p = Vec3::Zero();
      bool hit = overlaps.overlap(i, j, p);
      it = overlap_answers.emplace(std::make_pair(i, j), std::make_pair(hit, p)).first;
    }
    at = it->second.second;
    return it->second.first;
  };
  ndbg::verify_plan(plan, names, sweep, motion);
  parallel_for(asked.size(), threads, [&](std::size_t k) {
    Question& q = asked[k];
    q.answer = q.is_path ? replayer.path(q.moving, q.staying, q.path) : replayer.removal(q.i, q.j, q.d);
  });
  answering = true;
  ndbg::VerifyReport r = ndbg::verify_plan(plan, names, sweep, motion);
  if (next != asked.size()) throw std::logic_error("replay_plan: verify_plan asked fewer questions in its second pass (a bug)");
  return r;
}

int replay_threads() {
  if (const char* e = std::getenv("ASMPLAN_REPLAY_THREADS")) {   // benchmarks: 1 replays as before issue 21's item 2
    int n = std::atoi(e);
    if (n >= 1 && n <= 64) return n;
  }
  return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
}

namespace {

// Renumbers the steps that stay (1..n in order) and the tree's step numbers with them.
void renumber(Plan& plan, const std::set<int>& removed) {
  std::map<int, int> new_index;
  std::vector<Step> kept;
  for (const auto& s : plan.steps) {
    if (removed.count(s.index)) continue;
    kept.push_back(s);
    kept.back().index = static_cast<int>(kept.size());
    new_index[s.index] = kept.back().index;
  }
  plan.steps = std::move(kept);
  std::vector<TreeNode*> stack = {&plan.tree};
  while (!stack.empty()) {
    TreeNode* n = stack.back();
    stack.pop_back();
    if (n->step > 0) n->step = new_index.count(n->step) ? new_index[n->step] : 0;
    for (auto& c : n->children) stack.push_back(&c);
  }
}

}  // namespace

int unplan_steps(Plan& plan, const std::map<int, std::string>& colliding) {
  if (colliding.empty()) return 0;
  std::set<int> removed;
  std::vector<TreeNode*> stack = {&plan.tree};   // preorder: a node before the nodes below it
  while (!stack.empty()) {
    TreeNode* n = stack.back();
    stack.pop_back();
    auto it = colliding.find(n->step);
    if (n->step > 0 && it != colliding.end()) {
      visit_preorder(*n, [&](const TreeNode& t, int) {
        if (t.step > 0) removed.insert(t.step);
      });
      Locked l;
      l.parts = tree_parts(*n);
      l.reason = "the replay of the plan (docs/blocking-rule.md) rejected the step that joins these parts: " + it->second;
      plan.locked.push_back(l);
      n->parts = l.parts;
      n->children.clear();
      n->step = 0;
      continue;
    }
    for (auto& c : n->children) stack.push_back(&c);
  }
  renumber(plan, removed);
  if (!removed.empty() && plan.status == "complete") plan.status = "partial";
  if (!removed.empty())
    plan.limits.push_back({"replay", std::to_string(removed.size()) + " step(s) that the replay rejected were unplanned; "
                                         "their parts are in `locked`"});
  return static_cast<int>(removed.size());
}

}  // namespace asmplan
