// The extended check on surfaces (see open_sweeps.h; paper, 6): the replay's prism sweep for every pair with an
// open part, after the projection sweep, so that the search never plans a step that its replay rejects.
#include "pipeline/open_sweeps.h"

#include "geom/inside.h"
#include "geom/replay.h"

#include <algorithm>

namespace asmplan {

OpenSweeps::OpenSweeps(const std::vector<Mesh>& meshes, double tol, std::set<std::pair<int, int>> skip)
    : meshes_(meshes), tol_(tol), skip_(std::move(skip)), open_(meshes.size(), 0), boxes_(meshes.size()) {
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    boxes_[k] = bounds(meshes[k]);
    open_[k] = !meshes[k].triangles.empty() && !closed_and_outward(meshes[k]);
    if (open_[k]) any_ = true;
  }
  if (!any_) return;
  replay_ = std::make_unique<Replayer>(meshes_, tol_);
  for (const auto& [a, b] : skip_) replay_->allow(a, b);
}

OpenSweeps::~OpenSweeps() = default;

bool OpenSweeps::tested(int i, int j) const {
  return i != j && (open_[i] || open_[j]) && !skip_.count({std::min(i, j), std::max(i, j)});
}

std::vector<int> OpenSweeps::more_hits(int i, const Vec3& d, const std::vector<int>& found) {
  std::vector<int> out;
  if (!any_) return out;
  for (int j = 0; j < static_cast<int>(meshes_.size()); ++j) {
    if (!tested(i, j) || std::binary_search(found.begin(), found.end(), j)) continue;
    if (!swept_boxes_overlap(boxes_[i], boxes_[j], d, tol_)) continue;
    ++tests_;
    if (replay_->removal(i, j, d).hit) out.push_back(j);
  }
  return out;
}

bool OpenSweeps::hit(int i, int j, const Vec3& d, double& distance, Vec3& at) {
  if (!any_ || !tested(i, j)) return false;
  ++tests_;
  ReplayHit h = replay_->removal(i, j, d);
  if (!h.hit) return false;
  distance = h.travel;
  at = h.at;
  return true;
}

void OpenSweeps::fit(int inserted, int host, const Vec3& direction) {
  if (!any_ || !(open_[inserted] || open_[host])) return;
  fits_.push_back({{inserted, host}, Vec3(-direction.normalized())});
  fits_.push_back({{host, inserted}, Vec3(direction.normalized())});
}

void OpenSweeps::drop_fits(int i, const Vec3& d, std::vector<int>& h) const {
  for (const auto& [pair, out] : fits_)
    if (pair.first == i && out.dot(d.normalized()) > 1 - 1e-9) h.erase(std::remove(h.begin(), h.end(), pair.second), h.end());
}

void use_open_sweeps(ndbg::ExtendedCheck& check, SweepIndex& index, OpenSweeps& open) {
  if (!open.any()) return;
  check.hits = [&index, &open](int i, const Vec3& d) {
    std::vector<int> h = index.hits(i, d);
    if (index.timed_out()) return h;   // incomplete anyway: the search sees the deadline
    std::vector<int> more = open.more_hits(i, d, h);
    h.insert(h.end(), more.begin(), more.end());
    std::sort(h.begin(), h.end());
    open.drop_fits(i, d, h);
    return h;
  };
  check.detail = [&index, &open](int i, int j, const Vec3& d, double& dist, Vec3& at) {
    std::vector<int> one = {j};
    open.drop_fits(i, d, one);
    if (one.empty()) return false;
    SweepHit h = index.hit(i, j, d);
    if (h.hit) {
      dist = h.distance;
      at = h.at;
      return true;
    }
    return open.hit(i, j, d, dist, at);
  };
}

}  // namespace asmplan
