// Independent collision replay of a plan (no asmplan contacts/sweep code): for every step, the moving
// parts, offset inward along angle-weighted vertex normals (open rims also drawn back into their surface by
// the offset: a surface cover resting on its base lifts off it), travel along the insertion direction from
// beyond the base's extent to their assembled placement, in increments no longer than the offset (longer
// only where FCL's exact distance proves the gap), and FCL mesh-mesh `collide` tests them against every
// base part at each position. Reads OUT/plan.json, OUT/assembly.json, OUT/meshes.bin.
//
//   asmplan-replay-check OUT [--offset MM | --offset-tol F] [--step MM] [-q] [--disassemble] [--allow-recorded]
//                            [--chord]
//
// --chord: every part, moving or staying, is also offset inward at each vertex by the chord error of the
// triangles around it (a tessellated curved surface's sagitta; at most 3 tolerances), so that a line-to-line
// fit whose facets cross by their chord error replays clean; flat faces keep their place. Off by default.
//
// --allow-recorded: pairs that contacts.json records as interfering (threaded or pressed fasteners, joined
// parts) are not tested against each other; every other pair still is. Without it they are tested and a
// collision of such a pair is labelled.//
// --disassemble: instead of replaying plan.json, the oracle: is there any plan of single units (parts
// joined by contacts.json's interferences) removed one at a time along the six axis directions?
//
// Prints one line per step (clean, or the first colliding pair and where), then a summary. Exit 0: every
// step clean; 1: a collision (or a part in no step of a complete plan); 2: bad input or usage.
#include "core/error.h"
#include "core/io.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

using namespace asmplan;

namespace {

using Model = fcl::BVHModel<fcl::OBBRSSd>;

struct Options {
  std::string out;
  double offset = -1;       // mm; < 0: offset_tol * tolerance
  double offset_tol = 0.5;  // fraction of the contact tolerance
  double step = -1;         // mm; < 0: the offset
  bool quiet = false;
  bool disassemble = false;  // the oracle: greedy single-unit removals along the axes
  bool allow_recorded = false;  // pairs recorded as interfering in contacts.json are not tested
  bool chord = false;           // every part also offset inward by its chord errors (at most 3 tolerances)
};

struct StepIn {
  int index = 0;
  std::vector<std::string> moving, base;
  Vec3 dir = Vec3::Zero();
  std::string motion = "translation";
};

// Open rims (edges of one triangle only, as on a surface model: a cover of five faces, a shell whose faces are
// not sewn): per welded vertex, the sum of the directions that lead from each rim edge into its triangle,
// within the triangle's plane. Moving a rim along it shrinks the surface at its boundary, as the inward offset
// shrinks a solid, so that an open rim resting on a face lifts off it by the offset; zero off the rims.
std::vector<Vec3> rim_retraction(const Mesh& m, const std::vector<int>& weld, std::size_t welded) {
  std::map<std::pair<int, int>, std::vector<std::pair<std::size_t, int>>> uses;   // welded edge -> (triangle, k)
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      int u = weld[m.triangles[t][k]], v = weld[m.triangles[t][(k + 1) % 3]];
      if (u != v) uses[{std::min(u, v), std::max(u, v)}].push_back({t, k});
    }
  std::vector<Vec3> in(welded, Vec3::Zero());
  for (const auto& [e, list] : uses) {
    if (list.size() != 1) continue;
    auto [t, k] = list.front();
    const auto& f = m.triangles[t];
    Vec3 p = m.vertices[f[k]], q = m.vertices[f[(k + 1) % 3]], w = m.vertices[f[(k + 2) % 3]];
    Vec3 along = q - p;
    if (along.norm() == 0) continue;
    along.normalize();
    Vec3 into = (w - p) - along.dot(w - p) * along;
    if (into.norm() < 1e-12) continue;
    in[e.first] += into.normalized();
    in[e.second] += into.normalized();
  }
  return in;
}

// --chord: per welded vertex, the largest chord error of the triangles around it: across an edge of two
// triangles at a dihedral angle phi in (0, 30] degrees, the sagitta (h / 2) tan(phi / 4) with h the narrower
// triangle's height over the edge, given to every vertex of both, at most `cap` (mm).
std::vector<double> vertex_chords(const Mesh& m, const std::vector<int>& weld, std::size_t welded, double cap) {
  std::map<std::pair<int, int>, std::vector<std::size_t>> uses;
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      int u = weld[m.triangles[t][k]], v = weld[m.triangles[t][(k + 1) % 3]];
      if (u != v) uses[{std::min(u, v), std::max(u, v)}].push_back(t);
    }
  auto normal = [&](std::size_t t) {
    const auto& f = m.triangles[t];
    return Vec3((m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]));
  };
  std::vector<double> out(welded, 0.0);
  for (const auto& [e, ts] : uses) {
    if (ts.size() != 2 || ts[0] == ts[1]) continue;
    Vec3 n0 = normal(ts[0]), n1 = normal(ts[1]);
    if (n0.norm() == 0 || n1.norm() == 0) continue;
    double phi = std::acos(std::clamp(n0.normalized().dot(n1.normalized()), -1.0, 1.0));
    const auto& f = m.triangles[ts[0]];
    double len = 0;
    for (int k = 0; k < 3; ++k)
      if (std::min(weld[f[k]], weld[f[(k + 1) % 3]]) == e.first && std::max(weld[f[k]], weld[f[(k + 1) % 3]]) == e.second)
        len = (m.vertices[f[(k + 1) % 3]] - m.vertices[f[k]]).norm();
    if (!(phi > 1e-6) || phi > 30.0 * M_PI / 180.0 || !(len > 0)) continue;
    double h = std::min(n0.norm(), n1.norm()) / len;   // |n| is twice the area
    double c = std::min(cap, 0.5 * h * std::tan(0.25 * phi));
    for (std::size_t t : ts)
      for (auto v : m.triangles[t]) out[weld[v]] = std::max(out[weld[v]], c);
  }
  return out;
}

// Vertices welded by position (1e-7 of the part's size), then moved by -offset along the normalised sum
// of angle-weighted face normals at each welded vertex, so that edges and corners move inward too; open
// rims also move by the offset into their surface (rim_retraction).
Mesh offset_inward(const Mesh& m, double offset, double chord_cap = 0) {
  Mesh r = m;
  if ((offset <= 0 && chord_cap <= 0) || m.vertices.empty()) return r;
  Aabb box = bounds(m);
  double q = std::max(box.diagonal() * 1e-7, 1e-12);
  std::map<std::tuple<long long, long long, long long>, int> key_of;
  std::vector<int> weld(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vec3& v = m.vertices[i];
    auto k = std::make_tuple(std::llround(v.x() / q), std::llround(v.y() / q), std::llround(v.z() / q));
    auto it = key_of.emplace(k, int(key_of.size())).first;
    weld[i] = it->second;
  }
  std::vector<Vec3> normal(key_of.size(), Vec3::Zero());
  for (const auto& t : m.triangles) {
    Vec3 p[3] = {m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]};
    Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]);
    if (n.norm() == 0) continue;
    n.normalize();
    for (int c = 0; c < 3; ++c) {
      Vec3 a = p[(c + 1) % 3] - p[c], b = p[(c + 2) % 3] - p[c];
      if (a.norm() == 0 || b.norm() == 0) continue;
      double ang = std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
      normal[weld[t[c]]] += ang * n;
    }
  }
  std::vector<Vec3> rim = rim_retraction(m, weld, key_of.size());
  std::vector<double> chord = chord_cap > 0 ? vertex_chords(m, weld, key_of.size(), chord_cap)
                                            : std::vector<double>(key_of.size(), 0.0);
  for (std::size_t i = 0; i < r.vertices.size(); ++i) {
    Vec3 n = normal[weld[i]];
    if (n.norm() > 1e-12) r.vertices[i] -= (offset + chord[weld[i]]) * n.normalized();
    if (rim[weld[i]].norm() > 1e-12) r.vertices[i] += offset * rim[weld[i]].normalized();
  }
  return r;
}

std::shared_ptr<Model> build_model(const Mesh& m) {
  auto model = std::make_shared<Model>();
  std::vector<fcl::Vector3d> v(m.vertices.begin(), m.vertices.end());
  std::vector<fcl::Triangle> t;
  t.reserve(m.triangles.size());
  for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  model->beginModel();
  model->addSubModel(v, t);
  model->endModel();
  return model;
}

std::vector<StepIn> read_steps(const json& plan, const std::string& file) {
  std::vector<StepIn> steps;
  if (!plan.contains("steps") || !plan["steps"].is_array())
    throw InputError(file + ": no array \"steps\"");
  for (const auto& s : plan["steps"]) {
    StepIn st;
    st.index = s.value("index", int(steps.size()) + 1);
    st.moving = s.at("moving").get<std::vector<std::string>>();
    st.base = s.at("base").get<std::vector<std::string>>();
    st.dir = vec3_from_json(s.at("insert_direction"), file + ": steps[" + std::to_string(st.index) + "]");
    st.motion = s.value("motion", std::string("translation"));
    steps.push_back(st);
  }
  return steps;
}

struct Replay {
  const Assembly& a;
  const std::vector<Mesh>& meshes;
  double offset, step;
  double chord_cap = 0;                                  // --chord: 3 tolerances; 0: off
  std::vector<std::shared_ptr<Model>> full, shrunk;     // lazily built per part
  std::vector<Aabb> full_box, shrunk_box;
  std::set<std::pair<int, int>> skip;                    // (moving, base) part pairs not tested
  int clamped = 0;                                       // parts whose offset was clamped

  std::shared_ptr<Model> model(int p, bool shrink) {
    auto& cache = shrink ? shrunk : full;
    if (!cache[p]) {
      // An inward offset deeper than half a part's thickness turns it inside out (and larger): clamp it
      // to a quarter of the part's smallest box extent.
      double off = std::min(offset, 0.25 * bounds(meshes[p]).size().minCoeff());
      if (shrink && off < offset) ++clamped;
      // --chord: every part, moving or not, also offset inward by its vertices' chord errors.
      Mesh m = shrink || chord_cap > 0 ? offset_inward(meshes[p], shrink ? off : 0, chord_cap) : meshes[p];
      (shrink ? shrunk_box : full_box)[p] = bounds(m);
      cache[p] = build_model(m);
    }
    return cache[p];
  }
};

struct Hit {
  bool collided = false;
  std::string moving, base;
  double s = 0;     // distance before the assembled placement, along -insert_direction
  int base_id = -1;
  long positions = 0;
};

int part_index(const Assembly& a, const std::string& name, int step) {
  int i = a.find(name);
  if (i < 0) throw InputError("plan.json: step " + std::to_string(step) + " names unknown part '" + name + "'");
  return i;
}

// Sweeps the parts `mv` (offset inward) along the insertion direction d, from beyond the extent of `bs`
// (position -s*d, s > 0) to the assembled placement (s = 0), against the full parts `bs`.
Hit sweep(Replay& r, const std::vector<int>& mv, const std::vector<int>& bs, const Vec3& dir) {
  Hit hit;
  Vec3 d = dir.normalized();
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> mo, bo;
  std::vector<std::string> mname, bname;
  std::vector<int> bid, mid;
  double max_m = -1e300, min_b = 1e300;
  // Mesh-mesh collide tests surfaces only: a part must not jump from outside an obstacle to wholly
  // inside it between two samples, so the step is also at most half of each moving part's length along d.
  double h = r.step;
  for (int p : mv) {
    if (r.meshes[p].triangles.empty()) continue;
    double lo = 1e300, hi = -1e300;
    for (const auto& v : r.meshes[p].vertices) { lo = std::min(lo, d.dot(v)); hi = std::max(hi, d.dot(v)); }
    if (hi > lo) h = std::min(h, 0.5 * (hi - lo));
    mo.push_back(std::make_unique<fcl::CollisionObjectd>(r.model(p, true)));
    mname.push_back(r.a.parts[p].name);
    mid.push_back(p);
    for (const auto& v : r.meshes[p].vertices) max_m = std::max(max_m, d.dot(v));
  }
  for (int p : bs) {
    if (r.meshes[p].triangles.empty()) continue;
    bo.push_back(std::make_unique<fcl::CollisionObjectd>(r.model(p, false)));
    bo.back()->computeAABB();
    bname.push_back(r.a.parts[p].name);
    bid.push_back(p);
    for (const auto& v : r.meshes[p].vertices) min_b = std::min(min_b, d.dot(v));
  }
  if (mo.empty() || bo.empty()) return hit;
  double s = std::max(0.0, max_m - min_b) + 2 * h + 1e-6;
  fcl::CollisionRequestd creq;
  fcl::DistanceRequestd dreq;
  int skip_distance = 0, skip_next = 1;   // exact distances are skipped while they keep coming out small
  while (true) {
    ++hit.positions;
    Vec3 t = -s * d;
    double gap = 1e300;
    bool want_distance = skip_distance == 0;
    for (std::size_t i = 0; i < mo.size(); ++i) {
      mo[i]->setTranslation(t);
      mo[i]->computeAABB();
      for (std::size_t j = 0; j < bo.size(); ++j) {
        if (r.skip.count({mid[i], bid[j]})) continue;
        double aabb_gap = mo[i]->getAABB().distance(bo[j]->getAABB());
        if (aabb_gap > h) { gap = std::min(gap, aabb_gap); continue; }
        fcl::CollisionResultd cres;
        if (fcl::collide(mo[i].get(), bo[j].get(), creq, cres) > 0) {
          hit.collided = true;
          hit.moving = mname[i];
          hit.base = bname[j];
          hit.base_id = bid[j];
          hit.s = s;
          return hit;
        }
        if (!want_distance) { gap = 0; continue; }
        fcl::DistanceResultd dres;
        fcl::distance(mo[i].get(), bo[j].get(), dreq, dres);
        gap = std::min(gap, std::max(0.0, dres.min_distance));
      }
    }
    if (!want_distance) --skip_distance;
    else if (gap < 4 * h) { skip_distance = skip_next; skip_next = std::min(2 * skip_next, 64); }
    else skip_next = 1;
    if (s <= 0) break;
    // A translation shorter than the exact gap cannot reach a collision; otherwise step by `step`.
    double adv = std::max(h, 0.95 * gap);
    s = std::max(0.0, s - adv);
  }
  return hit;
}

// The oracle (--disassemble): parts joined by an interference of contacts.json form units; a unit is
// removed when it translates to infinity along one of the six axis directions without colliding with the
// units still there. Removing a unit never blocks another, so greedy removal finds a plan whenever a
// sequential, monotone plan of single units along the axes exists; a blocker found for (unit, direction)
// is reused while it is still there.
int disassemble(Replay& r, const std::string& out) {
  const auto& a = r.a;
  std::vector<int> root(a.parts.size());
  for (std::size_t i = 0; i < root.size(); ++i) root[i] = int(i);
  std::function<int(int)> find = [&](int x) { return root[x] == x ? x : root[x] = find(root[x]); };
  std::string cf = out + "/" + kContactsFile;
  json cj = read_json_file(cf);
  int joins = 0;
  for (const auto& it : cj.value("interferences", json::array())) {
    int x = a.find(it.at("a").get<std::string>()), y = a.find(it.at("b").get<std::string>());
    if (x < 0 || y < 0) throw InputError(cf + ": interference names an unknown part");
    if (find(x) != find(y)) { root[find(x)] = find(y); ++joins; }
  }
  std::map<int, std::vector<int>> unit;
  for (std::size_t i = 0; i < root.size(); ++i) unit[find(int(i))].push_back(int(i));
  std::vector<std::vector<int>> units;
  for (auto& [k, v] : unit) units.push_back(v);
  const Vec3 dirs[6] = {Vec3::UnitZ(), -Vec3::UnitZ(), Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
  const char* dname[6] = {"+Z", "-Z", "+X", "-X", "+Y", "-Y"};
  std::vector<bool> gone(units.size(), false);
  std::vector<std::array<int, 6>> blocker(units.size());
  for (auto& b : blocker) b.fill(-1);
  std::vector<int> part_unit(a.parts.size());
  for (std::size_t u = 0; u < units.size(); ++u) for (int p : units[u]) part_unit[p] = int(u);
  std::printf("oracle: %zu units (%d interference joins), removal along +-X, +-Y, +-Z\n", units.size(), joins);
  std::size_t left = units.size();
  int sweeps = 0;
  std::vector<std::string> order;
  while (left > 1) {
    bool removed = false;
    for (std::size_t u = 0; u < units.size() && !removed; ++u) {
      if (gone[u]) continue;
      std::vector<int> rest;
      for (std::size_t v = 0; v < units.size(); ++v)
        if (!gone[v] && v != u) rest.insert(rest.end(), units[v].begin(), units[v].end());
      for (int k = 0; k < 6 && !removed; ++k) {
        if (blocker[u][k] >= 0 && !gone[part_unit[blocker[u][k]]]) continue;
        ++sweeps;
        Hit h = sweep(r, units[u], rest, -dirs[k]);
        if (h.collided) { blocker[u][k] = h.base_id; continue; }
        gone[u] = true; --left; removed = true;
        std::string names;
        for (int p : units[u]) names += (names.empty() ? "" : "+") + a.parts[p].name;
        order.push_back(names + " " + dname[k]);
      }
    }
    if (!removed) break;
  }
  for (std::size_t i = 0; i < order.size(); ++i) std::printf("oracle: removal %zu: %s\n", i + 1, order[i].c_str());
  if (left <= 1) {
    std::printf("oracle: FEASIBLE: %zu single-unit removals along the axes (%d sweeps)\n", order.size(), sweeps);
    return 0;
  }
  std::printf("oracle: STUCK with %zu units (%d sweeps):\n", left, sweeps);
  for (std::size_t u = 0; u < units.size(); ++u) {
    if (gone[u]) continue;
    std::string line;
    for (int p : units[u]) line += (line.empty() ? "" : "+") + a.parts[p].name;
    line += ":";
    for (int k = 0; k < 6; ++k)
      line += std::string(" ") + dname[k] + " by " + (blocker[u][k] >= 0 ? a.parts[blocker[u][k]].name : "?");
    std::printf("  %s\n", line.c_str());
  }
  return 1;
}

int usage(const char* msg) {
  std::fprintf(stderr, "asmplan-replay-check: %s\nusage: asmplan-replay-check OUT [--offset MM | --offset-tol F] "
               "[--step MM] [-q] [--disassemble] [--allow-recorded] [--chord]\n", msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto num = [&](double& x) {
      if (i + 1 >= argc) return false;
      char* end = nullptr;
      x = std::strtod(argv[++i], &end);
      return end && *end == 0;
    };
    if (a == "--offset") { if (!num(o.offset) || o.offset <= 0) return usage("--offset needs a positive number"); }
    else if (a == "--offset-tol") { if (!num(o.offset_tol) || o.offset_tol <= 0) return usage("--offset-tol needs a positive number"); }
    else if (a == "--step") { if (!num(o.step) || o.step <= 0) return usage("--step needs a positive number"); }
    else if (a == "-q") o.quiet = true;
    else if (a == "--disassemble") o.disassemble = true;
    else if (a == "--allow-recorded") o.allow_recorded = true;
    else if (a == "--chord") o.chord = true;
    else if (a == "-h" || a == "--help") { usage("replays OUT/plan.json with inward-offset sweeps"); return 0; }
    else if (!a.empty() && a[0] == '-') return usage(("unknown option " + a).c_str());
    else if (o.out.empty()) o.out = a;
    else return usage("one work directory only");
  }
  if (o.out.empty()) return usage("no work directory");
  auto t0 = std::chrono::steady_clock::now();
  try {
    std::string af = o.out + "/" + kAssemblyFile, pf = o.out + "/" + kPlanFile;
    Assembly a = assembly_from_json(read_json_file(af), af);
    std::vector<Mesh> meshes = read_mesh_store(o.out + "/" + kMeshStoreFile, a);
    json pj = read_json_file(pf);
    std::vector<StepIn> steps = read_steps(pj, pf);
    std::string status = pj.value("status", std::string("?"));
    double offset = o.offset > 0 ? o.offset : o.offset_tol * a.tolerance;
    double step = o.step > 0 ? o.step : offset;
    if (!(offset > 0) || !(step > 0)) throw InputError(af + ": tolerance is 0; give --offset");
    std::printf("replay %s: %zu parts, %zu steps, status %s, tolerance %.4g mm, offset %.4g mm, step %.4g mm\n",
                o.out.c_str(), a.parts.size(), steps.size(), status.c_str(), a.tolerance, offset, step);
    Replay r{a, meshes, offset, step, o.chord ? 3 * a.tolerance : 0, {}, {}, {}, {}, {}, 0};
    r.full.resize(a.parts.size());
    r.shrunk.resize(a.parts.size());
    r.full_box.resize(a.parts.size());
    r.shrunk_box.resize(a.parts.size());
    if (o.disassemble) return disassemble(r, o.out);
    // Pairs that contacts.json records as interfering (deeper than the tolerance at the assembled
    // placement): a collision of such a pair is labelled, since no inward offset below their depth clears it.
    std::map<std::pair<std::string, std::string>, double> interfering;
    try {
      json cj = read_json_file(o.out + "/" + kContactsFile);
      for (const auto& it : cj.value("interferences", json::array())) {
        std::string x = it.at("a"), y = it.at("b");
        interfering[{std::min(x, y), std::max(x, y)}] = it.value("depth", 0.0);
        int ix = a.find(x), iy = a.find(y);
        if (o.allow_recorded && ix >= 0 && iy >= 0) { r.skip.insert({ix, iy}); r.skip.insert({iy, ix}); }
      }
    } catch (const std::exception&) {}
    int collisions = 0, unsupported = 0, recorded = 0;
    std::set<std::string> placed;
    for (const auto& st : steps) {
      for (const auto& n : st.moving) placed.insert(n);
      for (const auto& n : st.base) placed.insert(n);
      if (st.motion != "translation") {
        ++unsupported;
        std::printf("step %d: motion '%s' not replayed\n", st.index, st.motion.c_str());
        continue;
      }
      std::vector<int> mv, bs;
      for (const auto& n : st.moving) mv.push_back(part_index(r.a, n, st.index));
      for (const auto& n : st.base) bs.push_back(part_index(r.a, n, st.index));
      Hit h = sweep(r, mv, bs, st.dir);
      if (h.collided) {
        ++collisions;
        Vec3 at = -h.s * st.dir.normalized();
        auto rec = interfering.find({std::min(h.moving, h.base), std::max(h.moving, h.base)});
        std::string note = h.s == 0 ? " [at the assembled placement]" : "";
        if (rec != interfering.end()) {
          ++recorded;
          note += " [a recorded interference of " + fmt("%.3g", rec->second) + " mm (insertion or join)]";
        }
        std::printf("step %d: COLLISION %s with %s at %.6g mm before the assembled placement "
                    "(translation %.6g %.6g %.6g; dir %.4g %.4g %.4g)%s\n",
                    st.index, h.moving.c_str(), h.base.c_str(), h.s, at.x(), at.y(), at.z(), st.dir.x(),
                    st.dir.y(), st.dir.z(), note.c_str());
      } else if (!o.quiet) {
        std::printf("step %d: clean (%zu moving, %zu base, %ld positions)\n", st.index, st.moving.size(),
                    st.base.size(), h.positions);
      }
    }
    // A complete plan without steps whose tree is one leaf holding the parts (joined into one rigid unit by their
    // interferences): those parts are placed, there is nothing to move.
    if (steps.empty() && status == "complete" && pj.contains("tree") && pj["tree"].is_object() && pj["tree"].contains("nodes")) {
      const json& t = pj["tree"];
      for (const auto& n : t["nodes"])
        if (n.value("id", -1) == t.value("root", 0) && (!n.contains("children") || n["children"].empty())) {
          auto unit = n.value("parts", std::vector<std::string>{});
          placed.insert(unit.begin(), unit.end());
          std::printf("%zu part(s) form one rigid unit (the tree's one leaf): no step to replay\n", unit.size());
        }
    }
    int missing = 0;
    for (const auto& p : a.parts)
      if (!placed.count(p.name) && a.parts.size() > 1) ++missing;
    if (missing)
      std::printf("%d part(s) in no step%s\n", missing, status == "complete" ? " of a complete plan" : "");
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r.clamped) std::printf("%d part(s) thinner than 4 x the offset: their offset was clamped\n", r.clamped);
    std::printf("replay: %s: %d colliding step(s) (%d of them a recorded interference pair), %d not replayed, "
                "%zu steps, %.2f s\n", collisions ? "FAIL" : "clean", collisions, recorded, unsupported,
                steps.size(), secs);
    return collisions || (missing && status == "complete") ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asmplan-replay-check: %s\n", e.what());
    return 2;
  }
}
