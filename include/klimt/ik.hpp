// Iterative inverse kinematics: damped least squares (Levenberg-Marquardt) with adaptive
// damping, joint limits, continuous-joint wrapping, several weighted targets, a null-space
// objective for redundant arms, and random restarts within a time budget.
#pragma once

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <chrono>
#include <string>
#include <vector>

#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"

namespace klimt {

/// One frame to place. Position-only targets ignore the orientation.
struct IkTarget {
  FrameId frame;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< desired world pose
  bool position_only = false;
  double weight_position = 1.0;
  double weight_orientation = 1.0;  ///< per radian, against metres
};

/// What a redundant arm does with its spare freedom.
enum class NullSpace {
  None,
  Seed,      ///< stay close to the seed
  MidRange,  ///< stay close to the middle of the joint ranges
};

struct IkOptions {
  double tolerance_position = 1e-6;     ///< m, per target
  double tolerance_orientation = 1e-5;  ///< rad, per target
  int max_iterations = 200;             ///< per attempt
  double time_budget = 0.005;           ///< s, over all attempts
  int max_restarts = 1000;              ///< random restarts after the seeded attempt
  unsigned seed = 1;                    ///< random restarts are reproducible
  NullSpace null_space = NullSpace::None;
  double null_space_gain = 0.1;
};

/// How a solve ended.
enum class IkStatus {
  Solved,          ///< every target within its tolerances, every dependent joint within its limits
  OutOfTime,       ///< the time budget was spent first
  IterationLimit,  ///< the seeded attempt and every restart ended short of the tolerances (iteration
                   ///< limit, too slow progress or a stuck step), with time left
};

/// "solved", "out-of-time", "iteration-limit" (the spelling of klimt ik --json).
const char* to_string(IkStatus status);

struct IkResult {
  Eigen::VectorXd q;        ///< independent coordinates; always inside the limits
  bool success = false;     ///< status == IkStatus::Solved
  double pos_error = 0;     ///< m, worst target
  double rot_error = 0;     ///< rad, worst target (0 for position-only targets)
  int iterations = 0;       ///< over all attempts
  int restarts = 0;
  double time_us = 0;
  IkStatus status = IkStatus::IterationLimit;  ///< set by solve()
  std::string reason;       ///< why not, in words, when !success
};

/// A reusable solver for one model: owns every buffer, so solve() does not allocate (apart
/// from the result's q and reason). One per thread.
class IkSolver {
 public:
  /// Keeps a reference to `model`, which must outlive the solver.
  explicit IkSolver(const Model& model);
  /// A temporary Model would be gone before the first solve().
  explicit IkSolver(Model&&) = delete;
  explicit IkSolver(const Model&&) = delete;

  /// Solves for `targets` from `seed` (independent coordinates, size model.nq; clamped into the
  /// limits). Throws klimt::Error for a seed of another size (start from model.q_initial or
  /// mid_range() when there is no better one) and for a target whose frame is not one of the
  /// model's. Never throws for an unreachable target: the best approximation comes back with
  /// success == false, a status and a reason.
  IkResult solve(const std::vector<IkTarget>& targets, const Eigen::VectorXd& seed, const IkOptions& options = {});

  /// Limits on the independent coordinates that also keep every dependent joint inside its
  /// own limits (for linear couplings; nonlinear ones are checked per step).
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  /// The middle of those limits (+-pi where a joint has none); other coordinates at their
  /// initial values.
  const Eigen::VectorXd& mid_range() const { return mid_; }

 private:
  using Clock = std::chrono::steady_clock;
  // The steps of solve() and what they share (defined in ik.cpp).
  struct Task;
  struct Best;
  struct Iterate;
  enum class AttemptEnd { Solved, OutOfTime, GaveUp };
  int prepare(const std::vector<IkTarget>& targets, const Eigen::VectorXd& seed, const IkOptions& options);
  AttemptEnd run_attempt(const Task& task, Best& best, int& iterations);
  void task_jacobian(const std::vector<IkTarget>& targets);
  bool lm_iteration(const Task& task, Iterate& state);
  void finish(const std::vector<IkTarget>& targets, AttemptEnd end, const Best& best, IkResult& result) const;

  double error(const std::vector<IkTarget>& targets, double& pos, double& rot);
  bool dependents_within_limits();
  void random_configuration(Eigen::VectorXd& q);

  const Model& model_;
  Data data_;
  Eigen::VectorXd lower_, upper_, mid_;
  std::vector<bool> wraps_;  ///< continuous joints
  /// The variables: independent scalar joints as (q index, v index); floating joints keep
  /// their seed values.
  std::vector<std::pair<int, int>> vars_;
  // Workspace.
  Eigen::VectorXd q_, q_try_, q_best_, dq_, e_, e_try_, g_, wdiag_;
  Eigen::MatrixXd J_, A_, B_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> Jf_;
  Eigen::VectorXd z_, y_, u_;
  Eigen::LLT<Eigen::MatrixXd> llt_, llt_null_;
  unsigned long rng_state_ = 1;
};

}  // namespace klimt
