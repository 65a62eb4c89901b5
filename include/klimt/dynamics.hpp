// Rigid-body dynamics over Model/Data: inverse dynamics (RNEA), the joint-space mass matrix
// (CRBA), nonlinear effects and forward dynamics, in independent coordinates.
//
// Spatial vectors are [angular; linear] in world axes at the world origin (Featherstone,
// "Rigid Body Dynamics Algorithms", 2008, chapter 2), so every body's quantities can be added
// without transforms once fk() has placed it. Dependent joints enter through q_all = f(q):
// velocities v_all = G v with G = d q_all / d q, forces tau = G' tau_all (exact for linear
// couplings; for expressions the curvature term dG/dt v is left out).
// Each joint's own damping, Coulomb friction and armature (JointInfo) are part of the dynamics:
// tau_j gains armature a_j + damping v_j + friction sign(v_j) in rnea (and so in
// nonlinear_effects), M gains the armature on its diagonal in crba. Friction is zero at rest
// here (no sticking: sim::World makes a joint stick); forward_dynamics sees it as sign(v).
// A floating joint enters with its body twist in body axes (configuration.hpp): six columns of M
// and six entries of tau, [force; torque about the body origin] in body axes.
//
// Every function checks its arguments against the model first (integer compares, no
// allocation): a vector or matrix of the wrong size, or a Data made for another model, throws
// klimt::Error naming the function, the argument and both sizes, e.g.
// `rnea: a has 6 entries, the model 'panda' has nv = 7`.
#pragma once

#include <Eigen/Core>

#include "klimt/model.hpp"

namespace klimt {

/// A load carried at an end effector (or any frame of a body): mass, centre of mass and
/// rotational inertia about that centre, both in the frame's axes.
struct Payload {
  double mass = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

/// Adds `payload` to the body that carries `frame` (a link or an end-effector name): its mass,
/// centre of mass and inertia are combined with the body's (parallel-axis theorem), so that
/// every algorithm sees the loaded robot. A negative mass removes a payload added before.
/// Throws klimt::Error for an unknown frame, a frame fixed in the world, or a body whose mass
/// would become negative.
void add_payload(Model& model, const std::string& frame, const Payload& payload);

/// Standard gravity along -z.
inline const Eigen::Vector3d kGravity(0, 0, -9.80665);

/// Inverse dynamics: the independent joint forces tau (size nv) that give accelerations `a` at
/// configuration `q` and velocities `v` under `gravity`. Runs fk. No allocation.
void rnea(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
          const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& a,
          Eigen::Ref<Eigen::VectorXd> tau, const Eigen::Vector3d& gravity = kGravity);

/// Joint-space mass matrix M(q) (nv x nv, symmetric positive definite for a chain whose moving
/// bodies have mass). Runs fk. No allocation.
void crba(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> M);

/// h(q, v) = C(q, v) v + g(q): rnea with zero acceleration. No allocation.
void nonlinear_effects(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> h,
                       const Eigen::Vector3d& gravity = kGravity);

/// Forward dynamics: accelerations from forces, a = M^-1 (tau - h), by a Cholesky solve of M.
/// No allocation.
void forward_dynamics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& tau,
                      Eigen::Ref<Eigen::VectorXd> a, const Eigen::Vector3d& gravity = kGravity);

// ---- Elastic joints (JointInfo::elastic) ------------------------------------------------------
// Each elastic joint has a motor coordinate theta behind its spring (Model::motors order; vectors
// of motor coordinates have model.motors.size() entries). Spong's model of the flexible-joint
// robot: the links feel the springs, the motors their own inertia, their actuators' torque and
// the springs:
//   M(q) q'' + h(q, q') = tau_link + tau_spring      (tau_spring on the elastic joints only)
//   J_m theta''         = tau_motor - tau_spring,    tau_spring = k (theta - q) + d (theta' - q')
// The actuator of a rigid joint drives its link, that of an elastic joint its motor.

/// The spring torques (size model.motors.size()) at link state (q, v) and motor state
/// (theta, theta_dot). No allocation.
void spring_torques(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& theta,
                    const Eigen::Ref<const Eigen::VectorXd>& theta_dot, Eigen::Ref<Eigen::VectorXd> tau_spring);

/// Forward dynamics of a robot with elastic joints: link accelerations `a` (nv) and motor
/// accelerations `theta_ddot` (motors) from the actuator torques `tau` (nv: each independent
/// joint's actuator, which drives the motor of an elastic joint). No allocation.
void elastic_forward_dynamics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                              const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& theta,
                              const Eigen::Ref<const Eigen::VectorXd>& theta_dot,
                              const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> a,
                              Eigen::Ref<Eigen::VectorXd> theta_ddot, const Eigen::Vector3d& gravity = kGravity);

}  // namespace klimt
