// Small helpers on the poses of core/plan.h (issue 12; paper, 5 and 6: motions beyond one translation),
// shared by the plan stage's motion search (ndbg/motions.cpp) and the path queries (motion/).
#pragma once
#include "core/geometry.h"
#include "core/plan.h"

#include <vector>

namespace asmplan {

// Pose p moved by t.
Pose shifted(Pose p, const Vec3& t);

// The angle (radians) of the turn from rotation a to rotation b.
double turn_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// How far along the unit u the moving box `moving` (at pose `at`) travels until its bounding sphere is
// clear of the box `staying`, plus `radius_share` of that sphere's radius and `margin` (mm); `unknown`
// when either box is empty. (The plan stage and the path queries add different margins.)
double escape(const Aabb& moving, const Pose& at, const Aabb& staying, const Vec3& u, double radius_share,
              double margin, double unknown);

// Length of the path's translation (mm, sum over legs) and its total turn (radians, sum over legs).
double path_length(const std::vector<Pose>& path);
double path_turn(const std::vector<Pose>& path);

}  // namespace asmplan
