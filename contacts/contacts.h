// The contacts stage (paper, 4.3): near pairs from an FCL broadphase, then per pair the contact patches
// (facing surface pieces merged into planar patches; edge and point contacts) and interferences deeper
// than the tolerance. The result is the ContactSet of core/contact_set.h, written as contacts.json.
#pragma once
#include "geom/tri_tree.h"
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace asmplan {

struct ContactSettings {
  double tolerance = 0;              // mm, > 0: surfaces within it touch; penetration deeper interferes
  double angle_tolerance_deg = 5.0;  // facing normals (antiparallel within it) and normal clustering
  std::string interference = "join"; // recorded in the ContactSet: "join" | "warn" | "error"
  int threads = 2;                   // worker threads for trees and pairs; the result does not depend on it
  // Progress lines ("pairs 1200/5068"), called at most about once a second, from one thread at a time.
  std::function<void(const std::string&)> progress;
};

struct ContactStats {
  std::size_t candidate_pairs = 0;   // broadphase pairs with bounding boxes within tol
  std::size_t near_pairs = 0;        // pairs with triangles within tol (contacts or interference)
  std::size_t triangle_pairs = 0;    // triangle pairs examined
  double seconds_broadphase = 0, seconds_trees = 0, seconds_pairs = 0;
};

// What one pair (a, b) gives: the patches with normals from b into a, and the interference diagnosis.
struct PairAnalysis {
  bool near = false;                 // some triangles of a and b within tol
  std::vector<Patch> patches;        // stable order: faces, then edges, then points; by normal
  bool interferes = false;           // penetration deeper than tol
  double depth = 0;                  // estimated penetration depth (see docs/contacts-json.md)
  Vec3 at = Vec3::Zero();            // a point of the overlap region
  std::size_t triangle_pairs = 0;
  // Overlapping surfaces facing the same way (both outward normals alike, within tol and the angle
  // tolerance): their area (mm^2) and a point of the largest piece. Most of a part's surface coinciding
  // so with the other's means one solid twice (a duplicate); find_contacts decides.
  double coplanar_area = 0;
  Vec3 coplanar_at = Vec3::Zero();
  int sealed = -1;                   // 0: a, 1: b lies in a closed void of the other (find_contacts; no overlap)
};

// Analyses one pair of parts whose triangle trees are given. Throws std::invalid_argument for tol <= 0.
// closed_a, closed_b: whether each mesh is closed (geom/inside.h closed_mesh; -1: computed here). An open mesh
// is a surface: nothing is inside it, and it interferes only where triangles cross it deeper than tol.
PairAnalysis analyze_pair(const Mesh& ma, const TriTree& ta, const Mesh& mb, const TriTree& tb, double tol,
                          double angle_tolerance_deg = 5.0, int closed_a = -1, int closed_b = -1);

// The near pairs by bounding boxes: broadphase_near_pairs of geom/broadphase.h.

// Insertions (contacts/insertion.cpp; issue 22): each interference that a straight insertion of its smaller
// part explains gets Interference::inserted and ::direction. `boxes` are the parts' bounding boxes.
void find_insertions(const std::vector<Mesh>& meshes, const std::vector<Aabb>& boxes, double tol, int threads,
                     ContactSet& cs);

// The whole stage on meshes in memory (part k of `a` is meshes[k]). Deterministic: the same input gives
// the same ContactSet whatever `threads`. Throws InputError for a bad tolerance or angle.
ContactSet find_contacts(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSettings& s,
                         ContactStats* stats = nullptr);

// The executable's work: read OUT/assembly.json and OUT/meshes.bin, find contacts, write OUT/contacts.json
// atomically. Bad input, a bad option, or an interference under the "error" policy throws InputError
// (exit 2) and writes nothing (a stale contacts.json is removed in the interference case).
struct ContactStageOptions {
  std::string work_dir;
  std::optional<double> tolerance;   // default: assembly.json's resolved tolerance
  std::string interference;          // empty: assembly.json's settings.interference
  int threads = 2;
  int verbosity = 1;                 // 0 quiet, 1 normal, 2 verbose (stderr)
};
struct ContactStageResult {
  ContactSet contacts;
  ContactStats stats;
  std::string path;                  // the contacts.json written
  double seconds = 0;
};
ContactStageResult run_contacts_stage(const ContactStageOptions& o);

}  // namespace asmplan
