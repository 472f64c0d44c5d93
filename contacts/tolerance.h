// Toleranced parts (paper, 7; issue 26, docs/tolerances.md): the geometry of the strong and weak blocking graphs
// for positional tolerance zones. Part i may sit anywhere within t_i of its placement; a pair's combined
// tolerance is t_ij = t_i + t_j. Strong (every instance): gaps below t_ij are contacts, the moving part grown by
// t_ij sweeps; weak (some instance): only overlap beyond t_ij blocks, the moving part shrunk by t_ij sweeps.
#pragma once
#include "contacts/contacts.h"
#include "geom/sweep.h"
#include "geom/tri_tree.h"
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"

#include <map>
#include <memory>
#include <set>
#include <tuple>
#include <vector>

namespace asmplan {

// `m` with every face moved by `delta` along its outward normal (delta < 0: inward): vertices welded by
// position move along their angle-weighted normals, mitred so that each face moves by |delta| (at most 3 |delta|
// at a sharp corner). Triangles and their order are kept.
Mesh offset_mesh(const Mesh& m, double delta);

// The per-part tolerances of `a` (mm, >= 0; Assembly::position_tolerance) and whether any is above zero.
std::vector<double> part_tolerances(const Assembly& a);
bool any_tolerance(const std::vector<double>& t);

// The smallest clearance between part i moving along unit d and part j, at nominal: the least distance between
// them after a travel s, over travels s_k = s1 2^k up to the extent of i along d, among those where the
// distance is below s_k / 2 (a surface alongside the motion, not one that the motion leaves: a face left along
// d recedes at least half as fast as the part travels when it lies within 60 degrees of facing d) and above
// `touch` (surfaces within it touch: a contact, which every instance keeps, slides). -1 when no such gap is
// within `reach` mm.
double motion_clearance(const Mesh& mi, const TriTree& ti, const Mesh& mj, const TriTree& tj, const Vec3& d,
                        double reach, double s1, double touch);

// The strong and weak geometry over a product's parts (not thread-safe; answers cached per part and direction).
class ToleranceGeometry {
 public:
  // Keeps references to `meshes` and `t` (per-part tolerances): they must outlive it. tol: contact tolerance.
  ToleranceGeometry(const std::vector<Mesh>& meshes, const std::vector<double>& t, double tol);
  ~ToleranceGeometry();

  double combined(int i, int j) const { return t_[i] + t_[j]; }
  // The pairs in contact at nominal (contacts.json's pairs and interferences): spatial relations that every
  // instance keeps (paper, 7: placements are defined by them), so their contacts slide as at nominal and only
  // gaps vary. The grown sweep is not applied to them (grown, a resting part would overlap its support).
  void set_relations(const ContactSet& c);
  bool touching(int i, int j) const { return related(i, j); }
  // Strong extended check: the parts j that i, moving alone along d, may meet in some instance: i grown by t_i
  // sweeps into j grown by t_j (an obstacle ahead), or a gap alongside the motion below t_ij (motion_clearance).
  std::vector<int> strong_hits(int i, const Vec3& d);
  // Weak extended check: the parts that i hits in every instance (both shrunk by their tolerances).
  std::vector<int> weak_hits(int i, const Vec3& d);
  // Why the strong check blocks i along d at j: 0 free, 1 a gap alongside below t_ij, 2 an obstacle ahead;
  // `gap` gets the clearance (motion_clearance, or 0 for an obstacle ahead).
  int strong_blocked(int i, int j, const Vec3& d, double& gap);
  // The clearance of i along d against j at nominal (motion_clearance within a reach of 4 max t + 1 mm).
  double clearance(int i, int j, const Vec3& d);
  // Do i and j overlap deeper than tol in every instance (both shrunk by their tolerances still interfere)?
  bool overlap_in_every_instance(int i, int j);
  // Contacts of the strong NDBG: the patches of the pairs whose surfaces come within tol + t_ij (analyze_pair at
  // that tolerance), normals from b into a as in contacts.json; only pairs with t_ij > 0.
  std::vector<ContactPair> strong_contacts(const std::vector<std::string>& names, double angle_deg);

 private:
  const TriTree& tree(int i);
  const std::vector<Mesh>& meshes_;
  const std::vector<double>& t_;
  double tol_;
  std::vector<Mesh> grown_, shrunk_;
  std::unique_ptr<SweepIndex> grown_index_, shrunk_index_;
  std::vector<std::unique_ptr<TriTree>> trees_;
  std::vector<Aabb> boxes_;
  std::map<std::tuple<int, int, long long, long long, long long>, double> gaps_;
  std::set<std::pair<int, int>> relations_;
  bool related(int i, int j) const { return relations_.count({std::min(i, j), std::max(i, j)}) > 0; }
};

}  // namespace asmplan
