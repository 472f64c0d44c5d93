// Building FCL OBBRSS models from core meshes (see fcl_models.h). Building dominates the cost of the
// near-pair pass on large products (~4 us per triangle), so the parts are built on worker threads.
#include "geom/fcl_models.h"

#include <algorithm>
#include <atomic>
#include <thread>

namespace asmplan {

FclModelPtr build_fcl_model(const Mesh& m) { return build_fcl_model(m.vertices, m.triangles); }

FclModelPtr build_fcl_model(const std::vector<Vec3>& vertices, const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  auto model = std::make_shared<FclModel>();
  if (triangles.empty()) return model;
  std::vector<fcl::Vector3d> ps(vertices.begin(), vertices.end());
  std::vector<fcl::Triangle> ts;
  ts.reserve(triangles.size());
  for (const auto& t : triangles) ts.emplace_back(t[0], t[1], t[2]);
  model->beginModel(static_cast<int>(ts.size()), static_cast<int>(ps.size()));
  model->addSubModel(ps, ts);
  model->endModel();
  model->computeLocalAABB();
  return model;
}

bool fcl_model_usable(const FclModelPtr& m) {
  return m && m->num_tris > 0 && m->build_state == fcl::BVH_BUILD_STATE_PROCESSED;
}

std::vector<FclModelPtr> build_fcl_models(const std::vector<Mesh>& meshes, int threads) {
  std::vector<FclModelPtr> out(meshes.size());
  threads = std::max(1, std::min<int>(threads, static_cast<int>(meshes.size())));
  // Largest meshes first, handed out dynamically: balances the threads without changing any result.
  std::vector<std::size_t> order(meshes.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return meshes[x].triangles.size() > meshes[y].triangles.size();
  });
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t k; (k = next.fetch_add(1)) < order.size();) out[order[k]] = build_fcl_model(meshes[order[k]]);
  };
  if (threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work);
    for (auto& th : pool) th.join();
  }
  return out;
}

std::vector<std::unique_ptr<fcl::CollisionObjectd>> make_fcl_objects(const std::vector<FclModelPtr>& models) {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objs(models.size());
  for (std::size_t k = 0; k < models.size(); ++k) {
    if (!fcl_model_usable(models[k])) continue;
    objs[k] = std::make_unique<fcl::CollisionObjectd>(models[k]);
    objs[k]->computeAABB();
  }
  return objs;
}

}  // namespace asmplan
