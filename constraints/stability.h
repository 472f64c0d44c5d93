// Stability under gravity and fixturing (paper, 8.3): mass properties of closed meshes, and the static-
// equilibrium test of a subassembly resting on its base part in the assembly orientation (docs/stability.md).
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"
#include "core/part_set.h"
#include <array>
#include <functional>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <string>
#include <utility>
#include <vector>

namespace asmplan::ndbg {
struct FastenerSpec;   // ndbg/hooks.h: what make_stability_model reads of the constraints' fasteners
}

namespace asmplan::constraints {

// Volume (mm^3) and centre of mass (mm, product frame) of a closed, outward-oriented mesh of uniform
// density, by the divergence theorem (signed tetrahedra from the origin). A mesh of no volume gets the
// centroid of its vertices and volume 0.
struct MassProperties {
  double volume = 0;
  Vec3 com = Vec3::Zero();
};
MassProperties mass_properties(const Mesh& m);

struct StabilitySettings {
  double friction = 0.3;        // Coulomb coefficient of every contact (manifest `friction`)
  int pyramid_facets = 8;       // facets of the inscribed friction pyramid at a contact point
  // The margin: S must stay put under gravity tilted by this angle towards each of four horizontal
  // directions (hence, by convexity, every tilt inside that square, vertical included). Zero would call
  // a ball on a face or a cylinder on a line stable (an equilibrium exists, knife-edge).
  double tilt_deg = 8;
  int max_single_holds = 32;    // single bodies tried as the one extra hold before the greedy growth
};

// One contact point as seen from part `self`: the other part, the point, and the contact normal pointing
// from `other` into `self` (the direction of a pushing force on self).
struct ContactPoint {
  int other = 0;
  Vec3 at = Vec3::Zero();
  Vec3 n = Vec3::UnitZ();
};

// A fastener as a joint (8.4): once it is in S with every part it fastens and its partners (the bolt of
// a nut, the nut of a bolt: `after`, both ways) it is rigidly joined to them: the joint carries any force.
struct FastenerJoint {
  int part = -1;
  std::vector<int> fastens;
  std::vector<int> partners;
};

// Everything the test needs, derived once from the product (plan stage).
struct StabilityModel {
  Vec3 up = Vec3::UnitZ();
  std::vector<double> mass;                        // per part: density x volume
  double total_mass = 1;                           // of the product
  std::vector<double> volume;                      // per part, mm^3, assembly.json's (the base choice)
  std::vector<Vec3> com;                           // per part
  std::vector<std::vector<ContactPoint>> contacts; // per part, sorted by other part
  // per part: its floors, the indices into `contacts` of those that may carry it in the certificate (normal
  // within 60 degrees of up and within the friction cone of some tilted gravity): all the certificate reads
  std::vector<std::vector<int>> floors;
  std::vector<int> unit;                           // joined unit (rigid together), smallest id of the unit
  std::vector<FastenerJoint> fasteners;
  std::vector<char> is_fastener;
  int base_part = -1;                              // the product's base part (rules), -1: none
  double length = 1;                               // characteristic length (moment scaling), mm
  // The table: the base stands on it, and so does every part whose lowest point (along up) is level with
  // the base's lowest point (within `table_tol`): those rest on the fixture's table, not on other parts.
  std::vector<double> low;                         // per part: min of up . x over its mesh
  double table_tol = 0;                            // mm
  double floor_cos = 0.5;                          // a floor's normal: n . up >= floor_cos
  StabilitySettings settings;
};

StabilityModel make_stability_model(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& c,
                                    const std::vector<ndbg::FastenerSpec>& fasteners, const std::vector<int>& unit,
                                    const StabilitySettings& s);

// The base part of subassembly S: the product's base part when it is in S, else the largest-volume part
// of S that is no fastener (the first on ties), as the planner keeps it in the base side (ndbg/local_view).
int stability_base(const StabilityModel& m, const PartSet& S);

// The parts of S (sorted ids) that must be held for S to stay put with `base` fixed; empty: stable.
// How the set is found and in which sense it is smallest: docs/stability.md.
struct HoldResult {
  std::vector<int> hold;
  bool minimum = true;      // proven smallest (the forced holds, or those plus one part)
  int lps = 0;              // GLPK problems solved for this answer
};
// What find_hold keeps across calls (optional): the per-body test "stable if all its neighbours were
// fixed" by the body's parts and the parts it touches in S; and per gravity direction each body's last
// certificate (parallel forces), reused while its parts, its allowed supports and its load are the same.
struct CascadeEntry {
  std::vector<int> parts;
  std::vector<char> allowed;                    // per touch: may carry this body
  double load = 0;
  Vec3 at = Vec3::Zero();                       // load x its point of application
  std::vector<std::pair<int, double>> weights;  // (touch, share of the load)
};
struct StabilityMemo {
  std::unordered_map<std::uint64_t, bool> local;   // by a 64-bit hash of those parts
  std::array<std::vector<CascadeEntry>, 4> cascade;   // by the body's named part (part id)
};
HoldResult find_hold(const StabilityModel& m, const PartSet& S, int base, StabilityMemo* memo = nullptr);

// The last subassembly certified stable in which every body is one part (no joins, no fastener), with
// its certificate (parallel forces, docs/stability.md) per tilted gravity: the load on each free part,
// its point of application and the shares it passes to its supports. S plus one part is then checked by
// putting the new part first in the cascade and updating only the loads it changes (chain_extend).
struct StabilityChain {
  struct Share {
    const ContactPoint* c = nullptr;   // of the carried part: c->other carries it, at c->at
    double beta = 0;
  };
  bool valid = false;
  PartSet S;
  int base = -1;
  std::vector<char> in, fixed;   // per part of the product
  std::vector<int> rank;         // per free part: its place in the cascade (loads go to higher ranks)
  int min_rank = 0;
  std::array<std::vector<double>, 4> load;
  std::array<std::vector<Vec3>, 4> at;   // load x its point of application
  std::array<std::vector<std::vector<Share>>, 4> shares;
};
// Certifies S (with `base` fixed) part by part and keeps the certificate in `ch`; false (and `ch`
// invalid) when S has a join or a fastener or the certificate fails.
bool chain_build(const StabilityModel& m, const PartSet& S, int base, StabilityChain& ch);
// True when S is ch.S plus or minus one part p (no join, no fastener, not the base; a leaving p carries
// nothing) and the certificate follows: p's weight added or taken away, the changed loads below it pass
// the support test; then `ch` holds S. True proves S stable (hold empty); false proves nothing and
// leaves `ch` as it was.
bool chain_extend(const StabilityModel& m, const PartSet& S, int base, StabilityChain& ch);

// The memoised check by part set, as ndbg::HoldCheck wants it (ExtendedCheck::hold), with counters.
class StabilityCheck {
 public:
  explicit StabilityCheck(const StabilityModel* m) : m_(m) {}
  std::vector<int> operator()(const PartSet& S, int base);
  long calls() const { return calls_; }
  long computed() const { return computed_; }
  long lps() const { return lps_; }
  long chained() const { return chained_; }     // answered by chain_extend
  long builds() const { return builds_; }       // chains built (chain_build)
  double seconds() const { return seconds_; }   // CPU seconds of the calls (this thread)

 private:
  const StabilityModel* m_;
  struct Entry {
    PartSet S;
    int base;
    std::vector<int> hold;
  };
  std::unordered_map<std::uint64_t, std::vector<Entry>> memo_;   // by a hash of (S, base): no copy of S to look up
  long computed_ = 0;
  StabilityMemo memo_local_;
  StabilityChain chain_;
  PartSet last_stable_;   // the last subassembly found stable, and its base
  int last_base_ = -1;
  long calls_ = 0, lps_ = 0, chained_ = 0, builds_ = 0;
  double seconds_ = 0;
};

// Fills Step::stable and Step::hold of every step of `plan` (the subassembly after the step: base and
// moving side) with `hold`, the base of each chosen by stability_base. `names` are the part names by id.
void annotate_stability(Plan& plan, const std::vector<std::string>& names, const StabilityModel& m,
                        const std::function<std::vector<int>(const PartSet&, int)>& hold);

}  // namespace asmplan::constraints
