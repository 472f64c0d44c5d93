// Near pairs of parts by their bounding boxes (paper, 4.3): the broadphase of the contacts stage, an FCL
// dynamic AABB tree over one box per part.
#pragma once
#include "core/geometry.h"

#include <utility>
#include <vector>

namespace asmplan {

// Pairs (i < j, sorted) whose bounding boxes are within tol: FCL's dynamic AABB tree broadphase, distance
// query, with the callback pinning the running distance to tol so that every such pair is visited.
std::vector<std::pair<int, int>> broadphase_near_pairs(const std::vector<Aabb>& boxes, double tol);

}  // namespace asmplan
