// Motions beyond one translation for a node that no translation splits (issue 12; paper, 4.3 and 6.2 for
// the infinitesimal rigid-motion test, 5 for multistep motions): moving sets freed infinitesimally by a twist
// (twist.h) get, in this order of preference, a rotation then a translation, a two-leg translation, and a
// general path (MotionCheck::find_path); each is checked exactly with MotionCheck::collisions. docs/motions.md.
#include "ndbg/planner_internal.h"
#include "ndbg/twist.h"
#include "core/io.h"
#include "core/pose.h"

#include <Eigen/Eigenvalues>

#include <chrono>
#include <cstdio>
#include <ctime>

namespace asmplan::ndbg::detail {

namespace {

// One moving set of the node: its units, its parts and the parts that stay, its twist problem.
struct MotionSet {
  std::vector<int> units;
  PartSet moving, staying;
  TwistProblem tp;
  TwistResult rot;               // a rotation or screw that frees it, if any
  std::vector<Vec3> free_dirs;   // translations free infinitesimally but rejected by the extended check
  std::vector<Vec3> pivots;      // midpoints of the first hits along opposite free directions (a pin's axis)
  std::vector<Vec3> normals;     // the hard contact normals between moving and staying parts (distinct lines)
  std::vector<Vec3> patches;     // the centres of those contacts' points
  Aabb box, stay_box;            // boxes of the moving and the staying parts
  bool principal = false;        // centroid and axes known (MotionCheck::principal)
  Vec3 centroid = Vec3::Zero();  // the moving parts' centroid
  Mat3 axes = Mat3::Identity();  // their principal axes of inertia (columns)
};

Aabb box_of(const Problem& p, const PartSet& s) {
  Aabb b;
  for (int k : s)
    if (k < static_cast<int>(p.boxes.size())) b.extend(p.boxes[k]);
  return b;
}

// How far along the unit u the moving set (at pose `at`) travels until its bounding sphere is clear of the
// staying parts' box (core/pose.h), plus a margin; 1000 mm when the boxes are unknown.
double escape(const MotionSet& ms, const Pose& at, const Vec3& u) {
  return asmplan::escape(ms.box, at, ms.stay_box, u, 0.05, 1e-3, 1000.0);
}

Pose rotation_pose(const Vec3& axis, const Vec3& point, double angle) {
  Pose p;
  p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
  p.translation = point - p.rotation * point;
  return p;
}

Pose translated(const Vec3& t) { return shifted(Pose{}, t); }

void add_unique(std::vector<Vec3>& v, const Vec3& d) {
  if (!(d.norm() > 1e-9)) return;
  Vec3 e = d.normalized();
  for (const auto& x : v)
    if (x.dot(e) > 1 - 1e-9) return;
  v.push_back(e);
}

}  // namespace

// Where the set first hits a staying part along d (ExtendedCheck::detail): the part and the point.
static bool first_contact(Planner& P, Local& L, const MotionSet& ms, const Vec3& d, int& part, Vec3& at) {
  double best = std::numeric_limits<double>::infinity();
  if (!P.X_.detail) return false;
  for (auto [i, j] : P.extended(L, d, ms.units, true)) {
    double dist = 0;
    Vec3 q = Vec3::Zero();
    if (P.X_.detail(i, j, d, dist, q) && dist < best) {
      best = dist;
      part = j;
      at = q;
    }
  }
  return std::isfinite(best);
}

// Pivots for rotations: a set held captive around a post (a latch around its hinge pin) hits the post on
// opposite sides along opposite free directions; the midpoint of the two hits lies on the post's axis.
static std::vector<Vec3> pivots(Planner& P, Local& L, const MotionSet& ms) {
  std::vector<std::pair<int, Vec3>> hit(ms.free_dirs.size(), {-1, Vec3::Zero()});
  for (std::size_t k = 0; k < ms.free_dirs.size(); ++k)
    if (!first_contact(P, L, ms, ms.free_dirs[k], hit[k].first, hit[k].second)) hit[k].first = -1;
  // Each opposite pair fixes the pivot's component along its direction (the midpoint of the two hits);
  // together, by least squares with a small pull to the contacts' centroid for the components they leave
  // free, they give the post's axis even when each hit is some point of a contact facet.
  std::vector<Vec3> mids;
  Eigen::Matrix3d A = 1e-6 * Eigen::Matrix3d::Identity();
  Vec3 rhs = 1e-6 * ms.tp.centre;
  for (std::size_t a = 0; a < hit.size(); ++a)
    for (std::size_t b = a + 1; b < hit.size(); ++b)
      if (hit[a].first >= 0 && hit[a].first == hit[b].first && ms.free_dirs[a].dot(ms.free_dirs[b]) < -0.9) {
        Vec3 mid = 0.5 * (hit[a].second + hit[b].second), d = ms.free_dirs[a];
        mids.push_back(mid);
        A += d * d.transpose();
        rhs += d * d.dot(mid);
      }
  if (mids.size() < 2) return mids;
  std::vector<Vec3> out = {A.ldlt().solve(rhs)};
  out.insert(out.end(), mids.begin(), mids.end());
  return out;
}

// The hard contacts' normals (each line once) and point centres between the moving and the staying parts:
// a turn that slides on a face turns about its normal, through some point of the patch.
static void contact_axes(const Problem& p, const std::vector<char>& mv, const std::vector<char>& st, MotionSet& ms) {
  auto flag = [](const std::vector<char>& f, int k) { return k >= 0 && k < static_cast<int>(f.size()) && f[k]; };
  for (const auto& con : p.constraints) {
    bool across = (flag(mv, con.a) && flag(st, con.b)) || (flag(mv, con.b) && flag(st, con.a));
    if (!across || con.weak) continue;
    bool have = false;
    for (const Vec3& n : ms.normals) have = have || std::fabs(n.dot(con.n)) > 1 - 1e-9;
    if (!have && ms.normals.size() < 8) ms.normals.push_back(con.n.normalized());
    if (con.points.empty() || ms.patches.size() >= 8) continue;
    Vec3 c = Vec3::Zero();
    for (const Vec3& q : con.points) c += q;
    ms.patches.push_back(c / static_cast<double>(con.points.size()));
  }
}

// The moving sets worth a motion query, best first: the sets the translation search rejected (in the
// order it checked them), then each single unit; sets keeping the heaviest part in the base first. A set
// must keep the rule arcs and the connectivity rule, and be free for some infinitesimal twist.
static std::vector<MotionSet> motion_sets(Planner& P, Search& s) {
  Local& L = *s.L;
  std::vector<std::vector<int>> order;
  std::set<std::vector<int>> seen;
  for (const auto& c : s.rejected)
    if (seen.insert(c.moving).second) order.push_back(c.moving);
  for (int u = 0; u < s.m; ++u)
    if (seen.insert({u}).second) order.push_back({u});
  auto heavy = [&](const std::vector<int>& M) {
    for (int u : M)
      for (int k : L.units[u])
        if (k == L.heaviest) return 1;
    return 0;
  };
  std::stable_sort(order.begin(), order.end(), [&](const auto& a, const auto& b) { return heavy(a) < heavy(b); });
  std::vector<MotionSet> out;
  const std::size_t kMaxSets = 12;
  std::set<std::vector<int>> taken;
  for (const auto& M : order) {
    if (out.size() >= kMaxSets) break;
    // Moving M relative to the rest is the same motion as moving the rest the other way: once per split.
    if (taken.count(P.complement(L, M))) continue;
    if (M.empty() || static_cast<int>(M.size()) >= s.m || !P.linear_ok(L, M) || !P.closed(L.rule, M)) continue;
    if (P.H_.connected && (P.components(L, M).size() != 1 || P.components(L, P.complement(L, M)).size() != 1) &&
        L.ncomp == 1)
      continue;
    MotionSet ms;
    ms.units = M;
    std::vector<char> mv(P.n_, 0), st(P.n_, 0);
    for (int u : M)
      for (int k : L.units[u]) mv[k] = 1;
    for (int k : L.P)
      if (!mv[k]) st[k] = 1;
    for (int f : L.F) {
      int side = P.side_of(L, f, mv);
      if (side == 1) mv[f] = 1;
      else if (side == 0) st[f] = 1;
    }
    for (int k : L.S) {
      if (mv[k]) ms.moving.push_back(k);
      else if (st[k]) ms.staying.push_back(k);
    }
    ms.tp = twist_problem(P.P_, mv, st, P.S_.twist_slack_deg);
    contact_axes(P.P_, mv, st, ms);
    if (!find_twist(ms.tp, TwistKind::any).free) continue;   // infinitesimally locked: no motion frees it
    ms.rot = find_twist(ms.tp, TwistKind::rotation);
    for (const auto& c : s.rejected)
      if (c.moving == M && ms.free_dirs.size() < 6) add_unique(ms.free_dirs, c.d);
    ms.pivots = pivots(P, L, ms);
    ms.box = box_of(P.P_, ms.moving);
    ms.stay_box = box_of(P.P_, ms.staying);
    if (P.X_.motion.principal) ms.principal = P.X_.motion.principal(ms.moving, ms.centroid, ms.axes);
    taken.insert(M);
    out.push_back(std::move(ms));
  }
  return out;
}

namespace {

// This thread's CPU seconds: the motion budget does not shrink when other work shares the cores.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The exact checks of one node's motion search, within max_motion_checks, motion_budget_s (CPU) and the
// deadline.
struct Checker {
  Planner& P;
  int used = 0;
  bool cut = false;
  double cpu0 = thread_cpu_s();
  double cpu() const { return thread_cpu_s() - cpu0; }
  bool operator()(const MotionSet& ms, const std::vector<Pose>& path) {
    if (used >= P.S_.max_motion_checks || cpu() > P.S_.motion_budget_s) {
      cut = true;
      return false;
    }
    if (P.expired()) return false;
    ++used;
    return P.X_.motion.collisions(ms.moving, ms.staying, path).empty();
  }
};

// Directions to leave along after a first motion: the rejected translations, up, `extra`, the axes, then the
// contact normals both ways (a channel's walls: the way on along a turned product's channel); only allowed
// ones (rules.allowed_directions) when the leg is the step's recorded direction (`recorded`).
std::vector<Vec3> exit_directions(const Planner& P, const MotionSet& ms, const std::vector<Vec3>& extra,
                                  bool recorded = true) {
  std::vector<Vec3> out = ms.free_dirs;
  add_unique(out, P.P_.up);
  for (const Vec3& e : extra) add_unique(out, e);
  for (const Vec3& a : P.P_.axes) {
    add_unique(out, a);
    add_unique(out, -a);
  }
  for (const Vec3& n : ms.normals) {
    add_unique(out, n);
    add_unique(out, -n);
  }
  if (recorded) out.erase(std::remove_if(out.begin(), out.end(), [&](const Vec3& u) { return !P.allowed(u); }), out.end());
  return out;
}

// Candidate rotation axes (direction, point), distinct lines only: through the moving parts' centroid (or
// their box's centre when it is unknown), the twist LP's axis, the pivots, each contact patch's centre and
// the contacts' centroid. Directions through the centroid, the pivots and the contacts' centroid: the
// contact normals (a turn that slides on a face turns about its normal), the LP's axis, the moving parts'
// principal axes of inertia, the principal axes of the contact points, the product's and the coordinate
// axes; through a patch's centre, the contact normals and the principal axes of inertia.
std::vector<std::pair<Vec3, Vec3>> rotation_axes(const Planner& P, const MotionSet& ms) {
  std::vector<std::pair<Vec3, Vec3>> out;
  auto add = [&](const Vec3& a, const Vec3& c) {
    if (!(a.norm() > 1e-9)) return;
    Vec3 e = a.normalized();
    for (const auto& [b, q] : out)
      if (std::fabs(b.dot(e)) > 1 - 1e-9 && ((c - q) - (c - q).dot(b) * b).norm() < 1e-6 * ms.tp.radius) return;
    out.push_back({e, c});
  };
  std::vector<Vec3> inertia, dirs = ms.normals;
  if (ms.principal)
    for (int i = 3; i-- > 0;) inertia.push_back(ms.axes.col(i));   // the long axis of a bar last
  if (ms.rot.free) dirs.push_back(ms.rot.screw.axis);
  dirs.insert(dirs.end(), inertia.begin(), inertia.end());
  if (ms.tp.contacts.size() >= 3) {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& k : ms.tp.contacts) cov += (k.p - ms.tp.centre) * (k.p - ms.tp.centre).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    for (int i = 0; i < 3; ++i) dirs.push_back(es.eigenvectors().col(i));
  }
  dirs.insert(dirs.end(), P.P_.axes.begin(), P.P_.axes.end());
  for (int i = 0; i < 3; ++i) dirs.push_back(Vec3::Unit(i));
  Vec3 centre = ms.principal ? ms.centroid : ms.box.empty() ? ms.tp.centre : ms.box.center();
  for (const Vec3& a : dirs) add(a, centre);
  if (ms.rot.free) add(ms.rot.screw.axis, ms.rot.screw.point);
  for (const Vec3& q : ms.pivots)
    for (const Vec3& a : dirs) add(a, q);
  for (const Vec3& q : ms.patches) {
    for (const Vec3& a : ms.normals) add(a, q);
    for (const Vec3& a : inertia) add(a, q);
  }
  for (const Vec3& a : dirs) add(a, ms.tp.centre);
  return out;
}

// A turn about (a, c), grown from the identity through increasing angles: each extension is one exact check
// of its new poses (at most `step` apart), so the turn to any angle reached is exactly the poses checked,
// and a blocked extension bounds the free range (`stop`).
struct Turn {
  Checker& check;
  const MotionSet& ms;
  Vec3 a, c;
  double step;
  std::vector<double> marks;        // angles the poses pass through (ascending): legs may start there
  std::vector<double> at = {0.0};   // angles of the checked poses, ascending
  double stop = 2 * M_PI;           // a turn to this angle is blocked
  bool reached(double t) const { return std::binary_search(at.begin(), at.end(), t); }
  bool reach(double t) {
    if (t <= at.back()) return reached(t);
    if (t >= stop) return false;
    std::vector<double> more, ends;
    for (double m : marks)
      if (m > at.back() && m < t) ends.push_back(m);
    ends.push_back(t);
    double from = at.back();
    for (double e : ends) {
      int n = std::max(1, static_cast<int>(std::ceil((e - from) / step - 1e-9)));
      for (int k = 1; k <= n; ++k) more.push_back(k == n ? e : from + (e - from) * k / n);
      from = e;
    }
    std::vector<Pose> poses = {rotation_pose(a, c, at.back())};
    for (double m : more) poses.push_back(rotation_pose(a, c, m));
    bool ok = check(ms, poses);
    if (ok) at.insert(at.end(), more.begin(), more.end());
    else stop = t;
    if (check.P.S_.verbose >= 3)
      std::fprintf(stderr, "asmplan-plan: turn about %s through %s to %.4g degrees: %s\n", direction_name(a).c_str(),
                   point_name(c).c_str(), t * 180 / M_PI, ok ? "free" : "blocked");
    return ok;
  }
  // After a blocked extension: bisects the blocked stretch (5 halvings: the stop within 1/32 of it) and
  // returns the farthest free angle.
  double settle() {
    double lo = at.back();
    for (int k = 0; k < 5 && !check.cut && stop < 2 * M_PI; ++k) {
      double mid = 0.5 * (lo + stop);
      if (reach(mid)) lo = mid;
    }
    return at.back();
  }
  // The insertion path after a leg `out` from the pose turned by t (reached): out, the turn's poses back to
  // the identity.
  std::vector<Pose> insertion(const Pose& out, double t) const {
    std::vector<Pose> path = {out};
    for (std::size_t k = at.size(); k-- > 1;)
      if (at[k] <= t) path.push_back(rotation_pose(a, c, at[k]));
    path.push_back(Pose{});
    return path;
  }
};

// The last leg of a two-move path: from the pose `at` straight out along u past the staying parts. Found:
// c holds the path (motion, poses in insertion order, removal direction d); cut: the checker gave up.
enum class Leg { found, blocked, cut };
Leg leave_along(Checker& check, const MotionSet& ms, const Pose& at, const Vec3& u, const char* motion, const Vec3& d,
                Candidate& c) {
  Pose out = shifted(at, escape(ms, at, u) * u);
  if (!check(ms, {out, at})) {
    if (check.P.S_.verbose >= 3)
      std::fprintf(stderr, "asmplan-plan:   then along %s for %.4g mm: blocked\n", direction_name(u).c_str(),
                   (out.translation - at.translation).norm());
    return check.cut ? Leg::cut : Leg::blocked;
  }
  c.motion = motion;
  c.path = {out, at, Pose{}};
  c.d = d;
  return Leg::found;
}

// The angles where a moving face lines up with a staying one, turning about a (MotionCheck::turn_angles: the
// turned part fits a slot or a wall), ascending in (0, pi], a quarter degree apart.
std::vector<double> aligned_angles(const Planner& P, const MotionSet& ms, const Vec3& a) {
  std::vector<double> out, distinct;
  if (P.X_.motion.turn_angles) out = P.X_.motion.turn_angles(ms.moving, ms.staying, a);
  std::sort(out.begin(), out.end());
  for (double t : out)
    if (t > 0 && t <= M_PI + 1e-12 && (distinct.empty() || t - distinct.back() > M_PI / 720)) distinct.push_back(t);
  return distinct;
}

// The largest angle between two poses of a turn: 5 degrees, less where the turn's pivot (the image of the
// origin of U) would stray from its arc by more than a thousandth of the moving box's diagonal.
double turn_step(const MotionSet& ms, const Vec3& a, const Vec3& c) {
  double r = (c - c.dot(a) * a).norm(), dev = 1e-3 * std::max(1e-6, ms.box.empty() ? ms.tp.radius : ms.box.diagonal());
  double step = M_PI / 36;
  if (r > dev) step = std::min(step, 2 * std::acos(std::max(0.0, 1 - dev / r)));
  return std::max(step, M_PI / 720);
}

// Straight legs out of the pose turned by `t`: exit_directions, then the rejected translations turned along.
std::vector<Vec3> turned_exits(const Planner& P, const MotionSet& ms, const Turn& turn, double t) {
  std::vector<Vec3> out = exit_directions(P, ms, {turn.a, -turn.a});
  Eigen::AngleAxisd R(t, turn.a);
  for (const Vec3& d : ms.free_dirs)
    if (P.allowed(R * d)) add_unique(out, R * d);
  return out;
}

// One sense of one axis for rotate_then_leave: the turn grows through the angles `order` (ascending) up to
// its first blocked one, whose stretch is then bisected to the last free angle; a straight leg is tried at
// each angle reached that has not been tried (`tried`).
Leg turn_through(const Planner& P, Turn& turn, const std::vector<double>& order, std::vector<double>& tried,
                 Candidate& c) {
  auto leave = [&](double t) {
    if (std::find(tried.begin(), tried.end(), t) != tried.end()) return Leg::blocked;
    tried.push_back(t);
    Pose turned = rotation_pose(turn.a, turn.c, t);
    for (const Vec3& u : turned_exits(P, turn.ms, turn, t)) {
      Leg leg = leave_along(turn.check, turn.ms, turned, u, "rotation", u, c);
      if (leg == Leg::found) c.path = turn.insertion(c.path.front(), t);
      if (leg != Leg::blocked) return leg;
    }
    return Leg::blocked;
  };
  for (double t : order) {
    if (turn.reach(t)) {
      Leg leg = leave(t);
      if (leg != Leg::blocked) return leg;
      continue;
    }
    if (turn.check.cut) return Leg::cut;
    if (t <= turn.at.back()) continue;   // a pose the turn passed between its marks: never checked alone
    double far = turn.settle();
    if (turn.check.cut) return Leg::cut;
    return far > M_PI / 180 ? leave(far) : Leg::blocked;
  }
  return Leg::blocked;
}

// (a) A turn about a candidate axis, then a straight leg out (insertion: in along -u, then the turn back).
// Per axis and sense, first the angles where the moving faces line up with the staying ones, then every 15
// degrees (the turn's poses pass through all of them): the angles run from the first free turn up to the
// one at which a translation frees the set, or to the turn's stop, bisected.
bool rotate_then_leave(const Planner& P, Checker& check, const MotionSet& ms, Candidate& c) {
  for (const auto& [axis, point] : rotation_axes(P, ms)) {
    for (double sign : {1.0, -1.0}) {
      Vec3 a = sign * axis;
      if (!twist_admits(ms.tp, rotation_twist(a, point))) {
        if (P.S_.verbose >= 3)
          std::fprintf(stderr, "asmplan-plan: turn about %s through %s: not admitted by the contacts\n",
                       direction_name(a).c_str(), point_name(point).c_str());
        continue;
      }
      Turn turn{check, ms, a, point, turn_step(ms, a, point)};
      std::vector<double> aligned = aligned_angles(P, ms, a), ladder, tried;
      for (int k = 1; k <= 12; ++k) ladder.push_back(k * M_PI / 12);
      turn.marks = aligned;
      turn.marks.insert(turn.marks.end(), ladder.begin(), ladder.end());
      std::sort(turn.marks.begin(), turn.marks.end());
      for (const auto* order : {&aligned, &ladder}) {
        Leg leg = turn_through(P, turn, *order, tried, c);
        if (leg == Leg::found) return true;
        if (leg == Leg::cut || check.cut) return false;
      }
    }
  }
  return false;
}

// The first distance along d at which a moving part of the set meets a staying one (ExtendedCheck::detail),
// or the set's extent along d when that is not known.
double first_hit(Planner& P, Local& L, const MotionSet& ms, const Vec3& d) {
  double best = std::numeric_limits<double>::infinity();
  if (P.X_.detail)
    for (auto [i, j] : P.extended(L, d, ms.units, true)) {
      double dist = 0;
      Vec3 at;
      if (P.X_.detail(i, j, d, dist, at) && dist > 0) best = std::min(best, dist);
    }
  if (std::isfinite(best)) return best;
  return ms.box.empty() ? 0.0 : std::fabs(ms.box.size().dot(d));
}

// (b) A first leg along a translation that is free infinitesimally, to a few distances up to where it
// meets the staying parts, then a second leg out (insertion: in along -u, then along -d1).
bool two_legs(Planner& P, Checker& check, Local& L, const MotionSet& ms, Candidate& c) {
  for (const Vec3& d1 : ms.free_dirs) {
    if (!P.allowed(d1)) continue;   // the arrival leg is the step's insertion direction
    double hit = first_hit(P, L, ms, d1);
    for (double f : {1.0, 0.75, 0.5, 0.25}) {
      double D1 = f * hit;
      if (!(D1 > 1e-9)) continue;
      Pose mid = translated(D1 * d1);
      if (!check(ms, {mid, Pose{}})) {
        if (check.cut) return false;
        continue;
      }
      for (const Vec3& u : exit_directions(P, ms, {}, false)) {
        if (std::fabs(u.dot(d1)) > 1 - 1e-9) continue;
        Leg leg = leave_along(check, ms, mid, u, "path", d1, c);
        if (leg != Leg::blocked) return leg == Leg::found;
      }
    }
  }
  return false;
}

// The removal direction of the last translating leg of an insertion path (its arrival into the placement).
Vec3 arrival_removal(const std::vector<Pose>& path, const Vec3& fallback) {
  for (std::size_t k = path.size(); k-- > 1;) {
    Vec3 e = path[k].translation - path[k - 1].translation;
    if (e.norm() > 1e-9) return -e.normalized();
  }
  return fallback;
}

bool is_identity(const Pose& p) {
  return p.translation.norm() < 1e-9 && std::fabs(std::fabs(p.rotation.w()) - 1) < 1e-12;
}

}  // namespace

// Proofs first (issue 24): a set that no motion frees (MotionCheck::find_path with a budget of 0 s answers
// "no path: ... is sealed in ...") costs no candidates and is dropped; the first proof goes into the node's
// reason. When it was the node's only split (two units), the node is proven locked whatever budgets the
// translations spent (Search::proven). True then.
static bool prove_sealed(Planner& P, Search& s, std::vector<MotionSet>& sets) {
  if (!P.X_.motion.find_path || sets.empty()) return false;
  std::size_t before = sets.size();
  for (auto it = sets.begin(); it != sets.end();) {
    std::vector<Pose> path;
    std::string why;
    P.X_.motion.find_path(it->moving, it->staying, 0.0, path, why);
    if (why.find(" is sealed in ") == std::string::npos) {
      ++it;
      continue;
    }
    if (s.motion_proof.empty()) s.motion_proof = why.substr(why.find(':') + 2);
    it = sets.erase(it);
  }
  s.proven = s.m == 2 && before > 0 && sets.empty();
  return s.proven;
}

bool Planner::motion_search(Search& s, Candidate& best) {
  Local& L = *s.L;
  std::vector<MotionSet> sets = motion_sets(*this, s);
  Checker check{*this};
  std::string at = " at a node of " + std::to_string(L.S.size()) + " parts {" + join_names(names(L.S), 6) + "}";
  auto found = [&](const MotionSet& ms, Candidate& c, int kind, int index, double secs) {
    c.moving = ms.units;
    c.score = {kind, index};
    c.derived = true;
    best = c;
    if (S_.verbose >= 1)
      std::fprintf(stderr, "asmplan-plan: {%s} leaves by a %s (%zu poses, %.4g mm) after %d motion checks, %.3f s\n",
                   join_names(names(ms.moving)).c_str(), c.motion == "rotation" ? "rotation then translation"
                   : kind == 2 ? "two-leg translation" : "general path",
                   c.path.size(), path_length(c.path), check.used, secs);
    return true;
  };
  auto t0 = Clock::now();
  auto since = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  if (prove_sealed(*this, s, sets)) return false;
  bool cut = false;
  for (std::size_t k = 0; k < sets.size() && !check.cut; ++k) {
    Candidate c;
    if (rotate_then_leave(*this, check, sets[k], c)) return found(sets[k], c, 1, static_cast<int>(k), since());
  }
  for (std::size_t k = 0; k < sets.size() && !check.cut; ++k) {
    Candidate c;
    if (two_legs(*this, check, L, sets[k], c)) return found(sets[k], c, 2, static_cast<int>(k), since());
  }
  if (check.cut)
    note_limit("motion checks", "made " + std::to_string(check.used) + " exact motion checks in " + fmt("%.3g", check.cpu()) +
                                    " s CPU (budget " + std::to_string(S_.max_motion_checks) + " checks or " +
                                    fmt("%g", S_.motion_budget_s) + " s)" + at);
  cut = check.cut;
  int queries = 0;
  for (std::size_t k = 0; k < sets.size() && X_.motion.find_path && !expired(); ++k) {
    if (queries >= S_.max_path_queries) {
      note_limit("path queries", "made " + std::to_string(queries) + " path queries" + at);
      cut = true;
      break;
    }
    ++queries;
    double left = S_.deadline == Clock::time_point::max()
                      ? S_.path_budget_s
                      : std::chrono::duration<double>(S_.deadline - Clock::now()).count();
    double budget = std::max(0.0, std::min(S_.path_budget_s, left));
    std::vector<Pose> path;
    std::string why;
    auto q0 = Clock::now();
    bool ok = X_.motion.find_path(sets[k].moving, sets[k].staying, budget, path, why);
    double secs = std::chrono::duration<double>(Clock::now() - q0).count();
    if (S_.verbose >= 2)
      std::fprintf(stderr, "asmplan-plan: path query for {%s}: %s in %.3f s\n", join_names(names(sets[k].moving)).c_str(),
                   ok ? "found" : why.c_str(), secs);
    if (!ok) {
      if (why.find("budget") != std::string::npos) {
        note_limit("path queries", "the query for {" + join_names(names(sets[k].moving), 6) + "} spent its budget of " +
                                       fmt("%g", budget) + " s (" + why + ")" + at);
        cut = true;
      } else if (s.motion_proof.empty() && why.find(" is sealed in ") != std::string::npos) {
        s.motion_proof = why.substr(why.find(':') + 2);
      }
      continue;
    }
    // Every kept operation passes the exact check of its motion, the planner's path too.
    if (path.size() < 2 || !is_identity(path.back()) || !X_.motion.collisions(sets[k].moving, sets[k].staying, path).empty())
      continue;
    Candidate c;
    c.motion = "path";
    c.path = path;
    c.d = arrival_removal(path, P_.up);
    if (!allowed(c.d)) {   // rules.allowed_directions: the path arrives along a direction it forbids
      if (S_.verbose >= 2)
        std::fprintf(stderr, "asmplan-plan: path for {%s} refused: it arrives along %s, not allowed by the rules\n",
                     join_names(names(sets[k].moving)).c_str(), direction_name(-c.d).c_str());
      continue;
    }
    return found(sets[k], c, 3, static_cast<int>(k), since());
  }
  if (cut || timed_out_) s.motions_cut = true;
  return false;
}

}  // namespace asmplan::ndbg::detail
