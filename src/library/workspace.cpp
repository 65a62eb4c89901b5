// The reachable workspace of an arm, sampled by forward kinematics, and its reach as the
// datasheet measures it.
#include <algorithm>
#include <cmath>
#include <random>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/library.hpp"

namespace klimt::library {
namespace {

struct Measure {
  FrameId point;
  int centre_body = -1;  ///< -1: the first joint's axis line
  Eigen::Vector3d o = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::UnitZ();  ///< axis line (world, at q0)
};

// The first movable joint's axis as a line in the world (its body's origin lies on it, and a
// joint's motion keeps its own axis, so the pose at the initial values gives the line).
void first_axis(const Model& m, Data& d, Measure& out) {
  for (const JointInfo& j : m.joints) {
    if (!is_scalar(j.type)) continue;
    const Eigen::Isometry3d& X = d.X_WB[j.body];
    out.o = X.translation();
    out.a = (X.linear() * j.axis).normalized();
    // The line, not its direction, defines the distance; pointing it up keeps the side view upright
    // for makers whose axis 1 points down (KUKA).
    if (out.a.z() < 0) out.a = -out.a;
    return;
  }
  throw Error(m.source + ": the workspace needs a movable joint");
}

double distance(const Measure& me, const Data& d, const Eigen::Vector3d& p) {
  if (me.centre_body >= 0) return (p - d.X_WB[me.centre_body].translation()).norm();
  const Eigen::Vector3d v = p - me.o;
  return (v - v.dot(me.a) * me.a).norm();
}

}  // namespace

Workspace sample_workspace(const Model& m, const Datasheet& sheet, int samples, unsigned seed) {
  Workspace w;
  Data d(m);
  fk(m, d, m.q_initial);
  Measure me;
  first_axis(m, d, me);
  w.point = sheet.reach_point;
  if (w.point.empty())
    for (const FrameInfo& f : m.frames)
      if (f.kind == EndEffectorKind::RTCP) {
        w.point = f.name;
        break;
      }
  if (w.point.empty()) throw Error(m.source + ": workspace: no reach_point in the datasheet and no RTCP");
  me.point = require_frame(m, w.point, m.source + ": datasheet reach_point");
  w.from = sheet.reach_from.empty() ? "axis1" : sheet.reach_from;
  if (w.from != "axis1") {
    me.centre_body = require_body(m, w.from, m.source + ": datasheet reach_from");
    const Eigen::Vector3d v = d.X_WB[me.centre_body].translation() - me.o;
    w.centre_z = v.dot(me.a);
    w.centre_r = (v - v.dot(me.a) * me.a).norm();
  }

  // Sample ranges: the joint limits, +-pi where a joint has none.
  std::vector<int> coord;
  std::vector<double> lo, hi;
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.nq != 1) continue;
    coord.push_back(j.iq);
    lo.push_back(std::isfinite(j.lower) ? j.lower : -M_PI);
    hi.push_back(std::isfinite(j.upper) ? j.upper : M_PI);
  }
  std::mt19937 rng(seed);
  Eigen::VectorXd q = m.q_initial;
  // Evaluates q; NaN where the configuration is outside the mechanism's range (a closed chain
  // whose dependent joints have no real solution there).
  auto reach_at = [&](const Eigen::VectorXd& x, Eigen::Vector3d* p_out) {
    fk(m, d, x);
    const Eigen::Vector3d p = frame_pose(d, me.point).translation();
    if (!p.allFinite()) return std::nan("");
    if (p_out) *p_out = p;
    return distance(me, d, p);
  };
  std::vector<std::pair<double, Eigen::VectorXd>> best;
  const std::size_t keep = 16;
  for (int s = 0; s < samples; ++s) {
    for (std::size_t k = 0; k < coord.size(); ++k) q[coord[k]] = std::uniform_real_distribution<double>(lo[k], hi[k])(rng);
    Eigen::Vector3d p;
    const double r = reach_at(q, &p);
    if (!std::isfinite(r)) continue;
    w.points.push_back(p);
    const Eigen::Vector3d v = p - me.o;
    w.z.push_back(v.dot(me.a));
    w.r.push_back((v - v.dot(me.a) * me.a).norm());
    if (best.size() < keep || r > best.back().first) {
      best.emplace_back(r, q);
      std::sort(best.begin(), best.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
      if (best.size() > keep) best.pop_back();
    }
  }
  if (w.points.empty()) throw Error(m.source + ": workspace: no sampled configuration gave a finite position");
  // Local search from the best samples: coordinate steps inside the limits, halved when none helps.
  for (auto& [r_best, x] : best) {
    for (double h = 0.2; h > 1e-6; h *= 0.5) {
      bool improved = true;
      while (improved) {
        improved = false;
        for (std::size_t k = 0; k < coord.size(); ++k)
          for (double sign : {1.0, -1.0}) {
            Eigen::VectorXd y = x;
            y[coord[k]] = std::clamp(y[coord[k]] + sign * h, lo[k], hi[k]);
            const double r = reach_at(y, nullptr);
            if (std::isfinite(r) && r > r_best + 1e-12) {
              r_best = r;
              x = y;
              improved = true;
            }
          }
      }
    }
    w.reach = std::max(w.reach, r_best);
  }
  const auto [zmin, zmax] = std::minmax_element(w.z.begin(), w.z.end());
  w.z_min = *zmin;
  w.z_max = *zmax;
  fk(m, d, m.q_initial);
  return w;
}

}  // namespace klimt::library
