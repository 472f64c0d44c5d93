// FCL collision models of the parts (OBBRSS hierarchies, paper 4.3), for the reference FCL near-pair pass:
// only the tests (which check the contacts stage's near pairs against fcl::distance) and the contacts
// benchmark (bench/contacts_bench.cpp) use them: no stage builds FCL models of parts (their triangle
// queries run on the box trees of geom/tri_tree.h).
// Meshes are already in the product frame U (paper, 3), so every object has the identity pose.
#pragma once
#include "core/mesh.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision_object.h>

#include <memory>
#include <vector>

namespace asmplan {

using FclModel = fcl::BVHModel<fcl::OBBRSSd>;
using FclModelPtr = std::shared_ptr<FclModel>;

// One OBBRSS bounding-volume hierarchy over the triangles of `m` (vertices in U). An empty mesh gives a
// model with no triangles (FCL cannot build it); callers skip such parts (see `fcl_model_usable`).
FclModelPtr build_fcl_model(const Mesh& m);
// The same for mesh m's triangles over other vertices (an offset copy of m: the replay's three copies).
FclModelPtr build_fcl_model(const std::vector<Vec3>& vertices, const std::vector<std::array<std::uint32_t, 3>>& triangles);

// The models of all parts, in part order, built on `threads` threads (>= 1). Deterministic: a model
// depends only on its mesh.
std::vector<FclModelPtr> build_fcl_models(const std::vector<Mesh>& meshes, int threads = 1);

// True when the model holds at least one triangle and was built (usable in fcl::distance/collide).
bool fcl_model_usable(const FclModelPtr& m);

// Collision objects at the identity pose over `models` (null entries for unusable models), with their
// world AABBs computed: ready to register with a broadphase manager. The objects keep the models alive.
std::vector<std::unique_ptr<fcl::CollisionObjectd>> make_fcl_objects(const std::vector<FclModelPtr>& models);

}  // namespace asmplan
