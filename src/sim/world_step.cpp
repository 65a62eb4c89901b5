// sim::World: the state, the step (torques, joint losses, RK4 with constraint rows) and what is
// read back (contacts, energy, momentum). Built in world.cpp.
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/SVD>
#include <cmath>

#include "dynamics/all_coordinates.hpp"
#include "kinematics/skew.hpp"
#include "sim/constraints.hpp"
#include "sim/world_impl.hpp"

namespace klimt::sim {

void World::set_state(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v) {
  Impl& s = *impl_;
  const Model& m = s.model;
  detail::check_size("World::set_state", "q", q.size(), m, detail::Dim::nq);
  detail::check_size("World::set_state", "v", v.size(), m, detail::Dim::nv);
  if (!q.allFinite() || !v.allFinite()) throw Error("simulation: the state is not finite");
  expand_dependent(m, s.data, q);
  coupling_jacobian(m, s.data);
  const Eigen::VectorXd v_all = s.data.dqall_dq * v;
  for (const JointInfo& j : m.joints) {
    if (j.type == JointType::Floating) {
      s.set_base_state(j, s.data.q_all.data() + j.iq_all, v_all.data() + j.iv_all);
      continue;
    }
    s.mb_of(j.body)->setJointPos(s.link(j.body), s.data.q_all[j.iq_all]);
    s.mb_of(j.body)->setJointVel(s.link(j.body), v_all[j.iv_all]);
  }
  // Springs relaxed: each motor where its link is.
  for (size_t k = 0; k < m.motors.size(); ++k) {
    const JointInfo& j = m.joints[m.motors[k]];
    s.motor_mb(static_cast<int>(k))->setJointPos(s.motor_link(static_cast<int>(k)), s.data.q_all[j.iq_all]);
    s.motor_mb(static_cast<int>(k))->setJointVel(s.motor_link(static_cast<int>(k)), v_all[j.iv_all]);
  }
  s.update_transforms();
  s.read_state();
  s.link_velocities();
  for (Impl::Tree& t : s.trees) {
    if (t.floating_root < 0) continue;
    double total = 0;
    Eigen::Matrix3d I_c;
    const Momentum h = s.momentum_of(t.bodies, total, I_c);
    t.p = h.p;
    t.L = h.L;
    t.momentum_known = true;
  }
}

void World::set_motor_state(const Eigen::Ref<const Eigen::VectorXd>& theta, const Eigen::Ref<const Eigen::VectorXd>& theta_dot) {
  Impl& s = *impl_;
  const long motors = static_cast<long>(s.model.motors.size());
  if (theta.size() != motors || theta_dot.size() != motors)
    throw Error("World::set_motor_state: theta has " + std::to_string(theta.size()) + " and theta_dot " +
                std::to_string(theta_dot.size()) + " entries, the model '" + s.model.name + "' has " +
                std::to_string(motors) + " elastic joints");
  if (!theta.allFinite() || !theta_dot.allFinite()) throw Error("simulation: the motor state is not finite");
  for (int k = 0; k < motors; ++k) {
    s.motor_mb(k)->setJointPos(s.motor_link(k), theta[k]);
    s.motor_mb(k)->setJointVel(s.motor_link(k), theta_dot[k]);
  }
  s.update_transforms();
  s.read_state();
}

void World::set_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  Impl& s = *impl_;
  detail::check_size("World::set_torque", "tau", tau.size(), s.model, detail::Dim::nv);
  s.tau = tau;
}

void World::set_link_torque(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  Impl& s = *impl_;
  detail::check_size("World::set_link_torque", "tau", tau.size(), s.model, detail::Dim::nv);
  s.tau_link = tau;
}

void World::Impl::read_state() {
  for (const JointInfo& j : model.joints) {
    if (j.type == JointType::Floating) {
      read_base_state(j);
      continue;
    }
    q_all[j.iq_all] = mb_of(j.body)->getJointPos(link(j.body));
    v_all[j.iv_all] = mb_of(j.body)->getJointVel(link(j.body));
  }
  for (int k = 0; k < motor_q.size(); ++k) {
    motor_q[k] = motor_mb(k)->getJointPos(motor_link(k));
    motor_v[k] = motor_mb(k)->getJointVel(motor_link(k));
  }
}

// The floating root's coordinates (position, quaternion w x y z of its joint motion) and body
// twist (configuration.hpp) to Bullet's base: the pose of its inertia frame C, the velocity of its
// centre of mass and the angular velocity, both in world axes.
void World::Impl::set_base_state(const JointInfo& j, const double* q, const double* v) {
  const Body& b = model.bodies[j.body];
  btMultiBody* mb = mb_of(j.body);
  const Eigen::Isometry3d X_WB = b.X_PJ * joint_motion(j, q);
  mb->setBaseWorldTransform(to_bt(Eigen::Isometry3d(X_WB * X_BC[j.body])));
  const Eigen::Matrix3d& R = X_WB.linear();
  const Eigen::Vector3d w_W = R * Eigen::Vector3d(v[3], v[4], v[5]);
  const Eigen::Vector3d v_com = R * Eigen::Vector3d(v[0], v[1], v[2]) + w_W.cross(R * b.com);
  mb->setBaseVel(to_bt(v_com));
  mb->setBaseOmega(to_bt(w_W));
}

void World::Impl::read_base_state(const JointInfo& j) {
  const Body& b = model.bodies[j.body];
  const btMultiBody* mb = mb_of(j.body);
  const Eigen::Isometry3d X_WB = to_eigen(mb->getBaseWorldTransform()) * X_BC[j.body].inverse();
  // The joint motion: X_PJ^-1 X_WB (the root hangs from the world by X_PJ).
  const Eigen::Isometry3d M = b.X_PJ.inverse() * X_WB;
  Eigen::Quaterniond r(M.linear());
  r.normalize();
  // The sign of the quaternion kept from the last state (both are the same rotation).
  const double dot = r.w() * q_all[j.iq_all + 3] + r.x() * q_all[j.iq_all + 4] + r.y() * q_all[j.iq_all + 5] +
                     r.z() * q_all[j.iq_all + 6];
  if (dot < 0) r.coeffs() = -r.coeffs();
  q_all.segment<3>(j.iq_all) = M.translation();
  q_all[j.iq_all + 3] = r.w();
  q_all[j.iq_all + 4] = r.x();
  q_all[j.iq_all + 5] = r.y();
  q_all[j.iq_all + 6] = r.z();
  const Eigen::Matrix3d& R = X_WB.linear();
  const Eigen::Vector3d w_W = to_eigen(mb->getBaseOmega());
  const Eigen::Vector3d v_origin = to_eigen(mb->getBaseVel()) - w_W.cross(R * b.com);
  v_all.segment<3>(j.iv_all) = R.transpose() * v_origin;
  v_all.segment<3>(j.iv_all + 3) = R.transpose() * w_W;
}

std::string World::Impl::collider_name(const btCollisionObject* object) const {
  switch (object->getUserIndex2()) {
    case kKindLink: return "link '" + model.bodies[object->getUserIndex()].name + "'";
    case kKindObject: return "object '" + objects[object->getUserIndex()]->spec.name + "'";
    default: return "ground";
  }
}

void World::Impl::check_divergence() {
  auto fail = [&](const std::string& body, const std::string& what) {
    throw DivergenceError("simulation diverged at step " + std::to_string(steps) + " (t = " + format_number(time) +
                              " s): " + body + " " + what,
                          steps, time, body);
  };
  for (const JointInfo& j : model.joints)
    for (int k = 0; k < j.nv; ++k) {
      const double q = q_all[j.iq_all + k], v = v_all[j.iv_all + k];
      if (!std::isfinite(q) || !std::isfinite(v)) fail("link '" + model.bodies[j.body].name + "'", "has no finite state");
      if (std::abs(v) > options.divergence_speed)
        fail("link '" + model.bodies[j.body].name + "'", "moves at " + format_number(v) + " (joint '" + j.name + "')");
    }
  for (int k = 0; k < motor_q.size(); ++k) {
    // The name only when it fails: this runs every step and must not allocate.
    auto name = [&] { return "the motor of joint '" + model.joints[model.motors[k]].name + "'"; };
    if (!std::isfinite(motor_q[k]) || !std::isfinite(motor_v[k])) fail(name(), "has no finite state");
    if (std::abs(motor_v[k]) > options.divergence_speed) fail(name(), "moves at " + format_number(motor_v[k]));
  }
  for (const auto& o : objects) {
    const btVector3 v = o->body->getLinearVelocity();
    const btVector3 p = o->body->getWorldTransform().getOrigin();
    if (!std::isfinite(v.length()) || !std::isfinite(p.length()))
      fail("object '" + o->spec.name + "'", "has no finite state");
    if (v.length() > options.divergence_speed)
      fail("object '" + o->spec.name + "'", "moves at " + format_number(v.length()) + " m/s");
  }
}

void World::Impl::collect_contacts() {
  contacts.clear();
  const int manifolds = dispatcher.getNumManifolds();
  for (int k = 0; k < manifolds; ++k) {
    const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(k);
    for (int p = 0; p < manifold->getNumContacts(); ++p) {
      const btManifoldPoint& point = manifold->getContactPoint(p);
      if (point.getAppliedImpulse() <= 0) continue;
      Contact c;
      c.body_a = collider_name(manifold->getBody0());
      c.body_b = collider_name(manifold->getBody1());
      c.point = to_eigen(point.getPositionWorldOnB());
      c.normal = to_eigen(point.m_normalWorldOnB);
      c.normal_force = point.getAppliedImpulse() / options.dt;
      contacts.push_back(std::move(c));
    }
  }
}

void World::step() {
  Impl& s = *impl_;
  if (s.feeds_forward()) {
    s.rk4_step_with_constraint_forces();
  } else {
    s.apply_torques();
    s.world->stepSimulation(s.options.dt, 0, s.options.dt);
  }
  s.keep_free_momentum();
  ++s.steps;
  s.time = s.steps * s.options.dt;
  s.read_state();
  s.check_divergence();
}

// Of the offset pa_W - pb_W between two points of the robot (world), the part along directions
// in which no motion of the joints moves them relative to each other: the left null space of
// their relative-velocity Jacobian at the present state. A planar linkage closed by a point row
// cannot move its points out of its plane; pivots given to a few digits leave an offset there,
// and a position correction that asks for it drives the solver against the loop's own rows,
// which then do work (minitaur's five-bar legs, passive, gained 6 J in 0.8 s).
Eigen::Vector3d World::Impl::unmovable_offset(int a, const Eigen::Vector3d& pa_W, int b, const Eigen::Vector3d& pb_W) {
  // A direction counts as unmovable when its singular value is below 1e-3 of the largest:
  // minitaur's legs, whose axes are parallel to 5 digits, have 4e-5 out of their plane, where
  // closing its 1e-5 m took 0.7 rad of the joints.
  constexpr double kUnmovable = 1e-3;
  gather_q(model, q_all, ff_q);
  fk(model, data, ff_q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> Ja(6, model.nv), Jb(6, model.nv);
  jacobian(model, data, FrameId{a, -1}, Expressed::World, Ja);
  jacobian(model, data, FrameId{b, -1}, Expressed::World, Jb);
  auto point_rows = [](const Eigen::Matrix<double, 6, Eigen::Dynamic>& J, const Eigen::Vector3d& r) {
    const Eigen::Matrix3d rx = detail::skew(r);
    return Eigen::Matrix3Xd(J.topRows<3>() - rx * J.bottomRows<3>());
  };
  const Eigen::Matrix3Xd J = point_rows(Ja, pa_W - data.X_WB[a].translation()) - point_rows(Jb, pb_W - data.X_WB[b].translation());
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(J, Eigen::ComputeFullU);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double largest = sv.size() > 0 ? sv[0] : 0.0;
  Eigen::Vector3d d_null = Eigen::Vector3d::Zero();
  const Eigen::Vector3d d = pa_W - pb_W;
  for (int k = 0; k < 3; ++k) {
    const double s_k = k < sv.size() ? sv[k] : 0.0;
    if (s_k <= kUnmovable * largest) d_null += svd.matrixU().col(k) * svd.matrixU().col(k).dot(d);
  }
  return d_null;
}

void World::Impl::apply_torques() {
  for (Tree& t : trees) t.mb->clearForcesAndTorques();
  tau_all_applied.setZero();
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    for (int c = 0; c < j.nv; ++c) tau_all_applied[j.iv_all + c] = (j.motor < 0 ? tau[j.iv + c] : 0.0) + tau_link[j.iv + c];
  }
  // The springs of elastic joints at the start of the step: on the link, and back on the motor
  // with the actuator's torque.
  for (int k = 0; k < motor_q.size(); ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    const Elastic& e = *j.elastic;
    const double spring = e.stiffness * (motor_q[k] - q_all[j.iq_all]) + e.damping * (motor_v[k] - v_all[j.iv_all]);
    tau_all_applied[j.iv_all] += spring;
    motor_mb(k)->addJointTorque(motor_link(k), tau[j.iv] - spring);
  }
  if (has_losses) add_loss_torques();
  for (const JointInfo& j : model.joints) {
    if (j.type != JointType::Floating) {
      mb_of(j.body)->addJointTorque(link(j.body), tau_all_applied[j.iv_all]);
      continue;
    }
    btMultiBody* mb = mb_of(j.body);
    // The root's generalised force, [force; torque about the body origin] in body axes, as a
    // force at the centre of mass and a torque about it in world axes.
    const Eigen::Matrix3d R = to_eigen(mb->getBaseWorldTransform()).linear() * X_BC[j.body].linear().transpose();
    const Eigen::Vector3d f = R * Eigen::Vector3d(tau_all_applied.segment<3>(j.iv_all));
    const Eigen::Vector3d n_o = R * Eigen::Vector3d(tau_all_applied.segment<3>(j.iv_all + 3));
    mb->addBaseForce(to_bt(f));
    mb->addBaseTorque(to_bt(Eigen::Vector3d(n_o - (R * model.bodies[j.body].com).cross(f))));
  }
}

// Armature and viscous damping, which Bullet's multibody does not have, as joint torques that
// give the step what (M + A) a = tau - h - B v' asks for, with v' = v + dt a the velocity at the
// end of the step (backward Euler in the damping: stable for any damping at any step). klimt's
// M (equal to Bullet's, tests/conformance/sim_dynamics_test.cpp) gives that a, in independent
// coordinates (A and B act on all of them, G = d q_all / d q):
//   (M_rigid + G'AG + dt G'BG) a = G'(tau_all - h_all - B v_all),
// and the torques -A G a - B (v_all + dt G a), added to tau_all, make Bullet's rigid bodies take
// that a. Rows (contacts, limits) act on top of it with the rigid bodies' inertia; the friction
// rows are scaled to what the armature and the damping make of an impulse (below).
void World::Impl::add_loss_torques() {
  gather_q(model, q_all, loss_q);
  crba(model, loss_data, loss_q, loss_M);  // M_rigid + G'AG; also fills G (dqall_dq)
  if (!friction_rows.empty()) {
    // The rigid bodies' M alone (Bullet's), for the friction rows.
    loss_Mr = loss_M;
    if (model.couplings.empty()) {
      loss_Mr.diagonal() -= armature_all;
    } else {
      detail::add_weighted_gram(loss_data.dqall_dq, armature_all, -1.0, loss_Mr);
    }
  }
  loss_a_all.setZero();
  detail::rnea_all(model, loss_data, loss_q, v_all, loss_a_all, options.gravity);  // h_all
  loss_rhs_all = tau_all_applied - loss_data.tau_all - damping_all.cwiseProduct(v_all);
  const double dt = options.dt;
  if (model.couplings.empty()) {
    loss_rhs = loss_rhs_all;
    loss_M.diagonal() += dt * damping_all;
  } else {
    const Eigen::MatrixXd& G = loss_data.dqall_dq;
    loss_rhs.noalias() = G.transpose() * loss_rhs_all;
    detail::add_weighted_gram(G, damping_all, dt, loss_M);
  }
  loss_llt.compute(loss_M);
  if (loss_llt.info() != Eigen::Success) {
    // A massless moving body (Bullet gives it options.min_mass): the damping explicitly.
    tau_all_applied -= damping_all.cwiseProduct(v_all);
    return;
  }
  loss_a = loss_llt.solve(loss_rhs);
  if (model.couplings.empty()) loss_a_all = loss_a;
  else loss_a_all.noalias() = loss_data.dqall_dq * loss_a;
  tau_all_applied -= armature_all.cwiseProduct(loss_a_all) + damping_all.cwiseProduct(v_all + dt * loss_a_all);
  if (friction_rows.empty()) return;
  // A friction row's impulse p changes its joint's velocity by p (M_rigid^-1)_kk in Bullet, by
  // p (M_full^-1)_kk with the armature and the implicit damping (M_full, factored above). Its
  // bound F dt scaled by their ratio makes both the sliding (the deceleration F / m_full) and the
  // sticking (m_full |v| <= F dt) right for the joint on its own.
  loss_llt_r.compute(loss_Mr);
  if (loss_llt_r.info() != Eigen::Success) return;
  for (const auto& [row, joint] : friction_rows) {
    const JointInfo& j = model.joints[joint];
    double scale = 1;
    if (j.iv >= 0) {
      loss_e.setZero();
      loss_e[j.iv] = 1;
      loss_x = loss_llt.solve(loss_e);
      const double full = loss_x[j.iv];
      loss_x = loss_llt_r.solve(loss_e);
      scale = full / loss_x[j.iv];
    }
    row->setMaxAppliedImpulse(j.friction * dt * scale);
  }
}

// Bullet's RK4 and constraint rows do not mix: whenever the solver works on a row of the
// multibody (a gear pair always has one), Bullet drops the RK4 position update and steps the
// positions by Euler with the end velocity (btMultiBodyConstraintSolver resets isPosUpdated), so
// the run drifts as much as Euler does. A passive Panda whose fingers (a gear pair) rest at
// their stops lost 1.4e-3 of its energy in 0.3 s that way, the same arm with its fingers fixed
// 3e-11. So where RK4 meets constraint rows, the rows act in a probe step instead, and the RK4
// step runs without them under the forces they exert.
bool World::Impl::feeds_forward() const {
  if (options.integrator != Integrator::Rk4 || constraints.empty()) return false;
  // The probe steps the whole world: free objects would move twice (and an attached one is held
  // by a row of its own). A floating root is Bullet's base, not a joint of the probe's copy, nor
  // are the rotors of elastic joints in the all-coordinate dynamics.
  for (const auto& o : objects)
    if (o->spec.mass > 0) return false;
  for (const JointInfo& j : model.joints)
    if (j.nq != 1) return false;
  // The rotor links of elastic joints are not in the model's bodies (nor its RNEA).
  return motor_q.size() == 0;
}

// The probe: one Euler step from the present state under the present torques, every row acting
// as Bullet's solver makes it act (its position correction included), gives the constrained
// accelerations a_all = (v1 - v0) / dt. The state is put back; the joint torques that give a_all
// with no row at all, M a_all + h (klimt's all-coordinate RNEA, equal to Bullet's dynamics to
// 1e-12, tests/conformance/sim_dynamics_test.cpp), drive an RK4 step with the rows taken out of
// the world. What those torques, held over the step, miss of the rows' varying forces is O(dt^2)
// of velocity; the next probe sees it as a position error and corrects it.
void World::Impl::rk4_step_with_constraint_forces() {
  apply_torques();
  for (Tree& t : trees) t.mb->useRK4Integration(false);
  world->stepSimulation(options.dt, 0, options.dt);
  for (const JointInfo& j : model.joints) {
    btMultiBody* mb = mb_of(j.body);
    ff_a_all[j.iv_all] = (mb->getJointVel(link(j.body)) - v_all[j.iv_all]) / options.dt;
    mb->setJointPos(link(j.body), q_all[j.iq_all]);
    mb->setJointVel(link(j.body), v_all[j.iv_all]);
  }
  update_transforms();
  gather_q(model, q_all, ff_q);
  detail::rnea_all(model, ff_data, ff_q, v_all, ff_a_all, options.gravity);
  for (Tree& t : trees) t.mb->clearForcesAndTorques();
  for (const JointInfo& j : model.joints) mb_of(j.body)->addJointTorque(link(j.body), ff_data.tau_all[j.iv_all]);
  for (const auto& c : constraints) world->removeMultiBodyConstraint(c.get());
  for (Tree& t : trees) t.mb->useRK4Integration(true);
  world->stepSimulation(options.dt, 0, options.dt);
  for (const auto& c : constraints) world->addMultiBodyConstraint(c.get());
  if (model.couplings.empty()) return;
  // Couplings are functions: the dependent joints are put where their inputs say (a projection
  // of O(dt^3) a step; the probe's position correction alone left 1e-6 rad). Their velocities
  // stay: the next probe makes them agree, and projecting them too would take energy (1e-6 of
  // the Panda's in 0.3 s).
  read_state();
  gather_q(model, q_all, ff_q);
  expand_dependent(model, data, ff_q);
  for (const JointInfo& j : model.joints)
    if (j.iq < 0) mb_of(j.body)->setJointPos(link(j.body), data.q_all[j.iq_all]);
  update_transforms();
}

double World::time() const { return impl_->time; }
long World::steps() const { return impl_->steps; }
const Eigen::VectorXd& World::q_all() const { return impl_->q_all; }
const Eigen::VectorXd& World::v_all() const { return impl_->v_all; }
const Eigen::VectorXd& World::motor_q() const { return impl_->motor_q; }
const Eigen::VectorXd& World::motor_v() const { return impl_->motor_v; }

Eigen::VectorXd World::q() const {
  const Model& m = impl_->model;
  Eigen::VectorXd q(m.nq);
  gather_q(m, impl_->q_all, q);
  return q;
}

Eigen::VectorXd World::v() const {
  const Model& m = impl_->model;
  Eigen::VectorXd v(m.nv);
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    v.segment(j.iv, j.nv) = impl_->v_all.segment(j.iv_all, j.nv);
  }
  return v;
}

Eigen::Isometry3d World::body_pose(int body) const {
  const Impl& s = *impl_;
  detail::check_index("World::body_pose", "body", "bodies", body, static_cast<long>(s.model.bodies.size()), &s.model);
  return to_eigen(s.link_transform(body)) * s.X_BC[body].inverse();
}

double World::coupling_residual() const {
  Impl& s = *impl_;
  double worst = 0;
  s.data.q_all = s.q_all;
  for (int c = 0; c < static_cast<int>(s.model.couplings.size()); ++c) {
    const double f = evaluate_coupling(s.model, s.data, c);
    worst = std::max(worst, std::abs(s.q_all[s.model.joints[s.model.couplings[c].joint].iq_all] - f));
  }
  return worst;
}

double World::closure_residual() const {
  Impl& s = *impl_;
  double worst = 0;
  for (const Impl::PointClosure& c : s.point_closures)
    worst = std::max(worst, (body_pose(c.body_a) * c.p_A - body_pose(c.body_b) * c.p_B).norm());
  if (s.model.closures.empty()) return worst;
  s.data.q_all = s.q_all;
  fk_from_all(s.model, s.data);
  for (int c = 0; c < static_cast<int>(s.model.closures.size()); ++c)
    worst = std::max(worst, loop_closure_residual(s.model, s.data, c));
  return worst;
}

// Bullet's own link velocities (base first, then the links) in each link's inertia frame, at its
// centre of mass, from link caches brought up to the present joint positions first.
void World::Impl::link_velocities() {
  for (Tree& t : trees) {
    t.mb->forwardKinematics(scratch_q, scratch_m);
    t.mb->compTreeLinkVelocities(t.omega.data(), t.vel.data());
  }
}

double World::energy() const {
  Impl& s = *impl_;
  s.link_velocities();
  const Eigen::Vector3d g = s.options.gravity;
  double e = 0;
  for (int i = 0; i < static_cast<int>(s.model.bodies.size()); ++i) {
    const Eigen::Vector3d w = s.omega(i), v = s.velocity(i);
    const Eigen::Vector3d p = to_eigen(s.link_transform(i).getOrigin());
    e += 0.5 * s.mass[i] * v.squaredNorm() + 0.5 * w.dot(s.inertia[i].cwiseProduct(w)) - s.mass[i] * g.dot(p);
  }
  // The motors spin (their centres stay put or move across gravity) and their springs store energy.
  for (int k = 0; k < s.motor_q.size(); ++k) {
    const JointInfo& j = s.model.joints[s.model.motors[k]];
    const double stretch = s.motor_q[k] - s.q_all[j.iq_all];
    e += 0.5 * s.motor_inertia[k] * s.motor_v[k] * s.motor_v[k] + 0.5 * j.elastic->stiffness * stretch * stretch;
  }
  for (const auto& o : s.objects) {
    if (o->spec.mass <= 0) continue;
    const btRigidBody& b = *o->body;
    const Eigen::Vector3d v = to_eigen(b.getLinearVelocity());
    const Eigen::Vector3d w = to_eigen(b.getWorldTransform().getBasis().transpose() * b.getAngularVelocity());
    e += 0.5 * o->spec.mass * v.squaredNorm() + 0.5 * w.dot(o->inertia.cwiseProduct(w)) -
         o->spec.mass * g.dot(to_eigen(b.getWorldTransform().getOrigin()));
  }
  return e;
}

World::Momentum World::momentum() const { return momentum(impl_->all_bodies); }

World::Momentum World::momentum(const std::vector<int>& bodies) const {
  Impl& s = *impl_;
  s.link_velocities();
  double total = 0;
  Eigen::Matrix3d I_c;
  return s.momentum_of(bodies, total, I_c);
}

World::Momentum World::Impl::momentum_of(const std::vector<int>& bodies, double& total, Eigen::Matrix3d& I_c) const {
  Momentum out;
  total = 0;
  for (int i : bodies) {
    out.com += mass[i] * to_eigen(link_transform(i).getOrigin());
    total += mass[i];
  }
  if (total > 0) out.com /= total;
  I_c.setZero();
  for (int i : bodies) {
    const btTransform X = link_transform(i);
    const Eigen::Matrix3d R = to_eigen(X).linear();
    const Eigen::Vector3d w = omega(i), v = R * velocity(i), r = to_eigen(X.getOrigin()) - out.com;
    out.p += mass[i] * v;
    out.L += r.cross(mass[i] * v) + R * inertia[i].cwiseProduct(w);
    I_c += R * inertia[i].asDiagonal() * R.transpose() + mass[i] * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
  }
  return out;
}

// Whether anything outside a free tree pushed it in the last step: a contact with another body,
// an attached object, a closure to another tree, a wrench on its root, or the rotors of elastic
// joints (links that momentum_of does not count).
bool World::Impl::pushed_from_outside(int t) {
  const btMultiBody* mb = trees[t].mb.get();
  for (int k = 0; k < static_cast<int>(motor_tree.size()); ++k)
    if (motor_tree[k] == t) return true;
  for (const auto& o : objects)
    if (o->attachment && o->attachment->getMultiBodyA() == mb) return true;
  for (const PointClosure& c : point_closures)
    if ((where.tree[c.body_a] == t) != (where.tree[c.body_b] == t)) return true;
  const JointInfo& root = model.joints[model.bodies[trees[t].floating_root].joint];
  if (!tau_all_applied.segment<6>(root.iv_all).isZero(0.0)) return true;
  const auto in_tree = [&](const btCollisionObject* o) {
    return o->getUserIndex2() == kKindLink && o->getUserIndex() < static_cast<int>(model.bodies.size()) &&
           where.tree[o->getUserIndex()] == t;
  };
  for (int k = 0; k < dispatcher.getNumManifolds(); ++k) {
    const btPersistentManifold* m = dispatcher.getInternalManifoldPointer()[k];
    if (m->getNumContacts() > 0 && in_tree(m->getBody0()) != in_tree(m->getBody1())) return true;
  }
  return false;
}

// Bullet integrates a free multibody with semi-implicit Euler, which does not keep its momentum:
// a free chain in zero gravity whose joints move gained 2.1e-4 of its linear momentum in a
// second (FloatingSim.WithoutGravityMomentumIsKept). Where nothing outside the tree pushed it,
// its linear momentum changes by gravity's impulse alone and its angular momentum about its
// centre of mass not at all; a rigid twist added to its base (every link moves with it, the
// joint velocities stay) takes off what the step got wrong: dv = dp / m, dw = I_c^-1 dL.
void World::Impl::keep_free_momentum() {
  bool measured = false;
  for (int t = 0; t < static_cast<int>(trees.size()); ++t) {
    Tree& tree = trees[t];
    if (tree.floating_root < 0) continue;
    if (!measured) link_velocities();
    measured = true;
    double total = 0;
    Eigen::Matrix3d I_c;
    const Momentum now = momentum_of(tree.bodies, total, I_c);
    if (!tree.momentum_known || pushed_from_outside(t) || !(total > 0)) {
      tree.p = now.p;
      tree.L = now.L;
      tree.momentum_known = true;
      continue;
    }
    tree.p += total * options.gravity * options.dt;
    const Eigen::Vector3d dw = I_c.ldlt().solve(Eigen::Vector3d(tree.L - now.L));
    const Eigen::Vector3d dv = (tree.p - now.p) / total;
    btMultiBody* mb = tree.mb.get();
    const Eigen::Vector3d x_base = to_eigen(mb->getBaseWorldTransform().getOrigin());
    mb->setBaseOmega(mb->getBaseOmega() + to_bt(dw));
    mb->setBaseVel(mb->getBaseVel() + to_bt(Eigen::Vector3d(dv + dw.cross(x_base - now.com))));
  }
}

const std::vector<Contact>& World::contacts() const {
  // Built on demand from the manifolds of the last step: stepping itself stays allocation-free.
  impl_->collect_contacts();
  return impl_->contacts;
}
World::Stats World::stats() const { return impl_->stats; }

}  // namespace klimt::sim

#include "sim/world_access.hpp"

namespace klimt::sim {

btMultiBodyDynamicsWorld* WorldAccess::bullet_world(World& world) { return world.impl_->world.get(); }
int WorldAccess::overlapping_pairs(World& world) {
  return world.impl_->broadphase.getOverlappingPairCache()->getNumOverlappingPairs();
}
btMultiBody* WorldAccess::multibody(World& world, int tree) {
  auto& trees = world.impl_->trees;
  if (tree < 0 || tree >= static_cast<int>(trees.size()))
    throw Error("WorldAccess::multibody: no tree " + std::to_string(tree) + ", the world has " + std::to_string(trees.size()));
  return trees[tree].mb.get();
}

}  // namespace klimt::sim
