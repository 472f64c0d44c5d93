// Near pairs of parts from their bounding boxes (paper, 4.3: the contacts stage's first pass): FCL's dynamic
// AABB tree broadphase over one box shape per part.
#include "geom/broadphase.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <cstdint>
#include <memory>

namespace asmplan {

namespace {
struct BroadData {
  double tol, pin;
  std::vector<std::pair<int, int>> pairs;
};
bool near_callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data, double& dist) {
  auto* d = static_cast<BroadData*>(data);
  if (o1->getAABB().distance(o2->getAABB()) <= d->tol) {
    int i = static_cast<int>(reinterpret_cast<std::intptr_t>(o1->getUserData()));
    int j = static_cast<int>(reinterpret_cast<std::intptr_t>(o2->getUserData()));
    d->pairs.emplace_back(std::min(i, j), std::max(i, j));
  }
  dist = d->pin;   // never let the running minimum prune pairs that are within tol
  return false;
}
}  // namespace

std::vector<std::pair<int, int>> broadphase_near_pairs(const std::vector<Aabb>& boxes, double tol) {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objs;
  std::vector<fcl::CollisionObjectd*> ptrs;
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    if (boxes[k].empty()) continue;
    Vec3 size = boxes[k].size();
    auto box = std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = boxes[k].center();
    objs.push_back(std::make_unique<fcl::CollisionObjectd>(box, tf));
    objs.back()->setUserData(reinterpret_cast<void*>(static_cast<std::intptr_t>(k)));
    objs.back()->computeAABB();
    ptrs.push_back(objs.back().get());
  }
  BroadData data{tol, tol * (1 + 1e-9) + 1e-300, {}};
  if (ptrs.size() >= 2) {
    fcl::DynamicAABBTreeCollisionManagerd manager;
    manager.registerObjects(ptrs);
    manager.setup();
    manager.distance(&data, near_callback);
  }
  std::sort(data.pairs.begin(), data.pairs.end());
  data.pairs.erase(std::unique(data.pairs.begin(), data.pairs.end()), data.pairs.end());
  return data.pairs;
}

}  // namespace asmplan
