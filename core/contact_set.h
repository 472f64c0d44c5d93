// Contacts between parts (paper, 4.3), written by the contacts stage (contacts.json). A patch's normal n
// points from part b into part a: the direction in which a may leave b; n . d < 0 means b blocks a along d.
#pragma once
#include "core/geometry.h"
#include <string>
#include <vector>

namespace asmplan {

struct Patch {
  Vec3 normal = Vec3::Zero();   // unit, from b into a
  std::vector<Vec3> points;     // convex-hull vertices of the overlap polygon (one point: point contact)
  double area = 0;              // mm^2; 0 for point and edge contacts
  std::string type = "face";    // "face" | "edge" | "point"
};

struct ContactPair {
  int a = 0, b = 0;             // part ids, a < b
  std::string a_name, b_name;
  std::vector<Patch> patches;
};

struct Interference {
  int a = 0, b = 0;
  std::string a_name, b_name;
  double depth = 0;             // estimated penetration, mm
  Vec3 at = Vec3::Zero();       // a point inside the overlap
  bool coincident = false;      // the two solids coincide (boxes within 2 tol, volumes within 2 %): a duplicate?
  int sealed = -1;              // no overlap: this part (a or b) lies in a closed void of the other (moulded in,
                                // sealed in a case): one rigid unit under every policy; depth 0
  bool is_sealed() const { return sealed >= 0; }
  int outer() const { return sealed == a ? b : a; }
  // An insertion (docs/contacts-json.md, "Insertions"): the overlap is explained by the smaller part
  // `inserted` (a or b) moving along the unit `direction` into the other (a pin pressed into a bore, a peg
  // into a hole, a pin moulded into a housing): it leaves the other along -direction with nothing but the
  // overlap in its way. -1: no straight insertion explains the overlap (the pair is joined or refused).
  int inserted = -1;
  Vec3 direction = Vec3::Zero();
  int host() const { return inserted == a ? b : a; }   // the part it goes into
};

struct ContactSet {
  double tolerance = 0;
  std::string interference_policy = "join";
  std::vector<ContactPair> pairs;            // sorted by (a, b)
  std::vector<Interference> interferences;   // sorted by (a, b)
};

}  // namespace asmplan
