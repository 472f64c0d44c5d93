// What the stability files share (paper, 8.3): the rigid bodies of a subassembly S, the cascade order of
// the certificate, and the steps of the test (bodies, certificate, LP) that the hold search combines.
#pragma once
#include "constraints/stability.h"

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace asmplan::constraints::detail {

constexpr double kFeasible = 1e-7;   // total slack (in units of S's weight) below which an LP is feasible
// Friction acts only where the normal is within 60 degrees of the up axis (floors and ceilings): a side
// contact (a bore, a wall, a slot) pushes but does not grip, since a fit carries no preload; otherwise the
// LP would squeeze a part in a tessellated bore with unbounded normal forces and hold it by friction.
constexpr double kGripCos = 0.5;

// A rigid body of S: parts joined by interference or by engaged fasteners.
struct Body {
  int rep = -1;                       // the part named when the body is held: its largest
  double mass = 0;                    // normalised: the product weighs 1
  Vec3 com = Vec3::Zero();
  struct Touch {                      // a contact point of the model, n from the other body into this one
    int body;
    const ContactPoint* c;
    const Vec3& at() const { return c->at; }
    const Vec3& n() const { return c->n; }
  };
  template <class T> struct Span {    // a range of one of Bodies' flat arrays
    const T* p = nullptr;
    std::size_t n = 0;
    std::size_t size() const { return n; }
    const T& operator[](std::size_t i) const { return p[i]; }
    const T* begin() const { return p; }
    const T* end() const { return p + n; }
  };
  Span<int> parts;                    // sorted
  Span<Touch> floors;                 // the touches from its parts' floors (StabilityModel::floors)
  Span<Touch> touches;                // every touch, and
  Span<int> touched_parts;            // the parts of other bodies it touches, sorted (the local memo key):
                                      // both only after complete_bodies (the certificate reads floors only)
};

struct Bodies {
  std::vector<Body> list;
  int base = -1;                      // index of the base body
  double total = 0;                   // S's mass, in units of the product's
  std::vector<int> part_store;        // the bodies' parts, floors, touches and touched parts, body after body
  std::vector<Body::Touch> floor_store, touch_store;
  std::vector<int> touched_store;
  std::vector<int> body_of;           // per part of the product: its body, -1 when not in S
};

// True proves equilibrium; false proves nothing (the LP decides).
// The order of the cascade (free bodies by decreasing height of their centre of mass) and, per body and
// touch, whether the touched body may carry it (fixed, or lower in the order): the same for every tilt.
struct Ranking {
  std::vector<int> order, rank;
  std::vector<char> allowed_store;
  std::vector<std::size_t> allowed_at;   // per body: its first entry in allowed_store
  const char* allowed(int b) const { return allowed_store.data() + allowed_at[b]; }
};

// stability_bodies.cpp
Bodies make_bodies(const StabilityModel& m, const PartSet& S, int base);
void complete_bodies(const StabilityModel& m, Bodies& B);
std::vector<char> on_table(const StabilityModel& m, const Bodies& B);
std::uint64_t local_key(const Body& b);
std::vector<int> held_parts(const Bodies& B, const std::vector<char>& held);
// stability_certificate.cpp
std::array<Vec3, 4> tilted_downs(const StabilityModel& m);
bool convex_weights(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& target,
                    std::vector<std::pair<int, double>>& out);
Ranking rank_bodies(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, const std::vector<int>& only);
bool parallel_cascade(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, const Vec3& down,
                      const Ranking& R, bool pass_down = true, std::vector<CascadeEntry>* cache = nullptr);
bool certified(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, StabilityMemo* memo);
std::vector<int> unsupported(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed);
// stability_lp.cpp
double equilibrium_lp(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed,
                      const std::array<Vec3, 4>& downs, std::vector<double>* slack);

}  // namespace asmplan::constraints::detail
