// sim::World, built: a Model compiled into one btMultiBody, with its colliders, coupling,
// loop-closure and limit constraints, the ground and free objects (the state, the step and
// what is read back: world_step.cpp).

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyFixedConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <BulletDynamics/Featherstone/btMultiBodyPoint2Point.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "sim/collision_query.hpp"
#include "sim/constraints.hpp"
#include "sim/world_impl.hpp"

namespace klimt::sim {


const char* to_string(Integrator integrator) { return integrator == Integrator::Rk4 ? "rk4" : "euler"; }

Integrator parse_integrator(const std::string& text) {
  if (text == "euler") return Integrator::Euler;
  if (text == "rk4") return Integrator::Rk4;
  throw Error("simulation: unknown integrator '" + text + "' (expected euler or rk4)");
}


void World::Impl::build_multibody() {
  const int n = static_cast<int>(model.bodies.size());
  const int motors = static_cast<int>(model.motors.size());
  // The trees: a body attached to the world starts one, every other body is in its parent's
  // (compile orders parents first). Trees that a coupling joins (two gear wheels on the ground)
  // share one multibody: a coupling's row acts inside one. A floating joint is simulated as its
  // tree's free base, so it must be on a body attached to the world.
  std::vector<int> root(n);
  for (int i = 0; i < n; ++i) root[i] = model.bodies[i].parent < 0 ? i : root[model.bodies[i].parent];
  std::vector<int> joined(n);  // union-find over the roots
  for (int i = 0; i < n; ++i) joined[i] = i;
  const auto find = [&](int r) {
    while (joined[r] != r) r = joined[r] = joined[joined[r]];
    return r;
  };
  const auto floating = [&](int body) {
    const int j = model.bodies[body].joint;
    return j >= 0 && model.joints[j].type == JointType::Floating;
  };
  for (const Coupling& cp : model.couplings)
    for (int input : cp.inputs) {
      const int a = find(root[model.joints[cp.joint].body]), b = find(root[model.joints[input].body]);
      if (a == b) continue;
      if (floating(a) || floating(b))
        throw Error(model.source + ": joint '" + model.joints[cp.joint].name + "' follows joint '" + model.joints[input].name +
                    "' of another robot, and one of them is free (a floating root): such a coupling cannot be simulated");
      joined[std::max(a, b)] = std::min(a, b);
    }
  where.tree.assign(n, -1);
  where.link.assign(n, -1);
  std::vector<int> tree_of_root(n, -1);
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[i];
    const int r = find(root[i]);
    if (tree_of_root[r] < 0) {
      tree_of_root[r] = static_cast<int>(trees.size());
      trees.emplace_back();
    }
    where.tree[i] = tree_of_root[r];
    if (b.parent < 0) ++trees[where.tree[i]].roots;
    if (!floating(i)) continue;
    const JointInfo& j = model.joints[b.joint];
    if (b.parent >= 0)
      throw Error(model.source + ": joint '" + j.name + "': a floating joint is simulated only on a link attached to the world (the root of a robot), not under link '" +
                  model.bodies[b.parent].name + "'");
    if (!(b.mass > 0) || !(b.inertia.diagonal().array() > 0).all())
      throw Error(model.source + ": link '" + b.name + "': a floating base needs a mass and an inertia of its own (give it 'inertial'), got mass " +
                  format_number(b.mass));
    trees[where.tree[i]].floating_root = i;
  }
  for (int i = 0; i < n; ++i)
    if (trees[where.tree[i]].floating_root != i) where.link[i] = trees[where.tree[i]].links++;
  motor_tree.assign(motors, -1);
  motor_links.assign(motors, -1);
  for (int k = 0; k < motors; ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    Tree& t = trees[where.tree[j.body]];
    if (t.floating_root >= 0)
      throw Error(model.source + ": joint '" + j.name + "': elastic joints on a floating robot cannot be simulated yet");
    motor_tree[k] = where.tree[j.body];
    motor_links[k] = t.links++;
  }
  // A fixed, massless base at the world origin: every root body of the tree hangs from it by its
  // b_att; so do the motors of its elastic joints, after the bodies. A floating tree's base is its
  // root body.
  for (Tree& t : trees) {
    t.mb = std::make_unique<btMultiBody>(t.links, 0.0, btVector3(0, 0, 0), /*fixedBase=*/t.floating_root < 0,
                                         /*canSleep=*/false);
    t.mb->setBaseWorldTransform(btTransform::getIdentity());
    t.omega.resize(t.links + 1);
    t.vel.resize(t.links + 1);
  }
  X_BC.assign(n, Eigen::Isometry3d::Identity());
  mass.assign(n, 0);
  all_bodies.resize(n);
  for (int i = 0; i < n; ++i) {
    all_bodies[i] = i;
    trees[where.tree[i]].bodies.push_back(i);
  }
  inertia.assign(n, Eigen::Vector3d::Zero());

  // A moving body that carries no mass at all, itself or beyond it, would make Bullet's
  // articulated inertia singular: it gets options.min_mass. Others keep their mass exactly
  // (massless frames on fixed joints merge into their parent), so that klimt's dynamics and
  // Bullet's agree.
  std::vector<double> subtree(n, 0);
  for (int i = n - 1; i >= 0; --i) {
    subtree[i] += model.bodies[i].mass;
    if (model.bodies[i].parent >= 0) subtree[model.bodies[i].parent] += subtree[i];
  }
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[i];
    // Principal axes of the inertia, right-handed.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(b.inertia);
    Eigen::Matrix3d R_BC = eig.eigenvectors();
    if (R_BC.determinant() < 0) R_BC.col(2) = -R_BC.col(2);
    Eigen::Vector3d moments = eig.eigenvalues();
    if (b.inertia.isZero(0)) R_BC.setIdentity();
    X_BC[i].linear() = R_BC;
    X_BC[i].translation() = b.com;
    const bool needs_mass = b.joint >= 0 && subtree[i] <= 0;
    mass[i] = needs_mass ? options.min_mass : b.mass;
    if (mass[i] > 0)
      for (int k = 0; k < 3; ++k) moments[k] = std::max(moments[k], options.min_inertia);
    else
      moments.setZero();
    inertia[i] = moments;

    const Eigen::Isometry3d X_PCp = b.parent < 0 ? Eigen::Isometry3d::Identity() : X_BC[b.parent];
    // At q = 0 the body frame is the joint frame: X_CpC = X_PCp^-1 X_PJ X_BC.
    const Eigen::Isometry3d X_CpC = X_PCp.inverse() * b.X_PJ * X_BC[i];
    const btQuaternion rot_parent_to_this = to_bt_quat(X_CpC.linear().transpose());
    const Eigen::Vector3d p_CpPivot = X_PCp.inverse() * Eigen::Vector3d(b.X_PJ.translation());
    const btVector3 parent_com_to_pivot = to_bt(p_CpPivot);
    const btVector3 pivot_to_com = to_bt(Eigen::Vector3d(R_BC.transpose() * b.com));
    btMultiBody* mb = mb_of(i);
    if (link(i) < 0) {
      mb->setBaseMass(mass[i]);
      mb->setBaseInertia(to_bt(moments));
      continue;
    }
    const int parent = b.parent < 0 ? -1 : link(b.parent);  // -1: the base
    if (b.joint < 0) {
      mb->setupFixed(link(i), mass[i], to_bt(moments), parent, rot_parent_to_this, parent_com_to_pivot, pivot_to_com, true);
    } else {
      const JointInfo& j = model.joints[b.joint];
      const btVector3 axis = to_bt(Eigen::Vector3d(R_BC.transpose() * j.axis));
      if (j.type == JointType::Prismatic)
        mb->setupPrismatic(link(i), mass[i], to_bt(moments), parent, rot_parent_to_this, axis, parent_com_to_pivot,
                           pivot_to_com, true);
      else
        mb->setupRevolute(link(i), mass[i], to_bt(moments), parent, rot_parent_to_this, axis, parent_com_to_pivot,
                          pivot_to_com, true);
    }
  }
  add_motors();
  for (Tree& t : trees) {
    btMultiBody* mb = t.mb.get();
    // Bullet's defaults are not physical: no damping, no speed clamp below the divergence check.
    mb->setLinearDamping(0);
    mb->setAngularDamping(0);
    mb->setMaxCoordinateVelocity(options.max_joint_velocity);
    mb->setMaxAppliedImpulse(kMaxImpulse);
    mb->setUseGyroTerm(true);
    mb->useRK4Integration(options.integrator == Integrator::Rk4);
    // Bullet checks pairs of one multibody only with self-collision on (and never parent and
    // child); the group bits of add_colliders() then say which pairs (robots joined by a
    // coupling collide with each other).
    mb->setHasSelfCollision(options.self_collision || t.roots > 1);
    mb->finalizeMultiDof();
    world->addMultiBody(mb);
    stats.links += t.links;
  }
  stats.multibodies = static_cast<int>(trees.size());
  stats.motors = motors;
}

// Each motor is a rotor on the fixed base (a slider for a prismatic joint) carrying the motor
// inertia about (along) its own axis: its kinetic energy is that of its own spin alone, as in
// Spong's model, and gravity does no work on it (the rotor's centre of mass is on its axis, the
// slider moves across gravity).
void World::Impl::add_motors() {
  motor_inertia = Eigen::VectorXd::Zero(static_cast<int>(model.motors.size()));
  for (int k = 0; k < static_cast<int>(model.motors.size()); ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    btMultiBody* mb = motor_mb(k);
    const int link = motor_link(k);
    const double J = j.elastic->motor_inertia;
    motor_inertia[k] = J;
    const btQuaternion identity(0, 0, 0, 1);
    const btVector3 zero(0, 0, 0);
    if (j.type == JointType::Prismatic) {
      const Eigen::Vector3d g = options.gravity;
      // Any direction across gravity (x when there is none).
      Eigen::Vector3d axis = g.norm() > 0 ? g.unitOrthogonal() : Eigen::Vector3d::UnitX();
      const double i = options.min_inertia;
      mb->setupPrismatic(link, J, btVector3(i, i, i), -1, identity, to_bt(axis), zero, zero, true);
    } else {
      const double i = options.min_inertia;
      mb->setupRevolute(link, options.min_mass, btVector3(i, i, J), -1, identity, btVector3(0, 0, 1), zero, zero,
                        true);
    }
  }
}

// The explicit spring is stable under semi-implicit Euler while omega dt < 2; klimt asks for
// omega dt <= 1 (a frequency warp below 5 %) at the stiffest estimate: the motor against its
// link's own inertia at the initial pose.
void World::Impl::check_springs() const {
  if (model.motors.empty()) return;
  Data d(model);
  Eigen::MatrixXd M(model.nv, model.nv);
  crba(model, d, model.q_initial, M);
  const double dt = options.dt;
  for (int k : model.motors) {
    const JointInfo& j = model.joints[k];
    const Elastic& e = *j.elastic;
    const double inv = 1 / e.motor_inertia + 1 / std::max(M(j.iv, j.iv), options.min_inertia);
    const double omega = std::sqrt(e.stiffness * inv);
    if (omega * dt > 1)
      throw Error(model.source + ": joint '" + j.name + "': elastic: the spring (stiffness " +
                  format_number(e.stiffness) + ", motor inertia " + format_number(e.motor_inertia) + ") rings at " +
                  format_number(omega) + " rad/s, too fast for the step " + format_number(dt) + " s (omega dt = " +
                  format_number(omega * dt) + " > 1): take a step of at most " + format_number(1 / omega) + " s");
    if (e.damping * inv * dt > 1)
      throw Error(model.source + ": joint '" + j.name + "': elastic: the damping " + format_number(e.damping) +
                  " is too strong for the step " + format_number(dt) + " s (explicit, it needs damping * dt * (1/J_motor + 1/J_link) <= 1)");
  }
}

void World::Impl::add_colliders() {
  const int n = static_cast<int>(model.bodies.size());
  // The tree of every body (its root's index among the roots) and the trees' bits.
  std::vector<int> tree_bit(n, 0);
  int all_trees = 0, roots = 0;
  for (int i = 0; i < n; ++i) {
    const int p = model.bodies[i].parent;
    tree_bit[i] = p < 0 ? 1 << (kFirstTreeBit + std::min(roots++, kTreeBits - 1)) : tree_bit[p];
    all_trees |= tree_bit[i];
    // A free robot stands on the ground whatever the option says (robots on fixed bases stand on
    // it without touching it, unless ground_touches_robot).
    if (trees[where.tree[i]].floating_root >= 0) floating_trees |= tree_bit[i];
  }
  colliders.resize(n);
  for (int i = 0; i < n; ++i) {
    const int own = tree_bit[i];
    const bool on_ground = options.ground_touches_robot || (own & floating_trees) != 0;
    const int mask = kObjectGroup | (all_trees & ~own) | (options.self_collision ? own : 0) | (on_ground ? kGroundGroup : 0);
    const Body& b = model.bodies[i];
    // Collision geometry, or the visual geometry where a link gives none.
    const std::vector<Geometry>& geometry = !model.collision[i].empty() ? model.collision[i] : model.visual[i];
    btCompoundShape* compound = shapes.compound();
    for (const Geometry& g : geometry)
      shapes.add(compound, to_bt(X_BC[i].inverse() * g.origin.transform()), g, model.source + ": link '" + b.name + "'");
    const bool has_shape = compound->getNumChildShapes() > 0;
    if (!has_shape) compound->addChildShape(btTransform::getIdentity(), shapes.placeholder());
    btMultiBody* mb = mb_of(i);
    auto collider = std::make_unique<btMultiBodyLinkCollider>(mb, link(i));
    collider->setCollisionShape(compound);
    collider->setFriction(options.link_friction);
    collider->setUserIndex(i);
    collider->setUserIndex2(kKindLink);
    // A link without geometry still needs a collider (constraints on it act only then), but one
    // that touches nothing.
    world->addCollisionObject(collider.get(), kRobotGroup | own, has_shape ? mask : 0);
    if (link(i) < 0) mb->setBaseCollider(collider.get());
    else mb->getLink(link(i)).m_collider = collider.get();
    colliders[i] = std::move(collider);
  }
  // The motors touch nothing.
  for (int k = 0; k < static_cast<int>(model.motors.size()); ++k) {
    btCompoundShape* compound = shapes.compound();
    compound->addChildShape(btTransform::getIdentity(), shapes.placeholder());
    auto collider = std::make_unique<btMultiBodyLinkCollider>(motor_mb(k), motor_link(k));
    collider->setCollisionShape(compound);
    collider->setUserIndex(n + k);
    collider->setUserIndex2(0);  // not a body of the model (it collides with nothing anyway)
    world->addCollisionObject(collider.get(), kRobotGroup, 0);
    motor_mb(k)->getLink(motor_link(k)).m_collider = collider.get();
    colliders.push_back(std::move(collider));
  }
  stats.colliders = static_cast<int>(colliders.size());
}

// The pairs of a robot's own links that self-collision leaves out: those that touch in the
// initial configuration (a gripper's base in its flange, the shells of one wrist: always touching,
// they would push the robot apart), found with the same shapes, and those the options list.
void World::Impl::set_up_self_collision() {
  const int n = static_cast<int>(model.bodies.size());
  if (!options.self_collision) return;
  self_ignore = self_collision_ignored(model, options);
  for (int i = 0; i < n; ++i)
    for (int k = i + 1; k < n; ++k) stats.self_collision_ignored += self_ignore[i * n + k];
  self_filter.ignore = &self_ignore;
  self_filter.bodies = n;
  broadphase.getOverlappingPairCache()->setOverlapFilterCallback(&self_filter);
}

// The links of a loop closed after the world was built leave self-collision (exclude_loop):
// their pairs that Bullet's broadphase holds already go with their colliders' proxies.
void World::Impl::ignore_loop(int body_a, int body_b) {
  const size_t n = model.bodies.size();
  const std::vector<char> before = self_ignore;
  exclude_loop(model, body_a, body_b, self_ignore);
  std::vector<char> touched(n, 0);
  for (size_t i = 0; i < n; ++i)
    for (size_t k = i + 1; k < n; ++k)
      if (self_ignore[i * n + k] && !before[i * n + k]) {
        ++stats.self_collision_ignored;
        touched[i] = touched[k] = 1;
      }
  for (size_t i = 0; i < n; ++i)
    if (touched[i]) world->refreshBroadphaseProxy(colliders[i].get());
}

// Every pair self-collision tests gets its collision algorithm now, not in the step where the
// two links' boxes first meet (KeptPairs).
void World::Impl::keep_self_pairs() {
  if (!options.self_collision) return;
  const int n = static_cast<int>(model.bodies.size());
  for (int i = 0; i < n; ++i)
    for (int k = i + 1; k < n; ++k) {
      const btCollisionObject* a = colliders[i].get();
      const btCollisionObject* b = colliders[k].get();
      const bool shaped = a->getBroadphaseHandle()->m_collisionFilterMask != 0 && b->getBroadphaseHandle()->m_collisionFilterMask != 0;
      if (where.tree[i] != where.tree[k] || !shaped || self_ignore[i * n + k] || !a->checkCollideWith(b)) continue;
      kept_pairs->keep(a, b);
    }
  // Room for every manifold they can hold, and as many again for objects and the ground.
  dispatcher.reserve_manifolds(2 * kept_pairs->child_pairs() + 64);
}

void World::Impl::add_constraints() {
  // Dependent joints: a gear for q = m x + offset, klimt's coupling row for expressions.
  for (int c = 0; c < static_cast<int>(model.couplings.size()); ++c) {
    const Coupling& cp = model.couplings[c];
    const int follower_body = model.joints[cp.joint].body;  // its inputs are in its multibody
    btMultiBody* mb = mb_of(follower_body);
    const int follower = link(follower_body);
    if (cp.linear) {
      const int leader = link(model.joints[cp.inputs[0]].body);
      auto gear = std::make_unique<btMultiBodyGearConstraint>(mb, follower, mb, leader, btVector3(0, 0, 0),
                                                              btVector3(0, 0, 0), btMatrix3x3::getIdentity(),
                                                              btMatrix3x3::getIdentity());
      // Bullet holds qA' + ratio qB' = 0 and qA + ratio qB = target.
      gear->setGearRatio(-cp.multiplier);
      gear->setRelativePositionTarget(cp.offset);
      gear->setErp(options.constraint_erp);
      add_constraint(std::move(gear));
      ++stats.gear_constraints;
    } else {
      auto row = std::make_unique<CouplingConstraint>(mb, model, where, data, c, options.constraint_erp);
      add_constraint(std::move(row));
      ++stats.coupling_constraints;
    }
  }
  // Loop closures: the second attachment's point (and frame) on body a meets body b's joint.
  for (const LoopClosure& lc : model.closures) {
    // Body b's joint sits at its body frame's origin.
    const Eigen::Isometry3d X_CbJ = X_BC[lc.body_b].inverse();
    if (lc.body_a < 0) {
      // Against the world: the closure frame is a world pose.
      std::unique_ptr<btMultiBodyConstraint> con;
      if (lc.fixed)
        con = std::make_unique<btMultiBodyFixedConstraint>(mb_of(lc.body_b), link(lc.body_b), nullptr, to_bt(Eigen::Vector3d(X_CbJ.translation())),
                                                           to_bt(Eigen::Vector3d(lc.X_AF.translation())),
                                                           to_bt(Eigen::Matrix3d(X_CbJ.linear())),
                                                           to_bt(Eigen::Matrix3d(lc.X_AF.linear())));
      else
        con = std::make_unique<btMultiBodyPoint2Point>(mb_of(lc.body_b), link(lc.body_b), nullptr,
                                                       to_bt(Eigen::Vector3d(X_CbJ.translation())),
                                                       to_bt(Eigen::Vector3d(lc.X_AF.translation())));
      add_constraint(std::move(con));
    } else {
      const Eigen::Isometry3d X_CaF = X_BC[lc.body_a].inverse() * lc.X_AF;
      std::unique_ptr<btMultiBodyConstraint> con;
      if (lc.fixed)
        con = std::make_unique<btMultiBodyFixedConstraint>(mb_of(lc.body_a), link(lc.body_a), mb_of(lc.body_b), link(lc.body_b),
                                                           to_bt(Eigen::Vector3d(X_CaF.translation())),
                                                           to_bt(Eigen::Vector3d(X_CbJ.translation())),
                                                           to_bt(Eigen::Matrix3d(X_CaF.linear())),
                                                           to_bt(Eigen::Matrix3d(X_CbJ.linear())));
      else
        con = std::make_unique<btMultiBodyPoint2Point>(mb_of(lc.body_a), link(lc.body_a), mb_of(lc.body_b), link(lc.body_b),
                                                       to_bt(Eigen::Vector3d(X_CaF.translation())),
                                                       to_bt(Eigen::Vector3d(X_CbJ.translation())));
      add_constraint(std::move(con));
    }
    ++stats.closure_constraints;
  }
  // Position limits of the independent joints (dependent ones follow their couplings).
  for (const JointInfo& j : model.joints) {
    if (j.iv < 0 || !(std::isfinite(j.lower) || std::isfinite(j.upper))) continue;
    const double lower = std::isfinite(j.lower) ? j.lower : -1e9, upper = std::isfinite(j.upper) ? j.upper : 1e9;
    auto limit = std::make_unique<JointLimitConstraint>(mb_of(j.body), link(j.body), lower, upper);
    add_constraint(std::move(limit));
    ++stats.limit_constraints;
  }
  // Coulomb friction: a row that asks for rest, with at most the friction's impulse. It sticks the
  // joint while the other forces stay below the friction and slides it against the friction
  // otherwise, implicitly (a torque -friction sign(v) would chatter about rest).
  for (const JointInfo& j : model.joints) {
    if (!(j.friction > 0)) continue;
    auto row = std::make_unique<btMultiBodyJointMotor>(mb_of(j.body), link(j.body), 0.0, j.friction * options.dt);
    row->finalizeMultiDof();
    friction_rows.emplace_back(row.get(), static_cast<int>(&j - model.joints.data()));
    world->addMultiBodyConstraint(row.get());
    constraints.push_back(std::move(row));
    ++stats.friction_constraints;
  }
}

void World::Impl::set_up_losses() {
  const int nv_all = model.nv_all, nv = model.nv;
  damping_all = Eigen::VectorXd::Zero(nv_all);
  armature_all = Eigen::VectorXd::Zero(nv_all);
  for (const JointInfo& j : model.joints) {
    if (j.nv != 1) continue;
    damping_all[j.iv_all] = options.joint_damping ? *options.joint_damping : j.damping;
    armature_all[j.iv_all] = j.armature;
  }
  has_losses = damping_all.any() || armature_all.any();
  loss_q = Eigen::VectorXd::Zero(model.nq);
  loss_rhs_all = Eigen::VectorXd::Zero(nv_all);
  loss_a_all = Eigen::VectorXd::Zero(nv_all);
  tau_all_applied = Eigen::VectorXd::Zero(nv_all);
  loss_rhs = Eigen::VectorXd::Zero(nv);
  loss_a = Eigen::VectorXd::Zero(nv);
  loss_M = Eigen::MatrixXd::Zero(nv, nv);
  loss_Mr = Eigen::MatrixXd::Zero(nv, nv);
  // Factored once here so that the steps' factorisations find their storage (LLT(n) leaves its
  // status unset, which UBSan reports when it is moved).
  loss_llt.compute(Eigen::MatrixXd::Identity(nv, nv));
  loss_llt_r.compute(Eigen::MatrixXd::Identity(nv, nv));
  loss_e = Eigen::VectorXd::Zero(nv);
  loss_x = Eigen::VectorXd::Zero(nv);
}

void World::Impl::add_ground() {
  if (!options.ground) return;
  ground_shape = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), options.ground_height);
  btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, ground_shape.get());
  ground = std::make_unique<btRigidBody>(info);
  ground->setFriction(options.ground_friction);
  ground->setUserIndex(0);
  ground->setUserIndex2(kKindGround);
  // The robots stand on the ground: their links do not collide with it, unless asked to or free.
  world->addRigidBody(ground.get(), kGroundGroup, kObjectGroup | (options.ground_touches_robot ? kRobotGroup : floating_trees));
}

World::World(const Model& model, const WorldOptions& options) : impl_(std::make_unique<Impl>(model, options)) {
  Impl& s = *impl_;
  if (!(options.dt > 0) || !std::isfinite(options.dt))
    throw Error("simulation: dt must be positive, got " + format_number(options.dt));
  if (!options.gravity.allFinite()) throw Error("simulation: gravity must be finite");
  s.world = std::make_unique<DynamicsWorld>(&s.dispatcher, &s.broadphase, &s.solver, &s.config);
  s.world->setGravity(to_bt(options.gravity));
  btContactSolverInfo& info = s.world->getSolverInfo();
  info.m_numIterations = options.solver_iterations;
  // Bullet stops iterating only when the squared velocity residual of the rows is at most this;
  // at its default 0 every step ran all solver_iterations, even for rows solved after the first
  // (a gear or a single limit row: a sweep solves it exactly), which was most of a step of the
  // Panda with its hand (klimt-compare's sim_ptp). 1e-24 is a residual of 1e-12 rad/s: the
  // Robotiq's five mimic rows keep its pads parallel to 1e-15 rad (sim_test), and below about
  // 1e-30 rounding never lets the sweeps get there (every step runs all iterations again).
  info.m_leastSquaresResidualThreshold = 1e-24;
  info.m_erp = options.constraint_erp;
  info.m_erp2 = options.constraint_erp;
  info.m_timeStep = options.dt;
  s.check_springs();
  s.build_multibody();
  s.kept_pairs = std::make_unique<KeptPairs>(s.dispatcher, s.config, static_cast<int>(model.bodies.size()), kKindLink);
  s.set_up_self_collision();
  s.add_colliders();
  s.keep_self_pairs();
  s.add_constraints();
  s.set_up_losses();
  s.add_ground();
  // Collision detection only where something can touch: the robots of a work cell each other, a
  // robot itself, the ground where it touches the robot, objects (add_object turns it on).
  int roots = 0;
  for (const Body& b : model.bodies) roots += b.parent < 0;
  s.world->detect_collisions =
      roots > 1 || options.self_collision || (options.ground && (options.ground_touches_robot || s.floating_trees != 0));
  s.q_all = Eigen::VectorXd::Zero(model.nq_all);
  s.v_all = Eigen::VectorXd::Zero(model.nv_all);
  s.tau = Eigen::VectorXd::Zero(model.nv);
  s.tau_link = Eigen::VectorXd::Zero(model.nv);
  s.motor_q = Eigen::VectorXd::Zero(static_cast<int>(model.motors.size()));
  s.motor_v = s.motor_q;
  set_state(model.q_initial, Eigen::VectorXd::Zero(model.nv));
}

World::~World() {
  Impl& s = *impl_;
  for (auto& o : s.objects)
    if (o->attachment) s.world->removeMultiBodyConstraint(o->attachment.get());
  for (auto& c : s.constraints) s.world->removeMultiBodyConstraint(c.get());
  for (auto& o : s.objects) s.world->removeRigidBody(o->body.get());
  if (s.ground) s.world->removeRigidBody(s.ground.get());
  for (auto& c : s.colliders) s.world->removeCollisionObject(c.get());
  for (auto& t : s.trees) s.world->removeMultiBody(t.mb.get());
}

const Model& World::model() const { return impl_->model; }
const WorldOptions& World::options() const { return impl_->options; }

int World::add_object(const ObjectSpec& spec) {
  Impl& s = *impl_;
  const std::string context = "object '" + spec.name + "'";
  if (spec.name.empty()) throw Error("object: a name is required");
  if (object_index(spec.name) >= 0) throw Error(context + ": the name is taken");
  if (!(spec.mass >= 0) || !std::isfinite(spec.mass))
    throw Error(context + ": mass must be zero (static) or positive, got " + format_number(spec.mass));
  if (!(spec.friction >= 0) || !std::isfinite(spec.friction))
    throw Error(context + ": friction must not be negative, got " + format_number(spec.friction));
  if (!spec.pose.matrix().allFinite()) throw Error(context + ": the pose is not finite");
  s.world->detect_collisions = true;
  auto o = std::make_unique<Impl::Object>();
  o->spec = spec;
  btCollisionShape* shape = s.shapes.make(spec.geometry, context);
  btVector3 inertia(0, 0, 0);
  if (spec.mass > 0) shape->calculateLocalInertia(spec.mass, inertia);
  o->inertia = to_eigen(inertia);
  o->motion = std::make_unique<btDefaultMotionState>(to_bt(spec.pose));
  btRigidBody::btRigidBodyConstructionInfo info(spec.mass, o->motion.get(), shape, inertia);
  info.m_friction = spec.friction;
  info.m_restitution = spec.restitution;
  info.m_rollingFriction = 0;
  info.m_linearDamping = 0;
  info.m_angularDamping = 0;
  o->body = std::make_unique<btRigidBody>(info);
  o->body->setActivationState(DISABLE_DEACTIVATION);
  o->body->setUserIndex(static_cast<int>(s.objects.size()));
  o->body->setUserIndex2(kKindObject);
  s.world->addRigidBody(o->body.get(), kObjectGroup, kRobotGroup | kObjectGroup | kGroundGroup);
  s.objects.push_back(std::move(o));
  return static_cast<int>(s.objects.size()) - 1;
}

int World::object_count() const { return static_cast<int>(impl_->objects.size()); }
const ObjectSpec& World::object(int index) const { return impl_->object("World::object", index).spec; }
int World::object_index(const std::string& name) const {
  for (size_t i = 0; i < impl_->objects.size(); ++i)
    if (impl_->objects[i]->spec.name == name) return static_cast<int>(i);
  return -1;
}
Eigen::Isometry3d World::object_pose(int index) const {
  return to_eigen(impl_->object("World::object_pose", index).body->getWorldTransform());
}
Eigen::Vector3d World::object_velocity(int index) const {
  return to_eigen(impl_->object("World::object_velocity", index).body->getLinearVelocity());
}

void World::attach(int index, FrameId frame) {
  Impl& s = *impl_;
  Impl::Object& o = s.object("World::attach", index);
  if (!frame.valid()) throw Error("attach: object '" + o.spec.name + "': no such frame");
  detail::check_frame("World::attach", s.model, frame);
  if (o.attachment) return;
  const int body = frame.body >= 0 ? frame.body : s.model.frames[frame.frame].body;
  if (body < 0) throw Error("attach: object '" + o.spec.name + "': the frame is fixed in the world");
  // Hold the object where it is now, relative to the body's inertia frame.
  const Eigen::Isometry3d X_WC = body_pose(body) * s.X_BC[body];
  const Eigen::Isometry3d X_WO = object_pose(index);
  const Eigen::Isometry3d X_CO = X_WC.inverse() * X_WO;
  o.attachment = std::make_unique<btMultiBodyFixedConstraint>(
      s.mb_of(body), s.link(body), o.body.get(), to_bt(Eigen::Vector3d(X_CO.translation())), btVector3(0, 0, 0),
      to_bt(Eigen::Matrix3d(X_CO.linear())), btMatrix3x3::getIdentity());
  o.attachment->setMaxAppliedImpulse(kMaxImpulse);
  o.attachment->finalizeMultiDof();
  s.world->addMultiBodyConstraint(o.attachment.get());
}

void World::detach(int index) {
  Impl& s = *impl_;
  Impl::Object& o = s.object("World::detach", index);
  if (!o.attachment) return;
  s.world->removeMultiBodyConstraint(o.attachment.get());
  o.attachment.reset();
}

bool World::attached(int index) const { return impl_->object("World::attached", index).attachment != nullptr; }

int World::add_point_closure(int body_a, const Eigen::Vector3d& p_A, int body_b, const Eigen::Vector3d& p_B) {
  Impl& s = *impl_;
  const int n = static_cast<int>(s.model.bodies.size());
  if (body_a < 0 || body_a >= n || body_b < 0 || body_b >= n || body_a == body_b)
    throw Error("loop closure: needs two different bodies of the model, got " + std::to_string(body_a) + " and " +
                std::to_string(body_b) + " (the model '" + s.model.name + "' has " + std::to_string(n) +
                (n == 1 ? " body)" : " bodies)"));
  if (!p_A.allFinite() || !p_B.allFinite()) throw Error("loop closure: the pivots must be finite");
  // The part of the mismatch no motion can remove is taken off pivot B (see sim.hpp).
  const Eigen::Isometry3d X_a = body_pose(body_a), X_b = body_pose(body_b);
  const Eigen::Vector3d d_null = s.unmovable_offset(body_a, X_a * p_A, body_b, X_b * p_B);
  const Eigen::Vector3d p_B_held = p_B + X_b.linear().transpose() * d_null;
  auto con = std::make_unique<btMultiBodyPoint2Point>(s.mb_of(body_a), s.link(body_a), s.mb_of(body_b), s.link(body_b),
                                                      to_bt(Eigen::Vector3d(s.X_BC[body_a].inverse() * p_A)),
                                                      to_bt(Eigen::Vector3d(s.X_BC[body_b].inverse() * p_B_held)));
  s.add_constraint(std::move(con));
  s.point_closures.push_back({body_a, body_b, p_A, p_B_held});
  ++s.stats.closure_constraints;
  if (s.options.self_collision) s.ignore_loop(body_a, body_b);
  return static_cast<int>(s.model.closures.size() + s.point_closures.size()) - 1;
}

}  // namespace klimt::sim
