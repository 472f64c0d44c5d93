// Question 1 of the DFA index (issue 25): does a part keep a bounded free motion in the assembled product?
// Infinitesimal motions from its face contacts (paper 4.3, 6.2: twist LPs), extended ones by sweeping it
// alone along the free translations (paper 3: geom/sweep.h) and replaying free rotations (geom/replay.h).
#include "pipeline/dfa_questions.h"
#include "core/format.h"
#include "geom/replay.h"
#include "geom/sweep.h"
#include "ndbg/twist.h"
#include "pipeline/metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

namespace asmplan {

DfaGeometry::DfaGeometry(const Assembly& a_, const ContactSet& c_, const std::vector<Mesh>& m_)
    : a(a_), c(c_), meshes(m_) {}
DfaGeometry::~DfaGeometry() = default;

SweepIndex& DfaGeometry::sweeps() {
  if (!sweeps_) sweeps_ = std::make_unique<SweepIndex>(meshes, a.tolerance > 0 ? a.tolerance : 1e-3);
  return *sweeps_;
}

Replayer& DfaGeometry::replay() {
  if (!replay_) {
    replay_ = std::make_unique<Replayer>(meshes, a.tolerance > 0 ? a.tolerance : 1e-3);
    for (const auto& i : c.interferences) replay_->allow(i.a, i.b);   // recorded insertions stay where they are
  }
  return *replay_;
}

double dfa_clearance(const Assembly& a, const std::vector<Mesh>& meshes, int id, const DfaOptions& o) {
  double extent = 0;
  if (id >= 0 && id < static_cast<int>(meshes.size()) && !meshes[id].vertices.empty())
    extent = bounds(meshes[id]).size().maxCoeff();
  return std::max({o.clearance_mm, o.clearance_tols * a.tolerance, o.clearance_fraction * extent});
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSlackDeg = 6.0;   // the planner's twist slack (ndbg Settings::twist_slack_deg)

// The face contacts of part `id`: the points with the direction it may leave along, and the distinct
// directions (clustered within 2 degrees) weighted by their patches' area, largest first.
struct PartContacts {
  std::vector<ndbg::TwistContact> points;
  std::vector<std::pair<Vec3, double>> normals;
  struct Face {
    Vec3 centre, n;
    double area;
  };
  std::vector<Face> faces;   // per patch: the centroid of its points, its normal, its area
};

PartContacts part_contacts(const ContactSet& c, int id) {
  PartContacts pc;
  for (const auto& pr : c.pairs) {
    if (pr.a != id && pr.b != id) continue;
    double sign = pr.a == id ? 1 : -1;
    for (const auto& q : pr.patches) {
      if (q.type != "face") continue;   // edge and point contacts of chamfers point anywhere: the sweeps judge
      Vec3 n = sign * q.normal;
      Vec3 centre = Vec3::Zero();
      for (const auto& p : q.points) pc.points.push_back({p, n}), centre += p;
      if (!q.points.empty()) pc.faces.push_back({centre / static_cast<double>(q.points.size()), n, std::max(q.area, 1e-9)});
      auto it = std::find_if(pc.normals.begin(), pc.normals.end(),
                             [&](const auto& e) { return e.first.dot(n) > std::cos(2 * kPi / 180); });
      if (it == pc.normals.end()) pc.normals.push_back({n, std::max(q.area, 1e-9)});
      else it->second += std::max(q.area, 1e-9);
    }
  }
  std::stable_sort(pc.normals.begin(), pc.normals.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  return pc;
}

bool admissible(const PartContacts& pc, const Vec3& d) {
  for (const auto& [n, w] : pc.normals)
    if (n.dot(d) < -std::sin(kSlackDeg * kPi / 180)) return false;
  return true;
}

// Candidate translations (paper 4.3: the arrangement vertices reach every maximal cell): the LP's free
// translation, the axes of U, the contact directions and the crossings of the 12 largest, each admissible
// by the contacts, duplicates (within 1 degree) dropped, at most `cap`.
std::vector<Vec3> candidates(const PartContacts& pc, const ndbg::TwistResult& tr, int cap) {
  std::vector<Vec3> raw;
  if (tr.free && tr.screw.kind == "translation") raw.push_back(tr.screw.axis);
  for (int k = 0; k < 3; ++k) raw.push_back(Vec3::Unit(k)), raw.push_back(-Vec3::Unit(k));
  for (const auto& [n, w] : pc.normals) raw.push_back(n);
  std::size_t m = std::min<std::size_t>(pc.normals.size(), 12);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j) {
      Vec3 x = pc.normals[i].first.cross(pc.normals[j].first);
      if (x.norm() < 1e-3) continue;
      raw.push_back(x.normalized()), raw.push_back(-x.normalized());
    }
  std::vector<Vec3> out;
  for (const auto& d : raw) {
    if (static_cast<int>(out.size()) >= cap) break;
    if (!admissible(pc, d)) continue;
    bool dup = false;
    for (const auto& o : out) dup = dup || o.dot(d) > std::cos(kPi / 180);
    if (!dup) out.push_back(d);
  }
  return out;
}

// How far part `id` travels alone along d before it is stopped (infinity: it leaves), and by which part.
double travel(DfaGeometry& g, int id, const Vec3& d, int& by) {
  by = -1;
  double best = std::numeric_limits<double>::infinity();
  for (int j : g.sweeps().hits(id, d)) {
    SweepHit h = g.sweeps().hit(id, j, d);
    if (h.hit && h.distance < best) best = h.distance, by = j;
  }
  return best;
}

std::string name_of(const Assembly& a, int id) { return id >= 0 && id < static_cast<int>(a.parts.size()) ? a.parts[id].name : "?"; }

// The rotation about (axis, point) by phi, as a pose of the moving part.
Pose turned(const Vec3& axis, const Vec3& point, double phi) {
  Pose p;
  p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(phi, axis));
  p.translation = point - p.rotation * point;
  return p;
}

// The largest angle of {first, 90, 360 degrees} (ascending, from `first`) through which part `id`
// turns about (axis, point) clear of every other part; 0 when not even `first`. `stop`: the part met next.
double free_turn(DfaGeometry& g, int id, const Vec3& axis, const Vec3& point, double first, double radius,
                 std::chrono::steady_clock::time_point deadline, std::string& stop) {
  std::vector<int> staying;
  for (int k = 0; k < static_cast<int>(g.meshes.size()); ++k)
    if (k != id) staying.push_back(k);
  double done = 0;
  for (double deg : {first, 90.0, 360.0}) {
    if (deg < first || (done > 0 && deg <= done)) continue;
    double phi = deg * kPi / 180;
    // Poses spaced by the tolerance at the rim; give up on turns that would take more than 4000 of them.
    if (radius * phi / std::max(g.a.tolerance, 1e-6) > 4000 || std::chrono::steady_clock::now() > deadline) break;
    int n = std::max(1, static_cast<int>(std::ceil(deg / 20)));
    std::vector<Pose> path;
    for (int k = n; k >= 0; --k) path.push_back(turned(axis, point, phi * k / n));
    ReplayHit h = g.replay().path({id}, staying, path);
    if (h.hit) {
      stop = name_of(g.a, h.staying);
      break;
    }
    done = deg;
  }
  return done;
}

std::string point_label(const Vec3& p) {
  return "(" + fmt("%.3g", p.x()) + ", " + fmt("%.3g", p.y()) + ", " + fmt("%.3g", p.z()) + ")";
}

}  // namespace

namespace {

// The turning axis refined from the contacts (an LP's twist only keeps within the sliding slack, so its axis
// may sit a tenth of a millimetre off a shaft's): the faces whose normals are within 20 degrees of
// perpendicular to the axis, facing the line as round seats do; the direction is the least eigenvector of
// their area-weighted normal tensor, the point the least-squares meeting point of their normal lines through
// the patch centroids, in the plane across the axis. Unchanged with fewer than three such faces.
void refine_axis(const PartContacts& pc, Vec3& axis, Vec3& point) {
  std::vector<const PartContacts::Face*> round;
  for (const auto& f : pc.faces)
    if (std::abs(f.n.dot(axis)) < std::sin(20 * kPi / 180)) round.push_back(&f);
  if (round.size() < 3) return;
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  for (const auto* f : round) t += f->area * f->n * f->n.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(t);
  Vec3 a = es.eigenvectors().col(0).normalized();
  if (a.dot(axis) < 0) a = -a;
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  Vec3 b = Vec3::Zero();
  Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - a * a.transpose();
  for (const auto* f : round) {
    Vec3 n = (across * f->n).normalized();
    Eigen::Matrix3d q = f->area * (across - n * n.transpose());   // distance to the normal line, across the axis
    m += q, b += q * f->centre;
  }
  m += 1e-9 * a * a.transpose();   // fixes the point's position along the axis
  Vec3 x = m.ldlt().solve(b);
  if (!x.allFinite() || es.eigenvalues()(1) < 1e-6 * es.eigenvalues()(2)) return;   // not one axis (flat faces)
  axis = a, point = x - x.dot(a) * a;
}

// The furthest distance of a vertex of `m` from the line (axis, point).
double reach(const Mesh& m, const Vec3& axis, const Vec3& point) {
  double r = 0;
  for (const auto& v : m.vertices) {
    Vec3 q = v - point;
    r = std::max(r, (q - q.dot(axis) * axis).norm());
  }
  return r;
}

// The translations of question 1: sets `motion` to the longest bounded one beyond the clearance (with the way
// back along -d when that is free too); `leaves` to a direction the part leaves along unhindered, if any.
void translations(DfaGeometry& g, int id, const std::vector<Vec3>& dirs, double clearance, DfaMotion& motion,
                  std::string& leaves, std::vector<std::string>& stoppers) {
  for (const auto& d : dirs) {
    int by = -1;
    double t = travel(g, id, d, by);
    if (!std::isfinite(t)) {
      if (leaves.empty()) leaves = direction_label(d);
      continue;
    }
    std::string who = name_of(g.a, by);
    if (std::find(stoppers.begin(), stoppers.end(), who) == stoppers.end()) stoppers.push_back(who);
    if (t <= clearance || t <= motion.range + motion.back) continue;
    DfaMotion m;
    m.kind = "translation", m.axis = d, m.range = t, m.stopped_by = who;
    int back_by = -1;
    double back = std::find_if(dirs.begin(), dirs.end(), [&](const Vec3& e) { return e.dot(-d) > std::cos(kPi / 180); }) !=
                          dirs.end() ? travel(g, id, -d, back_by) : 0;
    if (std::isfinite(back) && back > g.a.tolerance) m.back = back, m.stopped_back = name_of(g.a, back_by);
    motion = m;
  }
}

std::string motion_text(const DfaMotion& m, double clearance) {
  if (m.kind == "translation")
    return "slides " + fmt("%.3g", m.range) + " mm along " + direction_label(m.axis) + " (stopped by " + m.stopped_by +
           ")" + (m.back > 0 ? " and " + fmt("%.3g", m.back) + " mm back (stopped by " + m.stopped_back + ")" : "") +
           ": a bounded free motion beyond the clearance " + fmt("%.3g", clearance) + " mm";
  return (m.range >= 360 ? "turns a full turn" : "turns at least " + fmt("%.0f", m.range) + " deg") + " about " +
         direction_label(m.axis) + " through " + point_label(m.point) +
         (m.stopped_by.empty() ? "" : " (the next angle tried meets " + m.stopped_by + ")") +
         ": a free rotation its contacts allow (a press fit modelled line to line reads the same: manifest `moves`)";
}

}  // namespace

DfaAnswer moves_from_geometry(DfaGeometry& g, int id, const DfaOptions& o,
                              std::chrono::steady_clock::time_point deadline, DfaMotion& motion) {
  const Assembly& a = g.a;
  motion = {};
  if (id < 0 || id >= static_cast<int>(g.meshes.size()) || g.meshes[id].triangles.empty())
    return {false, true, "no mesh: assumed fixed to the parts before it (manifest key `moves`)"};
  for (const auto& i : g.c.interferences)
    if ((i.a == id || i.b == id) && !i.coincident)
      return {false, false, "overlaps " + (i.a == id ? i.b_name : i.a_name) + " by " + fmt("%.3g", i.depth) +
                                " mm: held there (a press fit or a modelled insertion)"};
  if (std::chrono::steady_clock::now() > deadline)
    return {false, true, "the motion checks ran out of their wall-clock safety cap (assumed: budget): assumed fixed (manifest key `moves`)"};
  double clearance = dfa_clearance(a, g.meshes, id, o);
  PartContacts pc = part_contacts(g.c, id);
  ndbg::TwistProblem tp = ndbg::twist_problem(pc.points, kSlackDeg);
  ndbg::TwistResult any = ndbg::find_twist(tp, ndbg::TwistKind::any);
  if (!pc.points.empty() && !any.free)
    return {false, false, "its face contacts block every rigid motion (twist LP over " +
                              std::to_string(pc.points.size()) + " contact points)"};
  g.sweeps().set_deadline(deadline);
  std::string leaves;
  std::vector<std::string> stoppers;
  translations(g, id, candidates(pc, any, o.max_directions), clearance, motion, leaves, stoppers);
  bool timed_out = g.sweeps().timed_out();
  if (!leaves.empty()) {   // not held: a loose part (a block resting on a plate), its turns only ways out
    std::string slid = motion.kind.empty() ? "no bounded motion found" : motion_text(motion, clearance);
    motion = {};
    return {false, true, slid + ", but nothing in the product holds it along " + leaves +
                             " (it leaves freely): a loose part, assumed fixed (manifest key `moves`)"};
  }
  if (motion.kind.empty()) {
    ndbg::TwistResult rot = ndbg::find_twist(tp, ndbg::TwistKind::rotation);
    if (rot.free && rot.screw.kind != "translation" && rot.screw.kind != "none") {
      Vec3 axis = rot.screw.axis.normalized(), point = rot.screw.point;
      refine_axis(pc, axis, point);
      double r = reach(g.meshes[id], axis, point);
      double first = r > 0 ? std::min(360.0, 1.5 * clearance / r * 180 / kPi) : 360.0;
      std::string stop;
      double turn = free_turn(g, id, axis, point, first, r, deadline, stop);
      if (turn > 0) motion = {"rotation", axis, point, turn, 0, turn >= 360 ? "" : stop, ""};
      else if (!stop.empty()) stoppers.push_back(stop + " (turning)");
    }
  }
  if (!motion.kind.empty()) return {true, false, motion_text(motion, clearance)};
  if (timed_out || std::chrono::steady_clock::now() > deadline)
    return {false, true, "the motion checks ran out of their wall-clock safety cap (assumed: budget): assumed fixed (manifest key `moves`)"};
  std::string by;
  for (const auto& s : stoppers) by += (by.empty() ? "" : ", ") + s;
  return {false, false, "every motion its contacts allow is stopped within the clearance " + fmt("%.3g", clearance) +
                            " mm" + (by.empty() ? "" : " (by " + by + ")")};
}

}  // namespace asmplan

namespace asmplan {

void moves_by_geometry(DfaResult& r, const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                       const DfaOptions& o) {
  auto t0 = std::chrono::steady_clock::now();
  auto deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(o.moves_budget));
  DfaGeometry g(a, c, meshes);
  for (std::size_t k = 1; k < r.parts.size(); ++k) {
    DfaPart& dp = r.parts[k];
    int id = a.find(dp.name);
    if (dp.fastener || id < 0 || a.parts[id].moves) continue;   // fasteners hold still; the manifest answered
    if (o.stop && o.stop()) break;   // interrupted: the caller discards the answers
    dp.moves = moves_from_geometry(g, id, o, deadline, dp.motion);
  }
  r.moves_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace asmplan
