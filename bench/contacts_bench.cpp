// Benchmark of the contacts stage against a bare FCL pass over the same objects, in the same run:
// bare = OBBRSS model builds + dynamic AABB tree broadphase distance query (callback pinning the
// distance to tol) + fcl::distance on every visited pair; stage = find_contacts (broadphase, triangle
// trees, patches, interference). Prints wall and CPU seconds and the ratio. Built by bench/contacts-run.
#include "contacts/contacts.h"
#include "geom/fcl_models.h"
#include "core/io.h"

#include <fcl/narrowphase/distance.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>

using namespace asmplan;

namespace {
struct Timer {
  std::chrono::steady_clock::time_point w = std::chrono::steady_clock::now();
  std::clock_t c = std::clock();
  double wall() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - w).count(); }
  double cpu() const { return double(std::clock() - c) / CLOCKS_PER_SEC; }
};
struct Bare {
  double tol, pin;
  std::size_t visited = 0, near = 0;
};
bool bare_callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data, double& dist) {
  auto* b = static_cast<Bare*>(data);
  if (o1->getAABB().distance(o2->getAABB()) <= b->tol) {
    ++b->visited;
    fcl::DistanceRequestd req;
    fcl::DistanceResultd res;
    fcl::distance(o1, o2, req, res);
    if (res.min_distance <= b->tol) ++b->near;
  }
  dist = b->pin;
  return false;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: contacts_bench WORK_DIR [THREADS]\n");
    return 64;
  }
  std::string dir = argv[1];
  int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  Assembly a = assembly_from_json(read_json_file(dir + "/assembly.json"), dir + "/assembly.json");
  std::vector<Mesh> meshes = read_mesh_store(dir + "/meshes.bin", a);
  std::size_t tris = 0;
  for (const auto& m : meshes) tris += m.triangles.size();
  const double tol = a.tolerance;
  std::printf("product: %zu parts, %zu triangles, tol %.6g mm\n", meshes.size(), tris, tol);

  Timer tb;
  auto models = build_fcl_models(meshes, 1);
  double build_wall = tb.wall(), build_cpu = tb.cpu();
  auto objs = make_fcl_objects(models);
  std::vector<fcl::CollisionObjectd*> ptrs;
  for (std::size_t k = 0; k < objs.size(); ++k)
    if (objs[k]) ptrs.push_back(objs[k].get());
  fcl::DynamicAABBTreeCollisionManagerd manager;
  manager.registerObjects(ptrs);
  manager.setup();
  Bare bare{tol, tol * (1 + 1e-9)};
  manager.distance(&bare, bare_callback);
  double bare_wall = tb.wall(), bare_cpu = tb.cpu();
  std::printf("bare FCL pass (1 thread): %.3f s wall, %.3f s CPU (OBBRSS builds %.3f s wall, %.3f s CPU); "
              "%zu pairs visited, %zu within tol\n",
              bare_wall, bare_cpu, build_wall, build_cpu, bare.visited, bare.near);
  models.clear();
  objs.clear();

  for (int t : {1, threads}) {
    ContactSettings s;
    s.tolerance = tol;
    s.angle_tolerance_deg = a.settings.angle_tolerance_deg;
    s.threads = t;
    ContactStats st;
    Timer ts;
    ContactSet c = find_contacts(a, meshes, s, &st);
    double w = ts.wall(), cpu = ts.cpu();
    std::printf("stage find_contacts (%d thread%s): %.3f s wall, %.3f s CPU (broadphase %.3f, trees %.3f, pairs %.3f); "
                "%zu candidates, %zu near, %zu contact pairs, %zu interferences, %zu triangle pairs\n",
                t, t > 1 ? "s" : "", w, cpu, st.seconds_broadphase, st.seconds_trees, st.seconds_pairs,
                st.candidate_pairs, st.near_pairs, c.pairs.size(), c.interferences.size(), st.triangle_pairs);
    std::printf("ratio stage/bare: %.2f wall, %.2f CPU\n", w / bare_wall, cpu / bare_cpu);
    if (t == threads) break;
  }
  return 0;
}
