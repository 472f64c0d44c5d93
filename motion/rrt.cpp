// The general path search (see motion.h; paper, 6: the randomized planner for parts no simple motion
// removes): OMPL's RRT-Connect in SE(3) with legs checked by sweep_leg, seeded samplers, a goal outside
// the staying box, and OMPL's PathSimplifier.
#include "motion/scene.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace asmplan {
namespace motion::detail {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

Pose pose_of(const ob::State* s) {
  const auto* q = s->as<ob::SE3StateSpace::StateType>();
  Pose p;
  p.translation = Vec3(q->getX(), q->getY(), q->getZ());
  const auto& r = q->rotation();
  p.rotation = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized();
  return p;
}

void set_state(ob::State* s, const Pose& p) {
  auto* q = s->as<ob::SE3StateSpace::StateType>();
  q->setXYZ(p.translation.x(), p.translation.y(), p.translation.z());
  q->rotation().w = p.rotation.w();
  q->rotation().x = p.rotation.x();
  q->rotation().y = p.rotation.y();
  q->rotation().z = p.rotation.z();
}

// Legs checked by sweep_leg (the same check as path_collisions).
class LegValidator : public ob::MotionValidator {
 public:
  LegValidator(const ob::SpaceInformationPtr& si, const Pairs& P, double h) : ob::MotionValidator(si), P_(P), h_(h) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    bool ok = sweep_leg(P_, pose_of(a), pose_of(b), h_, false, nullptr) > 1;
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last) const override {
    double f = sweep_leg(P_, pose_of(a), pose_of(b), h_, false, nullptr);
    if (f > 1) return ++valid_, true;
    ++invalid_;
    // Back off by a step (or to the start) from the first collision.
    Pose pa = pose_of(a), pb = pose_of(b);
    double L = (pb.translation - pa.translation).norm() + turn_between(pa.rotation, pb.rotation) * P_.reach;
    double back = std::max(0.0, f - (L > 0 ? 2 * h_ / L : 1.0));
    if (last.first) si_->getStateSpace()->interpolate(a, b, back, last.first);
    last.second = back;
    return false;
  }

 private:
  const Pairs& P_;
  double h_;
};

// States of the SE(3) space (translation uniform in its bounds, rotations biased to the assembled
// orientation, below) from a seed of the query's own, so that a query's answer does not depend on the
// queries before it.
class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::StateSampler(space) { rng_.setLocalSeed(seed); }
  void sampleUniform(ob::State* s) override {
    auto* q = s->as<ob::SE3StateSpace::StateType>();
    const auto& b = space_->as<ob::SE3StateSpace>()->getBounds();
    q->setXYZ(rng_.uniformReal(b.low[0], b.high[0]), rng_.uniformReal(b.low[1], b.high[1]),
              rng_.uniformReal(b.low[2], b.high[2]));
    // Rotations: half the samples unturned, a third of the rest within 30 degrees of the assembled
    // orientation, the others uniform: parts mostly leave without much turning, and turned samples cost
    // far more (legs that turn are sampled at tol/2 of their farthest point's travel).
    double v[4] = {0, 0, 0, 1};   // x, y, z, w
    double pick = rng_.uniform01();
    if (pick >= 0.5 && pick < 0.67) {
      Vec3 axis(rng_.gaussian01(), rng_.gaussian01(), rng_.gaussian01());
      double angle = rng_.uniformReal(-M_PI / 6, M_PI / 6);
      Eigen::Quaterniond r(Eigen::AngleAxisd(angle, axis.norm() > 1e-9 ? Vec3(axis.normalized()) : Vec3::UnitZ()));
      v[0] = r.x(), v[1] = r.y(), v[2] = r.z(), v[3] = r.w();
    } else if (pick >= 0.67) {
      rng_.quaternion(v);
    }
    q->rotation().x = v[0];
    q->rotation().y = v[1];
    q->rotation().z = v[2];
    q->rotation().w = v[3];
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double distance) override {
    sampleUniform(s);
    space_->interpolate(near, s, std::min(1.0, distance / std::max(space_->distance(near, s), 1e-12)), s);
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double stdDev) override { sampleUniformNear(s, mean, stdDev); }
};

// The goal: the moving parts' bounding sphere outside the staying parts' box (then free to infinity).
// Goal states are sampled on a sphere around that box, with random rotations, from a fixed seed.
class OutsideBox : public ob::GoalSampleableRegion {
 public:
  OutsideBox(const ob::SpaceInformationPtr& si, const Pairs& P, double tol)
      : ob::GoalSampleableRegion(si), P_(P), tol_(tol), rng_(7) {
    setThreshold(0.0);
  }
  double distanceGoal(const ob::State* s) const override {
    Pose p = pose_of(s);
    Vec3 c = p.rotation * P_.move_box.center() + p.translation;
    return std::max(0.0, 0.5 * P_.move_box.diagonal() - point_box_distance(c, P_.stay_box));
  }
  void sampleGoal(ob::State* s) const override {
    std::normal_distribution<double> g(0, 1);
    Vec3 u(g(rng_), g(rng_), g(rng_));
    if (!(u.norm() > 1e-9)) u = Vec3::UnitZ();
    Eigen::Quaterniond q(g(rng_), g(rng_), g(rng_), g(rng_));
    q.normalize();
    Pose p;
    p.rotation = q;
    Vec3 c = P_.stay_box.center() +
             u.normalized() * (0.5 * P_.stay_box.diagonal() + 0.5 * P_.move_box.diagonal() + 2 * tol_);
    p.translation = c - q * P_.move_box.center();
    set_state(s, p);
  }
  unsigned int maxSampleCount() const override { return 1u << 30; }

 private:
  const Pairs& P_;
  double tol_;
  mutable std::mt19937 rng_;
};

}  // namespace

// RRT-Connect in SE(3) from the identity to OutsideBox, within the deadline; the removal path (identity
// first) when solved, shortened by OMPL's PathSimplifier (vertex reduction and shortcuts, a fixed number
// of attempts so that the result does not depend on the clock).
bool rrt_connect(const Pairs& P, double tol, Clock::time_point deadline, std::vector<Pose>& out, long& states) {
  auto space = std::make_shared<ob::SE3StateSpace>();
  double rho = 0.5 * P.move_box.diagonal();
  Vec3 c = P.move_box.center();
  double m = 2 * rho + c.norm() + 4 * tol;
  ob::RealVectorBounds b(3);
  for (int i = 0; i < 3; ++i) {
    b.setLow(i, P.stay_box.min[i] - m);
    b.setHigh(i, P.stay_box.max[i] + m);
  }
  space->setBounds(b);
  space->setStateSamplerAllocator([](const ob::StateSpace* sp) { return std::make_shared<SeededSampler>(sp, 12); });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&P](const ob::State* s) { return P.pose_free(pose_of(s)); });
  si->setMotionValidator(std::make_shared<LegValidator>(si, P, 0.5 * tol));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<ob::SE3StateSpace> start(space);
  set_state(start.get(), Pose{});
  pdef->addStartState(start);
  pdef->setGoal(std::make_shared<OutsideBox>(si, P, tol));
  auto planner = std::make_shared<og::RRTConnect>(si);
  // Short extensions: a leg must be free as a whole (RRT-Connect keeps no partial leg), and in a channel
  // OMPL's default (a fifth of the space's extent) almost never is.
  planner->setRange(std::max(0.05 * (P.stay_box.diagonal() + P.move_box.diagonal()), 20 * tol));
  planner->setProblemDefinition(pdef);
  planner->setup();
  ob::PlannerStatus st = planner->solve(ob::PlannerTerminationCondition([deadline] { return Clock::now() > deadline; }));
  ob::PlannerData data(si);
  planner->getPlannerData(data);
  states = static_cast<long>(data.numVertices());
  if (st != ob::PlannerStatus::EXACT_SOLUTION) return false;
  auto& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  og::PathSimplifier simplify(si, pdef->getGoal());
  simplify.reduceVertices(path, 0, 0, 0.33);
  simplify.shortcutPath(path, 40, 10, 0.33, 0.01);
  simplify.reduceVertices(path, 0, 0, 0.33);
  out.clear();
  for (std::size_t k = 0; k < path.getStateCount(); ++k) out.push_back(pose_of(path.getState(k)));
  out.front() = Pose{};
  return true;
}

}  // namespace motion::detail
}  // namespace asmplan
