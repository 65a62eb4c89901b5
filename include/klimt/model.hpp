// compile(Chain) -> Model: the immutable, index-based form every algorithm works on, and
// Data: the mutable buffers of one evaluation.
//
// Frame names follow the monogram notation: X_AB is the pose of frame B in frame A, p_AQ a
// point Q in A, R_AB a rotation; W is the world (the global frame of the bases).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "klimt/chain.hpp"

namespace klimt {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// One link of the chain as a rigid body of the spanning tree.
struct Body {
  std::string name;
  int parent = -1;               ///< index of the parent body; -1: attached to the world by a base
  Eigen::Isometry3d X_PJ;        ///< parent body frame (or world) -> joint frame
  bool X_PJ_translation_only = false;  ///< its rotation is the identity (fk skips a product)
  int joint = -1;                ///< index into Model::joints; -1 for a fixed joint
  int source_link = -1;          ///< index of the link in the chain it came from
  // Mass properties in the body frame.
  double mass = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the com, body axes
  bool inertia_defaulted = false;
};

/// One joint with at least one coordinate.
struct JointInfo {
  std::string name;  ///< user-facing joint name
  int body = -1;
  JointType type = JointType::Revolute;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit, in the joint frame
  /// 0, 1, 2 when the axis is +-x, +-y, +-z (fk's fast path), -1 otherwise; axis_sign is its sign.
  int axis_index = -1;
  double axis_sign = 1;
  int nq = 1, nv = 1;       ///< coordinates: 7/6 for floating (xyz + quat_wxyz / twist)
  int iq_all = 0, iv_all = 0;  ///< offsets into all coordinates
  int iq = -1, iv = -1;     ///< offsets into independent coordinates; -1 when dependent
  int coupling = -1;        ///< index into Model::couplings when dependent
  double lower = -kInf, upper = kInf, velocity = kInf, acceleration = kInf, jerk = kInf,
         effort = kInf;     ///< limits; infinite where not given
  double initial = 0;       ///< j_value
  /// Viscous damping, Coulomb friction and armature (chain.hpp's JointDynamics); zero where the
  /// file gives none. They enter rnea, crba and forward_dynamics and act in sim::World.
  double damping = 0, friction = 0, armature = 0;
  /// Elastic joints only: the spring and the motor behind it (chain.hpp), and the index of the
  /// motor coordinate (into Model::motors and every motor-sized vector); -1 for a rigid joint.
  std::optional<Elastic> elastic;
  int motor = -1;
};

/// A dependent joint: q_all[target] = f(q_all[inputs...]).
struct Coupling {
  int joint = -1;                ///< the dependent joint
  std::vector<int> inputs;       ///< joints it depends on
  bool linear = false;           ///< single input, q = multiplier * x + offset
  double multiplier = 1, offset = 0;
  std::string fn;                ///< expression (when not given in linear form)
};

/// A second attachment of a link (closed chain): X_W[body_a] * X_AF must meet the joint frame
/// of body_b (its position only for a point closure).
struct LoopClosure {
  int body_a = -1;  ///< -1: the world (a base)
  int body_b = -1;
  Eigen::Isometry3d X_AF;
  bool fixed = false;
};

/// An end effector or another named frame fixed to a body.
struct FrameInfo {
  std::string name;
  EndEffectorKind kind = EndEffectorKind::VTCP;
  int body = -1;  ///< -1: fixed in the world (carried by a base)
  Eigen::Isometry3d X_BF;
};

/// The compiled chain. Immutable once built; build it with compile().
struct Model {
  std::string name;
  std::string source;
  std::vector<Body> bodies;          ///< topological order: parents before children
  std::vector<JointInfo> joints;     ///< in body order
  std::vector<Coupling> couplings;   ///< in evaluation order (inputs before outputs)
  std::vector<LoopClosure> closures;
  std::vector<FrameInfo> frames;     ///< end effectors
  std::vector<std::vector<Geometry>> visual, collision;  ///< per body
  /// Pairs of bodies the robot file leaves out of self-collision (Extensions::collision_ignore).
  std::vector<std::pair<int, int>> collision_ignore;
  int nq_all = 0, nv_all = 0;  ///< all coordinates, dependent ones included
  int nq = 0, nv = 0;          ///< independent coordinates
  std::vector<int> independent;  ///< joints with independent coordinates, in order
  /// Elastic joints (independent scalar joints only), in joint order: motor coordinate k belongs
  /// to joint motors[k]. Empty for a rigid robot.
  std::vector<int> motors;
  Eigen::VectorXd q_initial;     ///< independent coordinates from the j_values
  Classification classification;
  std::vector<OpenChain> open_chains;

  /// Body index of a link name, or -1.
  int body_index(const std::string& name) const;
  /// Frame (end effector) index, or -1.
  int frame_index(const std::string& name) const;
  /// Joint index by joint name or by the name of the link that carries it, or -1.
  int joint_index(const std::string& name) const;
};

// Checked lookups: each throws klimt::Error "CONTEXT: no link named 'X' (nearest: ...)", where
// CONTEXT defaults to the model's source file (or its name). Use these wherever a name comes
// from a user; the *_index members above return -1 for code that tests membership.

/// Body index of link `name`.
int require_body(const Model& model, const std::string& name, const std::string& context = {});
/// Joint index by joint name or by the name of the link that carries it.
int require_joint(const Model& model, const std::string& name, const std::string& context = {});
/// The independent coordinate (index into q) of a one-coordinate joint, by joint or link name;
/// also throws for a dependent joint (command the joints it follows) or a floating one.
int require_coordinate(const Model& model, const std::string& name, const std::string& context = {});

/// Validates `chain` and compiles it. Throws klimt::Error naming the file, element and value for
/// every kind of bad input: unknown successor, link without a path to a base, dependency on an
/// unknown link, dependency cycle, expression syntax error, duplicate name, zero joint axis,
/// NaN or inf anywhere, negative mass, lower limit above upper.
Model compile(const Chain& chain);

namespace detail {
struct CouplingEvaluators;
struct CouplingEvaluatorsDeleter {
  void operator()(CouplingEvaluators* p) const;
};
}  // namespace detail

/// Every mutable buffer one evaluation needs; allocated once by Data(model), so that the
/// algorithms never allocate. One Data per thread.
struct Data {
  explicit Data(const Model& model);
  Data(Data&&) noexcept = default;
  Data& operator=(Data&&) noexcept = default;

  Eigen::VectorXd q_all;               ///< all coordinates, dependent ones expanded
  std::vector<Eigen::Isometry3d> X_WB;  ///< world pose of each body frame
  std::vector<Eigen::Isometry3d> X_WF;  ///< world pose of each frame (end effector)
  /// d q_all / d q (nv_all x nv): the chain rule from independent to all velocities.
  Eigen::MatrixXd dqall_dq;
  /// sin and cos of every coordinate, filled by fk (workspace).
  Eigen::VectorXd sin_q, cos_q;
  /// Jacobian workspace with respect to all velocities (6 x nv_all).
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_all;
  // Dynamics workspace: per body, world-frame spatial joint axis, velocity, acceleration, force,
  // inertia and composite inertia; all-coordinate vectors and matrices (see dynamics.hpp).
  std::vector<Eigen::Matrix<double, 6, 1>> S, sv, sa, sf;
  std::vector<Eigen::Matrix<double, 6, 6>> I_W, Ic;
  Eigen::VectorXd v_all, a_all, tau_all, h, rhs;
  Eigen::MatrixXd M_all, GtM, M;
  /// Elastic joints' workspace: joint forces on the links (nv).
  Eigen::VectorXd tau_link;
  Eigen::LLT<Eigen::MatrixXd> llt;
  /// Coupling derivatives d f / d input, one vector per coupling.
  std::vector<Eigen::VectorXd> coupling_gradient;

  std::unique_ptr<detail::CouplingEvaluators, detail::CouplingEvaluatorsDeleter> evaluators;
};

/// Evaluates the coupling function of `coupling` (an index into model.couplings; klimt::Error
/// when out of range) at the current q_all of `data`.
double evaluate_coupling(const Model& model, Data& data, int coupling);

}  // namespace klimt
