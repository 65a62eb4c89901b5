// klimt-compare: klimt side by side with Orocos KDL on the same chains, configurations and targets.
//
//   klimt-compare [--json] [--samples N] [--robot NAME]
//
// Robots: ur5 (base -> tool0), panda (panda_link0 -> panda_link8), iiwa (lbr_iiwa_link_0 ->
// lbr_iiwa_link_7), puma560 (klimt YAML, written as URDF by klimt::write_urdf and read by
// kdl_parser; world -> tool0). Before anything is timed, klimt's pose (and Jacobian) of the tip
// relative to the chain root must equal KDL's to 1e-9 on every test configuration; the program
// stops otherwise, since a comparison of different chains is worthless.
//
// Metrics (see bench/README.md for exactly what each side computes):
//   fk             klimt::fk (every body and end effector of the arm's chain) vs
//                  KDL::ChainFkSolverPos_recursive::JntToCart(q, Frame&) (the tip only) — the peer figure
//   fk_all_frames  the same klimt::fk vs JntToCart(q, std::vector<Frame>&) (every segment of the chain)
//   jacobian       klimt::fk + klimt::jacobian(tip, World) vs KDL::ChainJntToJacSolver::JntToJac
//                  (which runs its own FK internally, hence klimt's fk is timed with its Jacobian)
//   rnea           klimt::rnea vs KDL::ChainIdSolver_RNE::CartToJnt (no external wrenches)
//   mass_matrix    klimt::crba vs KDL::ChainDynParam::JntToMass
//   forward_dynamics klimt::forward_dynamics (crba + Cholesky) vs KDL::ChainFdSolver_RNE
//   ik             klimt::IkSolver (ik-bench protocol) vs KDL ChainIkSolverPos_LMA and
//                  ChainIkSolverPos_NR_JL on the same targets and seeds
//   step, sim_ptp  the Panda in klimt's simulation vs bare Bullet and MuJoCo (compare_sim.cpp)
//
// Every peer is checked before it is timed (the dynamics rows agree to 1e-9 relative on 200
// configurations, the simulation rows as compare_sim.cpp says); stdout holds only the table or,
// with --json, only the JSON (the peers' own messages go to stderr).
//
// Timing: std::chrono::steady_clock; fk and jacobian are the median over 7 batches of N calls
// (N sized so that one batch takes about 20 ms), klimt and KDL batches interleaved (their order
// alternates) so that machine noise hits both. Each IK solve is timed on its own, the order of
// the three solvers rotating from sample to sample.
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/config.h>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "compare_sim.hpp"
#include "klimt/error.hpp"
#include "klimt/ik.hpp"
#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// Keeps a value alive without costing more than a register move (as benchmark::DoNotOptimize).
template <class T>
inline void escape(const T& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "klimt-compare: %s\n", message.c_str());
  std::exit(2);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---------------------------------------------------------------------------------------------
// One robot, both libraries.

struct RobotSpec {
  std::string name;
  std::string path;  // the file klimt loads
  std::string root, tip;
  bool yaml;  // klimt YAML: KDL reads klimt::write_urdf's output
};

struct ChainJoint {
  std::string name;   // URDF joint name
  int iq = -1;        // klimt independent coordinate
  int iv = -1;        // klimt independent velocity (Jacobian column)
  double lower = -M_PI, upper = M_PI;  // sampling range (continuous: +-pi)
  double limit_lo = -INFINITY, limit_hi = INFINITY;  // the URDF's limits
  bool revolute = true;  // revolute or continuous (angles may be wrapped by 2 pi)
};

struct Robot {
  RobotSpec spec;
  klimt::Model model;
  std::string urdf;  // what KDL read
  KDL::Chain chain;
  std::vector<ChainJoint> joints;  // in KDL's order
  klimt::FrameId root, tip;        // root invalid: the URDF root link, klimt's world
  Eigen::VectorXd mid;             // klimt seed (mid-range of every independent coordinate)
  KDL::JntArray mid_kdl;
};

Eigen::Isometry3d to_eigen(const KDL::Frame& F) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = F.M(r, c);
    X.translation()[r] = F.p[r];
  }
  return X;
}

Robot load(const RobotSpec& spec) {
  Robot R{spec, klimt::Model{}, {}, {}, {}, {}, {}, {}, {}};
  klimt::Chain chain;
  try {
    chain = klimt::load_robot(spec.path);
    // The same chain as KDL's: theorem 4's simple open chains from the base to the tip and to
    // the root, joined (the Panda's hand and fingers are not part of the arm's chain).
    klimt::Chain arm = klimt::simple_open_chain(chain, spec.tip);
    if (chain.find_link(spec.root)) arm = klimt::junction(arm, klimt::simple_open_chain(chain, spec.root));
    R.model = klimt::compile(arm);
    // KDL's chains are rigid bodies only: the URDF's joint damping (the Panda's) would be work
    // the peer does not do.
    for (klimt::JointInfo& j : R.model.joints) j.damping = j.friction = j.armature = 0;
    R.urdf = spec.yaml ? klimt::write_urdf(chain) : read_text(spec.path);
  } catch (const std::exception& e) {
    fail(spec.name + ": " + e.what());
  }
  const klimt::Model& m = R.model;

  KDL::Tree tree;
  if (!kdl_parser::treeFromString(R.urdf, tree)) fail(spec.name + ": kdl_parser cannot read " + spec.path);
  if (!tree.getChain(spec.root, spec.tip, R.chain))
    fail(spec.name + ": KDL has no chain " + spec.root + " -> " + spec.tip);

  // Limits straight from the URDF (urdfdom), not from klimt's reading of it.
  const urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(R.urdf);
  if (!urdf_model) fail(spec.name + ": urdfdom cannot parse the URDF");

  klimt::IkSolver solver(m);  // for the coordinate limits klimt's IK uses
  R.mid = m.q_initial;
  for (int ji : m.independent) {
    const klimt::JointInfo& j = m.joints[ji];
    if (j.nq != 1) continue;
    const double lo = std::isfinite(solver.lower()[j.iq]) ? solver.lower()[j.iq] : -M_PI;
    const double hi = std::isfinite(solver.upper()[j.iq]) ? solver.upper()[j.iq] : M_PI;
    R.mid[j.iq] = 0.5 * (lo + hi);
  }

  for (const KDL::Segment& seg : R.chain.segments) {
    const KDL::Joint& kj = seg.getJoint();
    if (kj.getType() == KDL::Joint::Fixed) continue;  // KDL::Joint::None
    ChainJoint cj;
    cj.name = kj.getName();
    // The segment is named after the URDF child link: find klimt's body of that link.
    const int b = m.body_index(seg.getName());
    if (b < 0 || m.bodies[b].joint < 0) fail(spec.name + ": klimt has no moving body '" + seg.getName() + "'");
    const klimt::JointInfo& j = m.joints[m.bodies[b].joint];
    if (j.iq < 0) fail(spec.name + ": joint " + cj.name + " is dependent in klimt but driven in KDL");
    cj.iq = j.iq;
    cj.iv = j.iv;
    const urdf::JointConstSharedPtr uj = urdf_model->getJoint(cj.name);
    if (!uj) fail(spec.name + ": no URDF joint '" + cj.name + "'");
    cj.revolute = uj->type == urdf::Joint::REVOLUTE || uj->type == urdf::Joint::CONTINUOUS;
    if (uj->type != urdf::Joint::CONTINUOUS && uj->limits) {
      cj.limit_lo = cj.lower = uj->limits->lower;
      cj.limit_hi = cj.upper = uj->limits->upper;
    }
    // klimt's IK must search the same box, or the comparison is unfair one way or the other.
    const double klo = solver.lower()[j.iq], khi = solver.upper()[j.iq];
    const bool same = (std::isinf(klo) && std::isinf(cj.limit_lo)) || std::abs(klo - cj.limit_lo) < 1e-12;
    const bool same_hi = (std::isinf(khi) && std::isinf(cj.limit_hi)) || std::abs(khi - cj.limit_hi) < 1e-12;
    if (!same || !same_hi)
      fail(spec.name + ": joint " + cj.name + ": klimt's limits differ from the URDF's");
    R.joints.push_back(cj);
  }
  if (static_cast<int>(R.joints.size()) != static_cast<int>(R.chain.getNrOfJoints()))
    fail(spec.name + ": joint count mismatch");

  R.tip = klimt::find_frame(m, spec.tip);
  if (!R.tip.valid()) fail(spec.name + ": klimt has no frame '" + spec.tip + "'");
  R.root = klimt::find_frame(m, spec.root);
  if (!R.root.valid() && spec.root != urdf_model->getRoot()->name)
    fail(spec.name + ": klimt has no frame '" + spec.root + "'");

  R.mid_kdl = KDL::JntArray(R.chain.getNrOfJoints());
  for (size_t k = 0; k < R.joints.size(); ++k) R.mid_kdl(k) = R.mid[R.joints[k].iq];
  return R;
}

// A random configuration inside the limits, as klimt coordinates and as a KDL JntArray.
void random_configuration(const Robot& R, std::mt19937_64& rng, Eigen::VectorXd& q, KDL::JntArray& qk) {
  q = R.mid;
  qk = KDL::JntArray(R.chain.getNrOfJoints());
  for (size_t k = 0; k < R.joints.size(); ++k) {
    const double v = std::uniform_real_distribution<double>(R.joints[k].lower, R.joints[k].upper)(rng);
    q[R.joints[k].iq] = v;
    qk(k) = v;
  }
}

Eigen::Isometry3d klimt_tip_in_root(const Robot& R, const klimt::Data& d) {
  const Eigen::Isometry3d& X_WT = klimt::frame_pose(d, R.tip);
  if (!R.root.valid()) return X_WT;
  return klimt::frame_pose(d, R.root).inverse() * X_WT;
}

double max_abs_diff(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return std::max((A.linear() - B.linear()).cwiseAbs().maxCoeff(),
                  (A.translation() - B.translation()).cwiseAbs().maxCoeff());
}

// klimt's tip pose and Jacobian against KDL's, on `configs`: abort on any difference > 1e-9.
void verify(const Robot& R, const std::vector<Eigen::VectorXd>& qs, const std::vector<KDL::JntArray>& qks) {
  const klimt::Model& m = R.model;
  klimt::Data d(m);
  KDL::ChainFkSolverPos_recursive fk(R.chain);
  KDL::ChainJntToJacSolver jac(R.chain);
  KDL::Frame F;
  std::vector<KDL::Frame> frames(R.chain.getNrOfSegments());
  KDL::Jacobian Jk(R.chain.getNrOfJoints());
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv);
  double worst_pose = 0, worst_jac = 0;
  for (size_t s = 0; s < qs.size(); ++s) {
    klimt::fk(m, d, qs[s]);
    if (fk.JntToCart(qks[s], F) < 0) fail(R.spec.name + ": KDL JntToCart failed");
    if (fk.JntToCart(qks[s], frames) < 0) fail(R.spec.name + ": KDL JntToCart (all segments) failed");
    const Eigen::Isometry3d X = klimt_tip_in_root(R, d);
    const double e = std::max(max_abs_diff(X, to_eigen(F)), max_abs_diff(to_eigen(frames.back()), to_eigen(F)));
    worst_pose = std::max(worst_pose, e);
    // Jacobian: klimt's is in world axes, KDL's in the chain root's; both about the tip origin.
    klimt::jacobian(m, d, R.tip, klimt::Expressed::World, J);
    if (jac.JntToJac(qks[s], Jk) < 0) fail(R.spec.name + ": KDL JntToJac failed");
    const Eigen::Matrix3d R_RW =
        R.root.valid() ? Eigen::Matrix3d(klimt::frame_pose(d, R.root).linear().transpose()) : Eigen::Matrix3d::Identity();
    std::vector<bool> in_chain(m.nv, false);
    for (size_t k = 0; k < R.joints.size(); ++k) {
      const int c = R.joints[k].iv;
      in_chain[c] = true;
      Eigen::Matrix<double, 6, 1> col;
      col.head<3>() = R_RW * J.col(c).head<3>();
      col.tail<3>() = R_RW * J.col(c).tail<3>();
      for (int r = 0; r < 6; ++r) worst_jac = std::max(worst_jac, std::abs(col[r] - Jk(r, k)));
    }
    for (int c = 0; c < m.nv; ++c)  // coordinates outside the chain (Panda's finger) do not move the tip
      if (!in_chain[c]) worst_jac = std::max(worst_jac, J.col(c).cwiseAbs().maxCoeff());
  }
  if (worst_pose > 1e-9 || worst_jac > 1e-9) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s: klimt and KDL disagree (tip pose %.3g, Jacobian %.3g > 1e-9): not the same chain",
                  R.spec.name.c_str(), worst_pose, worst_jac);
    fail(buf);
  }
}

// klimt's inverse dynamics, mass matrix and forward dynamics against KDL's, on `qs` (their
// neighbours as velocities and accelerations, as the timed loops use them): abort on a relative
// difference above 1e-9.
void verify_dynamics(const Robot& R, const std::vector<Eigen::VectorXd>& qs, const std::vector<KDL::JntArray>& qks) {
  const klimt::Model& m = R.model;
  klimt::Data d(m);
  const KDL::Vector g(klimt::kGravity.x(), klimt::kGravity.y(), klimt::kGravity.z());
  KDL::ChainIdSolver_RNE id(R.chain, g);
  KDL::ChainDynParam dyn(R.chain, g);
  KDL::ChainFdSolver_RNE fd(R.chain, g);
  const unsigned n = R.chain.getNrOfJoints();
  const KDL::Wrenches no_wrenches(R.chain.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray ktau(n), kacc(n);
  KDL::JntSpaceInertiaMatrix kM(n);
  Eigen::VectorXd tau(m.nv), acc(m.nv);
  Eigen::MatrixXd M(m.nv, m.nv);
  double worst_tau = 0, worst_M = 0, worst_acc = 0;
  const size_t count = qs.size();
  for (size_t s = 0; s < count; ++s) {
    const Eigen::VectorXd &q = qs[s], &v = qs[(s + 1) % count], &a = qs[(s + 2) % count];
    klimt::rnea(m, d, q, v, a, tau);
    if (id.CartToJnt(qks[s], qks[(s + 1) % count], qks[(s + 2) % count], no_wrenches, ktau) < 0)
      fail(R.spec.name + ": KDL ChainIdSolver_RNE failed");
    klimt::crba(m, d, q, M);
    if (dyn.JntToMass(qks[s], kM) < 0) fail(R.spec.name + ": KDL JntToMass failed");
    klimt::forward_dynamics(m, d, q, v, a, acc);  // a as the torques
    if (fd.CartToJnt(qks[s], qks[(s + 1) % count], qks[(s + 2) % count], no_wrenches, kacc) < 0)
      fail(R.spec.name + ": KDL ChainFdSolver_RNE failed");
    const double scale_tau = std::max(1.0, tau.cwiseAbs().maxCoeff()), scale_M = M.cwiseAbs().maxCoeff(),
                 scale_acc = std::max(1.0, acc.cwiseAbs().maxCoeff());
    for (unsigned r = 0; r < n; ++r) {
      const int ir = R.joints[r].iv;
      worst_tau = std::max(worst_tau, std::abs(tau[ir] - ktau(r)) / scale_tau);
      worst_acc = std::max(worst_acc, std::abs(acc[ir] - kacc(r)) / scale_acc);
      for (unsigned c = 0; c < n; ++c) worst_M = std::max(worst_M, std::abs(M(ir, R.joints[c].iv) - kM(r, c)) / scale_M);
    }
  }
  if (worst_tau > 1e-9 || worst_M > 1e-9 || worst_acc > 1e-9) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s: klimt and KDL dynamics disagree (rnea %.3g, mass matrix %.3g, forward dynamics %.3g > 1e-9)",
                  R.spec.name.c_str(), worst_tau, worst_M, worst_acc);
    fail(buf);
  }
}

// ---------------------------------------------------------------------------------------------
// Timing of the cheap calls: median over 7 interleaved batches.

struct Pair {
  double klimt_ns, peer_ns;
};

constexpr int kBatches = 7;
constexpr double kBatchSeconds = 0.020;

template <class F>
double batch_ns(F& f, long n) {
  const auto t0 = Clock::now();
  for (long i = 0; i < n; ++i) f(i);
  return seconds_since(t0) * 1e9 / static_cast<double>(n);
}

template <class F>
long batch_size(F& f) {
  batch_ns(f, 1000);  // warm up
  const double ns = batch_ns(f, 2000);
  return std::max(1000L, static_cast<long>(kBatchSeconds * 1e9 / std::max(ns, 1.0)));
}

template <class FA, class FB>
Pair interleaved(FA& a, FB& b) {
  const long na = batch_size(a), nb = batch_size(b);
  std::vector<double> ta, tb;
  for (int r = 0; r < kBatches; ++r) {
    if (r % 2 == 0) {
      ta.push_back(batch_ns(a, na));
      tb.push_back(batch_ns(b, nb));
    } else {
      tb.push_back(batch_ns(b, nb));
      ta.push_back(batch_ns(a, na));
    }
  }
  return {median(ta), median(tb)};
}

// ---------------------------------------------------------------------------------------------
// IK.

struct IkStats {
  std::string solver;
  int maxiter = 0;  // KDL only
  int solved = 0;
  int claimed = 0;         // the solver's own success flag / return code
  int wrapped = 0;         // answers brought into the limits by +-2 pi (LMA ignores limits)
  int over_budget = 0;     // solves that took longer than 5 ms
  int outside_limits = 0;  // rejected: a joint outside its limits (after wrapping)
  int inaccurate = 0;      // rejected: inside the limits, but further than 1e-5 from the target
  std::vector<double> us;  // per solve, every sample
  std::vector<double> us_solved;  // accepted solves only
};

// Brings revolute angles into the limits by whole turns where that is possible (the pose is the
// same); returns whether anything changed.
bool wrap_into_limits(const Robot& R, KDL::JntArray& q) {
  bool changed = false;
  for (size_t k = 0; k < R.joints.size(); ++k) {
    const ChainJoint& j = R.joints[k];
    if (!j.revolute) continue;
    double v = q(k);
    if (v < j.limit_lo && std::isfinite(j.limit_lo)) v += 2 * M_PI * std::ceil((j.limit_lo - v) / (2 * M_PI));
    if (v > j.limit_hi && std::isfinite(j.limit_hi)) v -= 2 * M_PI * std::ceil((v - j.limit_hi) / (2 * M_PI));
    if (v != q(k) && v >= j.limit_lo && v <= j.limit_hi) {
      q(k) = v;
      changed = true;
    }
  }
  return changed;
}

// The one acceptance test for every solver: KDL's own FK of the answer within 1e-5 m and 1e-5 rad
// of the target, every joint inside the URDF limits.
enum class Verdict { Solved, OutsideLimits, Inaccurate };

Verdict accept(const Robot& R, KDL::ChainFkSolverPos_recursive& fk, const KDL::JntArray& q, const KDL::Frame& target) {
  for (size_t k = 0; k < R.joints.size(); ++k)
    if (!(q(k) >= R.joints[k].limit_lo - 1e-12 && q(k) <= R.joints[k].limit_hi + 1e-12)) return Verdict::OutsideLimits;
  KDL::Frame F;
  if (fk.JntToCart(q, F) < 0) return Verdict::Inaccurate;
  const KDL::Twist e = KDL::diff(F, target);
  return e.vel.Norm() <= 1e-5 && e.rot.Norm() <= 1e-5 ? Verdict::Solved : Verdict::Inaccurate;
}

constexpr double kBudget = 0.005;  // s
constexpr double kTol = 1e-5;

// Mean time of one KDL iteration on calibration targets (other configurations than the measured
// ones), for maxiter = budget / that.
double lma_iteration_us(const Robot& R, std::mt19937_64& rng) {
  Eigen::Matrix<double, 6, 1> L = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lma(R.chain, L, kTol, 500);
  KDL::ChainFkSolverPos_recursive fk(R.chain);
  Eigen::VectorXd q;
  KDL::JntArray qk, out(R.chain.getNrOfJoints());
  KDL::Frame target;
  double us = 0;
  long iterations = 0;
  for (int s = 0; s < 100; ++s) {
    random_configuration(R, rng, q, qk);
    fk.JntToCart(qk, target);
    const auto t0 = Clock::now();
    lma.CartToJnt(R.mid_kdl, target, out);
    us += seconds_since(t0) * 1e6;
    iterations += std::max(1, lma.lastNrOfIter);
  }
  return us / static_cast<double>(iterations);
}

// Counts NR_JL's iterations (one FK per iteration) during calibration.
class CountingFk : public KDL::ChainFkSolverPos {
 public:
  explicit CountingFk(const KDL::Chain& chain) : fk_(chain) {}
  int JntToCart(const KDL::JntArray& q, KDL::Frame& p, int segment = -1) override {
    ++calls;
    return fk_.JntToCart(q, p, segment);
  }
  int JntToCart(const KDL::JntArray& q, std::vector<KDL::Frame>& p, int segment = -1) override {
    ++calls;
    return fk_.JntToCart(q, p, segment);
  }
  void updateInternalDataStructures() override { fk_.updateInternalDataStructures(); }
  long calls = 0;

 private:
  KDL::ChainFkSolverPos_recursive fk_;
};

// maxiter for NR_JL. Its iterations cost more once it is stuck against a limit (the pseudo-
// inverse's SVD takes more sweeps), and those are the solves that run to maxiter. So: a first
// guess from the mean cost of an iteration, then three corrections so that 90% of the calibration
// solves that fail (run to maxiter) end within the 5 ms budget; the smaller of the last two
// estimates, since the machine's speed drifts.
int nrjl_maxiter(const Robot& R, const KDL::JntArray& lo, const KDL::JntArray& hi, std::mt19937_64& rng) {
  KDL::ChainFkSolverPos_recursive fk(R.chain);
  CountingFk counting(R.chain);
  KDL::ChainIkSolverVel_pinv vel(R.chain);
  std::vector<KDL::Frame> targets(60);
  Eigen::VectorXd q;
  KDL::JntArray qk, out(R.chain.getNrOfJoints());
  for (KDL::Frame& t : targets) {
    random_configuration(R, rng, q, qk);
    fk.JntToCart(qk, t);
  }
  int maxiter = 100, smallest = 1 << 30;
  for (int round = 0; round < 4; ++round) {
    KDL::ChainIkSolverPos_NR_JL nr(R.chain, lo, hi, counting, vel, static_cast<unsigned>(maxiter), kTol);
    std::vector<double> failing;
    double us_all = 0;
    counting.calls = 0;
    for (const KDL::Frame& t : targets) {
      const auto t0 = Clock::now();
      const int rc = nr.CartToJnt(R.mid_kdl, t, out);
      const double us = seconds_since(t0) * 1e6;
      us_all += us;
      if (rc < 0) failing.push_back(us);
    }
    double scale;
    if (round == 0 || failing.size() < 5) {
      scale = kBudget * 1e6 / (us_all / static_cast<double>(std::max(1L, counting.calls)) * maxiter);
    } else {
      std::sort(failing.begin(), failing.end());
      scale = kBudget * 1e6 / failing[static_cast<size_t>(0.9 * static_cast<double>(failing.size() - 1))];
    }
    maxiter = std::max(1, static_cast<int>(maxiter * scale));
    if (round >= 2) smallest = std::min(smallest, maxiter);  // the more cautious of the last two
  }
  return smallest;
}

std::vector<IkStats> run_ik(const Robot& R, int samples, unsigned seed) {
  const klimt::Model& m = R.model;
  klimt::Data d(m);
  klimt::IkSolver solver(m);
  klimt::IkOptions opt;  // the ik-bench protocol
  opt.tolerance_position = kTol;
  opt.tolerance_orientation = kTol;
  opt.time_budget = kBudget;

  const unsigned n = R.chain.getNrOfJoints();
  KDL::JntArray lo(n), hi(n);
  for (unsigned k = 0; k < n; ++k) {
    lo(k) = std::isfinite(R.joints[k].limit_lo) ? R.joints[k].limit_lo : -1e10;
    hi(k) = std::isfinite(R.joints[k].limit_hi) ? R.joints[k].limit_hi : 1e10;
  }
  std::mt19937_64 calib_rng(seed + 1000);
  const int lma_iter = std::max(1, static_cast<int>(kBudget * 1e6 / lma_iteration_us(R, calib_rng)));
  const int nr_iter = nrjl_maxiter(R, lo, hi, calib_rng);

  KDL::ChainFkSolverPos_recursive fk(R.chain), fk_check(R.chain), fk_nr(R.chain);
  const Eigen::Matrix<double, 6, 1> L = Eigen::Matrix<double, 6, 1>::Ones();
  KDL::ChainIkSolverPos_LMA lma(R.chain, L, kTol, lma_iter);
  KDL::ChainIkSolverVel_pinv vel(R.chain);
  KDL::ChainIkSolverPos_NR_JL nr(R.chain, lo, hi, fk_nr, vel, static_cast<unsigned>(nr_iter), kTol);

  std::vector<IkStats> st(3);
  st[0].solver = "klimt::IkSolver";
  st[1].solver = "KDL::ChainIkSolverPos_LMA";
  st[1].maxiter = lma_iter;
  st[2].solver = "KDL::ChainIkSolverPos_NR_JL";
  st[2].maxiter = nr_iter;
  for (auto& s : st) s.us.reserve(samples);

  std::mt19937_64 rng(seed);
  Eigen::VectorXd q;
  KDL::JntArray qk, out(n);
  KDL::Frame target;
  for (int s = 0; s < samples; ++s) {
    random_configuration(R, rng, q, qk);
    klimt::fk(m, d, q);
    klimt::IkTarget t;
    t.frame = R.tip;
    t.X_WT = klimt::frame_pose(d, R.tip);  // world target for klimt
    fk.JntToCart(qk, target);              // the same target relative to the chain root for KDL
    opt.seed = static_cast<unsigned>(s);
    const std::vector<klimt::IkTarget> targets{t};
    for (int r = 0; r < 3; ++r) {
      const int which = (s + r) % 3;
      bool claimed = false;
      double us = 0;
      if (which == 0) {
        const auto t0 = Clock::now();
        const klimt::IkResult res = solver.solve(targets, R.mid, opt);
        us = seconds_since(t0) * 1e6;
        claimed = res.success;
        for (unsigned k = 0; k < n; ++k) out(k) = res.q[R.joints[k].iq];
      } else if (which == 1) {
        const auto t0 = Clock::now();
        const int rc = lma.CartToJnt(R.mid_kdl, target, out);
        us = seconds_since(t0) * 1e6;
        claimed = rc >= 0;
      } else {
        const auto t0 = Clock::now();
        const int rc = nr.CartToJnt(R.mid_kdl, target, out);
        us = seconds_since(t0) * 1e6;
        claimed = rc >= 0;
      }
      IkStats& x = st[which];
      x.us.push_back(us);
      x.claimed += claimed;
      x.over_budget += us > kBudget * 1e6;
      if (wrap_into_limits(R, out)) ++x.wrapped;
      const Verdict v = accept(R, fk_check, out, target);
      x.solved += v == Verdict::Solved;
      if (v == Verdict::Solved) x.us_solved.push_back(us);
      x.outside_limits += v == Verdict::OutsideLimits;
      x.inaccurate += v == Verdict::Inaccurate;
    }
  }
  return st;
}

// ---------------------------------------------------------------------------------------------

struct Row {
  Row() = default;
  Row(std::string metric_, std::string robot_, std::string peer_, double klimt, double peer)
      : metric(std::move(metric_)), robot(std::move(robot_)), peer(std::move(peer_)), klimt_ns(klimt), peer_ns(peer) {}
  std::string metric, robot, peer;
  double klimt_ns = 0, peer_ns = 0;
  // ik only
  bool ik = false;
  double klimt_rate = 0, peer_rate = 0, klimt_median_ns = 0, peer_median_ns = 0;
  int peer_maxiter = 0;
  std::vector<std::pair<std::string, double>> figures;  // the simulation rows' checks
};

std::string fmt_ns(double ns) {
  char buf[64];
  if (ns < 1e3)
    std::snprintf(buf, sizeof buf, "%.0f ns", ns);
  else if (ns < 1e6)
    std::snprintf(buf, sizeof buf, "%.2f us", ns / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.2f ms", ns / 1e6);
  return buf;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void usage() {
  std::printf(
      "usage: klimt-compare [--json] [--samples N] [--robot NAME]\n"
      "  klimt vs Orocos KDL %s: fk, jacobian, ik on ur5, panda, iiwa, puma560\n"
      "  --json        print a JSON list of {metric, robot, klimt_ns, peer, peer_ns, speedup}\n"
      "  --samples N   IK targets per robot (default 2000)\n"
      "  --robot NAME  one robot only (ur5, panda, iiwa, puma560)\n",
      KDL_VERSION_STRING);
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  int samples = 2000;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json") {
      json = true;
    } else if (a == "--samples" && i + 1 < argc) {
      samples = std::atoi(argv[++i]);
      if (samples < 1) fail("--samples: expected a positive number");
    } else if (a == "--robot" && i + 1 < argc) {
      only = argv[++i];
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      usage();
      return 2;
    }
  }

  const std::string shared = KLIMT_SHARED_ROBOTS;
  const std::vector<RobotSpec> specs = {
      {"ur5", shared + "/ur5/ur_description/urdf/ur5.urdf", "base", "tool0", false},
      {"panda", shared + "/franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf", "panda_link0",
       "panda_link8", false},
      {"iiwa", shared + "/kuka_iiwa_bullet/kuka_iiwa/model.urdf", "lbr_iiwa_link_0", "lbr_iiwa_link_7", false},
      {"puma560", std::string(KLIMT_SOURCE_DIR) + "/assets/robots/puma560.yaml", "world", "tool0", true},
  };
  bool any = false;
  for (const auto& s : specs) any = any || only.empty() || s.name == only;
  if (!any) fail("--robot: unknown robot '" + only + "' (ur5, panda, iiwa, puma560)");

  std::vector<Row> rows;
  std::vector<std::string> notes;
  for (const RobotSpec& spec : specs) {
    if (!only.empty() && spec.name != only) continue;
    const Robot R = load(spec);
    const klimt::Model& m = R.model;

    // The same configurations for both libraries.
    constexpr int kConfigs = 64;  // cycled through by the timed loops
    std::mt19937_64 rng(42);
    std::vector<Eigen::VectorXd> qs(kConfigs);
    std::vector<KDL::JntArray> qks(kConfigs);
    for (int s = 0; s < kConfigs; ++s) random_configuration(R, rng, qs[s], qks[s]);
    {
      std::vector<Eigen::VectorXd> vq(1000);
      std::vector<KDL::JntArray> vqk(1000);
      std::mt19937_64 vrng(7);
      for (int s = 0; s < 1000; ++s) random_configuration(R, vrng, vq[s], vqk[s]);
      verify(R, qs, qks);
      verify(R, vq, vqk);
      verify_dynamics(R, qs, qks);
      verify_dynamics(R, std::vector<Eigen::VectorXd>(vq.begin(), vq.begin() + 200),
                      std::vector<KDL::JntArray>(vqk.begin(), vqk.begin() + 200));
    }
    {
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "%s: chain %s -> %s, %u joints, %u KDL segments; klimt::fk computes all %zu bodies + %zu "
                    "end effectors of the model (%d coordinates%s); tip pose and Jacobian agree to 1e-9",
                    spec.name.c_str(), spec.root.c_str(), spec.tip.c_str(), R.chain.getNrOfJoints(),
                    R.chain.getNrOfSegments(), m.bodies.size(), m.frames.size(), m.nq_all,
                    m.couplings.empty() ? "" : ", dependent joints expanded");
      notes.push_back(buf);
    }

    klimt::Data d(m);
    KDL::ChainFkSolverPos_recursive kfk(R.chain);
    KDL::ChainJntToJacSolver kjac(R.chain);
    KDL::Frame F;
    std::vector<KDL::Frame> frames(R.chain.getNrOfSegments());
    KDL::Jacobian Jk(R.chain.getNrOfJoints());
    Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv);
    const klimt::FrameId tip = R.tip;

    auto klimt_fk = [&](long i) {
      klimt::fk(m, d, qs[i & (kConfigs - 1)]);
      escape(klimt::frame_pose(d, tip).translation()[0]);
    };
    auto kdl_fk = [&](long i) {
      kfk.JntToCart(qks[i & (kConfigs - 1)], F);
      escape(F.p[0]);
    };
    auto kdl_fk_all = [&](long i) {
      kfk.JntToCart(qks[i & (kConfigs - 1)], frames);
      escape(frames.back().p[0]);
    };
    auto klimt_jac = [&](long i) {
      klimt::fk(m, d, qs[i & (kConfigs - 1)]);
      klimt::jacobian(m, d, tip, klimt::Expressed::World, J);
      escape(J(0, 0));
    };
    auto kdl_jac = [&](long i) {
      kjac.JntToJac(qks[i & (kConfigs - 1)], Jk);
      escape(Jk(0, 0));
    };

    // Inverse dynamics at the same configurations, their neighbours' values as velocities and
    // accelerations (the agreement to 1e-9 is a test: tests/conformance/kdl_dynamics_test.cpp).
    KDL::ChainIdSolver_RNE kid(R.chain, KDL::Vector(klimt::kGravity.x(), klimt::kGravity.y(), klimt::kGravity.z()));
    const KDL::Wrenches no_wrenches(R.chain.getNrOfSegments(), KDL::Wrench::Zero());
    KDL::JntArray ktau(R.chain.getNrOfJoints());
    Eigen::VectorXd tau(m.nv);
    auto klimt_rnea = [&](long i) {
      klimt::rnea(m, d, qs[i & (kConfigs - 1)], qs[(i + 1) & (kConfigs - 1)], qs[(i + 2) & (kConfigs - 1)], tau);
      escape(tau[0]);
    };
    auto kdl_rnea = [&](long i) {
      kid.CartToJnt(qks[i & (kConfigs - 1)], qks[(i + 1) & (kConfigs - 1)], qks[(i + 2) & (kConfigs - 1)], no_wrenches, ktau);
      escape(ktau(0));
    };

    const Pair fk = interleaved(klimt_fk, kdl_fk);
    const Pair fk_all = interleaved(klimt_fk, kdl_fk_all);
    const Pair jac = interleaved(klimt_jac, kdl_jac);
    rows.push_back({"fk", spec.name, "KDL::ChainFkSolverPos_recursive (tip)", fk.klimt_ns, fk.peer_ns});
    rows.push_back({"fk_all_frames", spec.name, "KDL::ChainFkSolverPos_recursive (all segments)", fk_all.klimt_ns,
                    fk_all.peer_ns});
    rows.push_back({"jacobian", spec.name, "KDL::ChainJntToJacSolver", jac.klimt_ns, jac.peer_ns});
    const Pair id = interleaved(klimt_rnea, kdl_rnea);
    rows.push_back({"rnea", spec.name, "KDL::ChainIdSolver_RNE", id.klimt_ns, id.peer_ns});

    // The joint-space mass matrix at the same configurations.
    KDL::ChainDynParam kdyn(R.chain, KDL::Vector(klimt::kGravity.x(), klimt::kGravity.y(), klimt::kGravity.z()));
    KDL::JntSpaceInertiaMatrix kM(R.chain.getNrOfJoints());
    Eigen::MatrixXd M(m.nv, m.nv);
    auto klimt_crba = [&](long i) {
      klimt::crba(m, d, qs[i & (kConfigs - 1)], M);
      escape(M(0, 0));
    };
    auto kdl_mass = [&](long i) {
      kdyn.JntToMass(qks[i & (kConfigs - 1)], kM);
      escape(kM(0, 0));
    };
    const Pair mm = interleaved(klimt_crba, kdl_mass);
    rows.push_back({"mass_matrix", spec.name, "KDL::ChainDynParam::JntToMass", mm.klimt_ns, mm.peer_ns});

    // Forward dynamics at the same states, the third neighbour's values as torques.
    KDL::ChainFdSolver_RNE kfd(R.chain, KDL::Vector(klimt::kGravity.x(), klimt::kGravity.y(), klimt::kGravity.z()));
    KDL::JntArray kacc(R.chain.getNrOfJoints());
    Eigen::VectorXd acc(m.nv);
    auto klimt_fd = [&](long i) {
      klimt::forward_dynamics(m, d, qs[i & (kConfigs - 1)], qs[(i + 1) & (kConfigs - 1)], qs[(i + 2) & (kConfigs - 1)], acc);
      escape(acc[0]);
    };
    auto kdl_fd = [&](long i) {
      kfd.CartToJnt(qks[i & (kConfigs - 1)], qks[(i + 1) & (kConfigs - 1)], qks[(i + 2) & (kConfigs - 1)], no_wrenches, kacc);
      escape(kacc(0));
    };
    const Pair fdp = interleaved(klimt_fd, kdl_fd);
    rows.push_back({"forward_dynamics", spec.name, "KDL::ChainFdSolver_RNE", fdp.klimt_ns, fdp.peer_ns});

    const std::vector<IkStats> ik = run_ik(R, samples, 42);
    for (int p = 1; p <= 2; ++p) {
      Row r;
      r.metric = "ik";
      r.robot = spec.name;
      r.peer = ik[p].solver;
      r.ik = true;
      r.klimt_ns = mean(ik[0].us) * 1e3;
      r.peer_ns = mean(ik[p].us) * 1e3;
      r.klimt_median_ns = median(ik[0].us) * 1e3;
      r.peer_median_ns = median(ik[p].us) * 1e3;
      r.klimt_rate = static_cast<double>(ik[0].solved) / samples;
      r.peer_rate = static_cast<double>(ik[p].solved) / samples;
      r.peer_maxiter = ik[p].maxiter;
      rows.push_back(r);
    }
    for (const IkStats& s : ik) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "%s ik %s%s: accepted %d/%d (rejected: %d outside the limits, %d not within 1e-5), own success "
                    "flag %d, brought into limits by 2 pi %d, over 5 ms %d; accepted solves: mean %.1f us, median %.1f us",
                    spec.name.c_str(), s.solver.c_str(),
                    s.maxiter ? (" (maxiter " + std::to_string(s.maxiter) + ")").c_str() : "", s.solved, samples,
                    s.outside_limits, s.inaccurate, s.claimed, s.wrapped, s.over_budget, mean(s.us_solved),
                    s.us_solved.empty() ? 0.0 : median(s.us_solved));
      notes.push_back(buf);
    }
    if (!json) std::fprintf(stderr, "klimt-compare: %s done\n", spec.name.c_str());
  }
  // The simulation: the Panda with its hand (9 joints, the second finger a mimic held by a gear).
  if (only.empty() || only == "panda") {
    std::vector<klimt::bench::SimRow> sim_rows;
    try {
      sim_rows = klimt::bench::compare_simulation("panda", specs[1].path);
    } catch (const std::exception& e) {
      fail(std::string("panda simulation: ") + e.what());
    }
    for (const klimt::bench::SimRow& r : sim_rows) {
      Row row{r.metric, r.robot, r.peer, r.klimt_ns, r.peer_ns};
      row.figures = r.figures;
      rows.push_back(row);
      std::string note = r.metric + " " + r.robot + ": " + r.note + "; checked:";
      for (const auto& [name, value] : r.figures) {
        char buf[80];
        std::snprintf(buf, sizeof buf, " %s %.4g", name.c_str(), value);
        note += buf;
      }
      notes.push_back(note);
    }
  }

  if (json) {
    std::printf("[\n");
    for (size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      std::printf("  {\"metric\": %s, \"robot\": %s, \"klimt_ns\": %.1f, \"peer\": %s, \"peer_ns\": %.1f, \"speedup\": %.3f",
                  json_string(r.metric).c_str(), json_string(r.robot).c_str(), r.klimt_ns, json_string(r.peer).c_str(),
                  r.peer_ns, r.peer_ns / r.klimt_ns);
      if (r.ik)
        std::printf(
            ", \"klimt_solve_rate\": %.4f, \"peer_solve_rate\": %.4f, \"klimt_median_ns\": %.1f, \"peer_median_ns\": "
            "%.1f, \"peer_maxiter\": %d, \"samples\": %d",
            r.klimt_rate, r.peer_rate, r.klimt_median_ns, r.peer_median_ns, r.peer_maxiter, samples);
      for (const auto& [name, value] : r.figures) std::printf(", %s: %.6g", json_string(name).c_str(), value);
      std::printf("}%s\n", i + 1 < rows.size() ? "," : "");
    }
    std::printf("]\n");
    return 0;
  }

  std::printf("klimt vs Orocos KDL %s (fk, jacobian: median of %d interleaved batches of ~%.0f ms; ik: %d samples, "
              "tolerance 1e-5, timeout 5 ms)\n\n",
              KDL_VERSION_STRING, kBatches, kBatchSeconds * 1e3, samples);
  std::printf("%-14s %-8s %12s  %-48s %12s %9s\n", "metric", "robot", "klimt", "peer", "peer", "speedup");
  for (const Row& r : rows) {
    if (r.ik) continue;
    std::printf("%-14s %-8s %12s  %-48s %12s %8.2fx\n", r.metric.c_str(), r.robot.c_str(), fmt_ns(r.klimt_ns).c_str(),
                r.peer.c_str(), fmt_ns(r.peer_ns).c_str(), r.peer_ns / r.klimt_ns);
  }
  std::printf("\n%-8s %-30s %8s %10s %12s %12s\n", "robot", "ik solver", "maxiter", "solved", "mean", "median");
  std::string last;
  for (const Row& r : rows) {
    if (!r.ik) continue;
    if (r.robot != last) {
      std::printf("%-8s %-30s %8s %9.2f%% %12s %12s\n", r.robot.c_str(), "klimt::IkSolver", "-", 100 * r.klimt_rate,
                  fmt_ns(r.klimt_ns).c_str(), fmt_ns(r.klimt_median_ns).c_str());
      last = r.robot;
    }
    std::printf("%-8s %-30s %8d %9.2f%% %12s %12s   (mean speedup %.2fx)\n", r.robot.c_str(), r.peer.c_str(),
                r.peer_maxiter, 100 * r.peer_rate, fmt_ns(r.peer_ns).c_str(), fmt_ns(r.peer_median_ns).c_str(),
                r.peer_ns / r.klimt_ns);
  }
  std::printf("\nNotes:\n");
  for (const auto& n : notes) std::printf("  %s\n", n.c_str());
  std::printf(
      "  fk: klimt computes every frame of the chain root..tip (theorem 4's open chains); the KDL peer only the tip (fk_all_frames: every chain\n"
      "      segment). jacobian: klimt's time is fk + jacobian (KDL's JntToJac does its own FK).\n"
      "  ik: solved = KDL's FK of the answer within 1e-5 m and 1e-5 rad of the target and inside the URDF limits\n"
      "      (revolute angles brought into the limits by whole turns first). KDL LMA with unit weights L, maxiter =\n"
      "      5 ms / its mean iteration time; NR_JL maxiter such that 90%% of failing calibration solves end within\n"
      "      5 ms. KDL solvers do not restart. Mean and median are over all samples, failed solves included.\n");
  return 0;
}
