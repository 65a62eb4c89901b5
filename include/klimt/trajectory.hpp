// Motions (PTP, LIN, CIRC, gripper, wait), programs of motions, and their planning into a
// joint trajectory of the independent coordinates.
//
// Every motion is planned rest to rest from the end of the previous one and contributes its
// displacement Dq_k(t - t_k) to the trajectory: q(t) = q_start + sum_k Dq_k(t - t_k). Without
// blending t_{k+1} = t_k + T_k; a blend radius starts the next motion early, so that the two
// overlap and the sum is continuous in velocity (trajectory superposition).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "klimt/ik.hpp"
#include "klimt/model.hpp"
#include "klimt/profiles.hpp"

namespace klimt {

/// A Cartesian goal: position, and orientation unless `has_orientation` is false (then the
/// orientation at the start of the motion is kept).
struct CartesianGoal {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  bool has_orientation = false;
};

struct Motion {
  enum class Kind { Ptp, Lin, Circ, Grip, Wait };
  Kind kind = Kind::Ptp;
  std::string label;  ///< for messages, e.g. "program.yaml:4: motion 2 (lin)"
  /// PTP or GRIP to joint values: (independent joint index, value) pairs.
  std::vector<std::pair<int, double>> joints;
  std::optional<CartesianGoal> goal;  ///< PTP in Cartesian space, LIN, CIRC end point
  Eigen::Vector3d via = Eigen::Vector3d::Zero();  ///< CIRC auxiliary point
  /// PTP/GRIP: fraction of the joint velocity limits (KRL's percentage); LIN/CIRC: m/s.
  double speed = 1.0;
  /// PTP/GRIP: fraction of the joint acceleration limits; LIN/CIRC: m/s^2.
  double accel = 1.0;
  double blend = 0;     ///< blend radius into the next motion (m for the TCP, rad for joint moves)
  double wait = 0;      ///< WAIT: seconds
  /// The TCP of this motion's Cartesian target (a frame of the model); empty: PlanOptions::frame.
  /// A work cell of several robots moves each one's own TCP.
  std::string frame;
  /// Starts together with the motion before it instead of after it (a concurrent motion of
  /// another robot: a scene's `parallel:` block). The two must move different joints; the next
  /// motion starts when both have ended.
  bool with_previous = false;
};

struct PlanOptions {
  std::string frame;           ///< the TCP of Cartesian motions (default: first RTCP, else last body)
  double rate = 1000;          ///< Hz, for Cartesian motions' IK and for the samples
  ProfileKind profile = ProfileKind::Trapezoidal;
  double rotation_speed = 1.0;   ///< rad/s of the TCP orientation in LIN/CIRC
  double rotation_accel = 4.0;   ///< rad/s^2
  /// Largest joint step between two IK samples of a Cartesian motion before it counts as a
  /// configuration jump (rad or m).
  double max_joint_step = 0.05;
};

/// Defaults for joints without velocity / acceleration / jerk limits (rad or m per s^n).
struct DefaultLimits {
  static constexpr double revolute_velocity = 1.5708, revolute_acceleration = 5.0;
  static constexpr double prismatic_velocity = 0.25, prismatic_acceleration = 1.0;
  static constexpr double jerk_per_acceleration = 10.0;  ///< jerk = 10 * acceleration when not given
};

/// One planned motion: its displacement of the independent coordinates over local time.
class MotionPlan {
 public:
  virtual ~MotionPlan() = default;
  virtual double duration() const = 0;
  /// Displacement, velocity and acceleration at local time t in [0, duration()].
  virtual void sample(double t, Eigen::Ref<Eigen::VectorXd> dq, Eigen::Ref<Eigen::VectorXd> v,
                      Eigen::Ref<Eigen::VectorXd> a) const = 0;
};

/// A planned program.
class Trajectory {
 public:
  double duration() const { return duration_; }
  /// Independent coordinates, velocities, accelerations at time t, each of the size of start()
  /// (the model's nq; klimt::Error otherwise). No allocation.
  void sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a) const;
  const Eigen::VectorXd& start() const { return q0_; }
  /// Start time and duration of each motion (waits included).
  struct Span {
    std::string label;
    double start = 0, duration = 0;
  };
  const std::vector<Span>& spans() const { return spans_; }

 private:
  friend Trajectory plan(const Model&, const std::vector<Motion>&, const Eigen::VectorXd&, const PlanOptions&);
  Eigen::VectorXd q0_;
  std::vector<std::shared_ptr<const MotionPlan>> plans_;
  std::vector<double> t0_;
  std::vector<Span> spans_;
  double duration_ = 0;
  mutable Eigen::VectorXd dq_, dv_, da_;
};

/// Plans `motions` from `q_start` (independent coordinates). Throws klimt::Error naming the
/// motion, the time and the joint when a motion cannot be planned: unreachable point,
/// singularity on a line, joint limit, configuration jump.
Trajectory plan(const Model& model, const std::vector<Motion>& motions, const Eigen::VectorXd& q_start,
                const PlanOptions& options = {});

/// A motion as a file writes it, before its joint names are resolved against a model:
/// read_program (io.hpp) resolves them against the whole model, a scene (scene.hpp) against one robot
/// of its assembly.
struct MotionSpec {
  Motion motion;  ///< everything but `joints`
  struct JointValue {
    std::string name;  ///< empty: the k-th joint in order
    double value = 0;
    std::string where;  ///< "FILE:LINE" for messages
  };
  /// PTP to joint values: by name, or all independent joints in order (`in_order`).
  std::vector<JointValue> joints;
  bool in_order = false;
  std::string joints_where;  ///< where the joint target stands
  /// GRIP: the joint (empty: the only independent joint there is) and its value.
  enum class Grip { To, Close, Open };
  Grip grip = Grip::To;
  std::string grip_joint, grip_joint_where;
  double grip_value = 0;
  /// GRIP: the most the drive pushes with (N m, N for a prismatic joint; `effort:`), unset: the
  /// controller's own law. A simulated gripper closing on an object squeezes it with this effort
  /// (sim::ControllerOptions::GainOverride::effort), not with what its links' inertia gives.
  std::optional<double> grip_effort;
  std::string grip_effort_where;
};

/// The independent scalar joints a MotionSpec may name: `joints` (model joint indices) in the
/// order a list of values addresses them, and their names as the file writes them (`names`,
/// parallel; empty: the model's names). `owner` prefixes messages ("robot 'hand'").
struct JointScope {
  std::vector<int> joints;
  std::vector<std::string> names;
  std::string owner;
};
/// All independent scalar joints of `model`, by their own names.
JointScope whole_model_scope(const Model& model);
/// Turns a MotionSpec into a Motion for `model` within `scope`. Throws klimt::Error naming the
/// location and the joint (unknown, dependent, wrong count).
Motion resolve_motion(const MotionSpec& spec, const Model& model, const JointScope& scope);

/// The one joint resolver of programs, start poses and gains: the independent coordinate (index
/// into q) that `name` addresses within `scope` (the whole model's scope also takes link names).
/// Throws klimt::Error "WHERE: OWNER: no independent joint named 'X' (nearest: ...)", or why the
/// joint cannot be commanded (dependent, floating).
int resolve_coordinate(const Model& model, const JointScope& scope, const std::string& name, const std::string& where);

/// Joint values as a file writes them, all of the scope in order (`in_order`) or by name, as
/// (independent coordinate, value) pairs. `where` locates the list for a wrong count.
std::vector<std::pair<int, double>> resolve_joint_values(const std::vector<MotionSpec::JointValue>& values, bool in_order,
                                                         const std::string& where, const Model& model,
                                                         const JointScope& scope);

/// A trajectory sampled at `rate` Hz into the shape of ROS's trajectory_msgs/JointTrajectory:
/// every joint (dependent ones included) by name, positions, velocities, accelerations and
/// time_from_start.
struct JointTrajectory {
  std::vector<std::string> joint_names;
  struct Point {
    std::vector<double> positions, velocities, accelerations;
    double time_from_start = 0;
  };
  std::vector<Point> points;
};
JointTrajectory sample_joint_trajectory(const Model& model, const Trajectory& trajectory, double rate);

}  // namespace klimt
