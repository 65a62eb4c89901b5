// sim::World: a Model compiled into one btMultiBody, with its colliders, coupling, loop-closure
// and limit constraints, the ground and free objects.
//
// Bullet places each link at its centre of mass with principal axes (frame C); klimt's body
// frame B sits on the joint axis. X_BC (per body) converts between them.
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
#include <Eigen/SVD>
#include <cmath>

#include "dynamics/all_coordinates.hpp"
#include "klimt/sim.hpp"
#include "model/checks.hpp"
#include "sim/constraints.hpp"
#include "sim/shapes.hpp"

namespace klimt::sim {
namespace {

// Collision groups: the robot's links, free objects, the ground.
constexpr int kRobotGroup = 1 << 6, kObjectGroup = 1 << 7, kGroundGroup = 1 << 8;
// Each tree of bodies under the world (a robot on the ground with what is mounted on it) gets a
// group bit of its own, so that the robots of a work cell collide with each other while a robot's
// own links do not (unless self_collision); trees beyond the last bit share it.
constexpr int kFirstTreeBit = 9, kTreeBits = 20;
// User index 2 of a collision object tells what it is; user index 1 which one.
constexpr int kKindLink = 1, kKindObject = 2, kKindGround = 3;
// A constraint's impulse cap: effectively unbounded, the constraints are meant to hold.
constexpr double kMaxImpulse = 1e6;

btVector3 to_bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d to_eigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btQuaternion to_bt_quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}
btMatrix3x3 to_bt(const Eigen::Matrix3d& R) {
  return btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}
btTransform to_bt(const Eigen::Isometry3d& X) {
  return btTransform(to_bt_quat(X.linear()), to_bt(Eigen::Vector3d(X.translation())));
}
Eigen::Isometry3d to_eigen(const btTransform& X) {
  const btQuaternion q = X.getRotation();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  out.translation() = to_eigen(X.getOrigin());
  return out;
}

// The independent coordinates from all of them (a floating joint's seven at once). No allocation.
void gather_q(const Model& m, const Eigen::VectorXd& q_all, Eigen::Ref<Eigen::VectorXd> q) {
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    q.segment(j.iq, j.nq) = q_all.segment(j.iq_all, j.nq);
  }
}

}  // namespace

const char* to_string(Integrator integrator) { return integrator == Integrator::Rk4 ? "rk4" : "euler"; }

Integrator parse_integrator(const std::string& text) {
  if (text == "euler") return Integrator::Euler;
  if (text == "rk4") return Integrator::Rk4;
  throw Error("simulation: unknown integrator '" + text + "' (expected euler or rk4)");
}

struct World::Impl {
  Impl(const Model& m, const WorldOptions& o)
      : model(m), options(o), data(m), ff_data(m), ff_q(m.nq), ff_a_all(m.nv_all), loss_data(m) {}

  const Model& model;
  WorldOptions options;
  Data data;  // kinematics at Bullet's state: residuals

  // RK4 and constraint rows (see rk4_step_with_constraint_forces): the probe step's workspace.
  Data ff_data;
  Eigen::VectorXd ff_q, ff_a_all;

  // Joint losses (see add_loss_torques): per coordinate of all, the damping as simulated (the
  // model's, or options.joint_damping in its place) and the armature; the workspace.
  Eigen::VectorXd damping_all, armature_all;
  bool has_losses = false;
  Data loss_data;
  Eigen::VectorXd loss_q, loss_rhs_all, loss_rhs, loss_a, loss_a_all, tau_all_applied;
  Eigen::MatrixXd loss_M, loss_BG, loss_Mr;
  Eigen::LLT<Eigen::MatrixXd> loss_llt, loss_llt_r;
  Eigen::VectorXd loss_e, loss_x;
  // Coulomb friction rows and the joints they act on (see add_loss_torques).
  std::vector<std::pair<btMultiBodyJointMotor*, int>> friction_rows;

  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  ShapeStore shapes;

  std::unique_ptr<btMultiBody> mb;
  // A floating root (body 0) is the multibody's moving base: the other bodies are Bullet links
  // one index down (offset 1), and the motors of elastic joints follow them.
  int offset = 0;
  int link(int body) const { return body - offset; }
  int motor_link(int k) const { return static_cast<int>(model.bodies.size()) - offset + k; }
  btTransform link_transform(int body) const {
    return link(body) < 0 ? mb->getBaseWorldTransform() : mb->getLink(link(body)).m_cachedWorldTransform;
  }
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<Eigen::Isometry3d> X_BC;  // inertia frame in the body frame
  std::vector<double> mass;             // as simulated
  std::vector<Eigen::Vector3d> inertia;  // principal moments, as simulated

  struct Object {
    ObjectSpec spec;
    std::unique_ptr<btDefaultMotionState> motion;
    std::unique_ptr<btRigidBody> body;
    std::unique_ptr<btMultiBodyFixedConstraint> attachment;
    Eigen::Vector3d inertia = Eigen::Vector3d::Zero();
  };
  std::vector<std::unique_ptr<Object>> objects;
  std::unique_ptr<btStaticPlaneShape> ground_shape;
  std::unique_ptr<btRigidBody> ground;

  struct PointClosure {
    int body_a, body_b;
    Eigen::Vector3d p_A, p_B;
  };
  std::vector<PointClosure> point_closures;  // added after compile (add_point_closure)

  Eigen::VectorXd q_all, v_all, tau, tau_link;  // tau, tau_link: independent
  // Elastic joints: motor k is Bullet link (bodies + k); its state and inertia.
  Eigen::VectorXd motor_q, motor_v, motor_inertia;
  double time = 0;
  long steps = 0;
  std::vector<Contact> contacts;
  Stats stats;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  std::vector<btVector3> scratch_omega, scratch_vel;

  // Caps the impulse, finalises and adds a constraint of the robot, and keeps it.
  void add_constraint(std::unique_ptr<btMultiBodyConstraint> c) {
    c->setMaxAppliedImpulse(kMaxImpulse);
    c->finalizeMultiDof();
    world->addMultiBodyConstraint(c.get());
    constraints.push_back(std::move(c));
  }

  // The object at a caller's index; klimt::Error naming `function` when there is none.
  Object& object(const char* function, int index) const {
    detail::check_index(function, "object", "objects", index, static_cast<long>(objects.size()), nullptr);
    return *objects[index];
  }

  void build_multibody();
  void add_motors(int first_link);
  void check_springs() const;
  void add_colliders();
  void add_constraints();
  void add_ground();
  void read_state();
  void set_base_state(const JointInfo& j, const double* q, const double* v);
  void read_base_state(const JointInfo& j);
  Eigen::Vector3d unmovable_offset(int body_a, const Eigen::Vector3d& pa_W, int body_b, const Eigen::Vector3d& pb_W);
  void apply_torques();
  void set_up_losses();
  void add_loss_torques();
  bool feeds_forward() const;
  void rk4_step_with_constraint_forces();
  void check_divergence();
  void collect_contacts();
  std::string collider_name(const btCollisionObject* object) const;
};

void World::Impl::build_multibody() {
  const int n = static_cast<int>(model.bodies.size());
  const int motors = static_cast<int>(model.motors.size());
  // A floating joint is simulated as the multibody's free base: on the root body, the one root.
  offset = has_floating_root(model) ? 1 : 0;
  for (const JointInfo& j : model.joints) {
    if (j.type != JointType::Floating) continue;
    if (j.body != 0)
      throw Error(model.source + ": joint '" + j.name +
                  "': a floating joint is simulated only at the root of the tree (the link every other one hangs from)");
    for (int i = 1; i < n; ++i)
      if (model.bodies[i].parent < 0)
        throw Error(model.source + ": link '" + model.bodies[i].name + "' is attached to the world beside the floating link '" +
                    model.bodies[0].name + "': a floating robot has one root");
    if (motors > 0)
      throw Error(model.source + ": joint '" + j.name + "': elastic joints on a floating robot cannot be simulated yet");
    const Body& root = model.bodies[0];
    if (!(root.mass > 0) || !(root.inertia.diagonal().array() > 0).all())
      throw Error(model.source + ": link '" + root.name + "': a floating base needs a mass and an inertia of its own (give it 'inertial'), got mass " +
                  format_number(root.mass));
  }
  // A fixed, massless base at the world origin: every root body hangs from it by its b_att; so do
  // the motors of elastic joints, after the bodies. Under a floating root the base is that body.
  mb = std::make_unique<btMultiBody>(n - offset + motors, 0.0, btVector3(0, 0, 0), /*fixedBase=*/offset == 0,
                                     /*canSleep=*/false);
  mb->setBaseWorldTransform(btTransform::getIdentity());
  X_BC.assign(n, Eigen::Isometry3d::Identity());
  mass.assign(n, 0);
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
    if (i < offset) {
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
  add_motors(motor_link(0));
  // Bullet's defaults are not physical: no damping, no speed clamp below the divergence check.
  mb->setLinearDamping(0);
  mb->setAngularDamping(0);
  mb->setMaxCoordinateVelocity(options.max_joint_velocity);
  mb->setMaxAppliedImpulse(kMaxImpulse);
  mb->setUseGyroTerm(true);
  mb->useRK4Integration(options.integrator == Integrator::Rk4);
  // Bullet checks pairs of one multibody only with self-collision on (and never parent and
  // child); the group bits of add_colliders() then say which pairs.
  int trees = 0;
  for (const Body& b : model.bodies) trees += b.parent < 0;
  mb->setHasSelfCollision(options.self_collision || trees > 1);
  mb->finalizeMultiDof();
  world->addMultiBody(mb.get());
  stats.links = n - offset + motors;
  stats.motors = motors;
}

// Each motor is a rotor on the fixed base (a slider for a prismatic joint) carrying the motor
// inertia about (along) its own axis: its kinetic energy is that of its own spin alone, as in
// Spong's model, and gravity does no work on it (the rotor's centre of mass is on its axis, the
// slider moves across gravity).
void World::Impl::add_motors(int first_link) {
  motor_inertia = Eigen::VectorXd::Zero(static_cast<int>(model.motors.size()));
  for (size_t k = 0; k < model.motors.size(); ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    const int link = first_link + static_cast<int>(k);
    const double J = j.elastic->motor_inertia;
    motor_inertia[static_cast<int>(k)] = J;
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
  }
  colliders.resize(n);
  for (int i = 0; i < n; ++i) {
    const int own = tree_bit[i];
    const int mask = kObjectGroup | (all_trees & ~own) | (options.self_collision ? own : 0) |
                     (options.ground_touches_robot ? kGroundGroup : 0);
    const Body& b = model.bodies[i];
    // Collision geometry, or the visual geometry where a link gives none.
    const std::vector<Geometry>& geometry = !model.collision[i].empty() ? model.collision[i] : model.visual[i];
    btCompoundShape* compound = shapes.compound();
    for (const Geometry& g : geometry) {
      const std::string context = model.source + ": link '" + b.name + "'";
      btCollisionShape* shape = shapes.make(g, context);
      compound->addChildShape(to_bt(X_BC[i].inverse() * g.origin.transform()), shape);
    }
    const bool has_shape = compound->getNumChildShapes() > 0;
    if (!has_shape) compound->addChildShape(btTransform::getIdentity(), shapes.placeholder());
    auto collider = std::make_unique<btMultiBodyLinkCollider>(mb.get(), link(i));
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
    auto collider = std::make_unique<btMultiBodyLinkCollider>(mb.get(), motor_link(k));
    collider->setCollisionShape(compound);
    collider->setUserIndex(n + k);
    collider->setUserIndex2(0);  // not a body of the model (it collides with nothing anyway)
    world->addCollisionObject(collider.get(), kRobotGroup, 0);
    mb->getLink(motor_link(k)).m_collider = collider.get();
    colliders.push_back(std::move(collider));
  }
  stats.colliders = static_cast<int>(colliders.size());
}

void World::Impl::add_constraints() {
  // Dependent joints: a gear for q = m x + offset, klimt's coupling row for expressions.
  for (int c = 0; c < static_cast<int>(model.couplings.size()); ++c) {
    const Coupling& cp = model.couplings[c];
    const int follower = link(model.joints[cp.joint].body);
    if (cp.linear) {
      const int leader = link(model.joints[cp.inputs[0]].body);
      auto gear = std::make_unique<btMultiBodyGearConstraint>(mb.get(), follower, mb.get(), leader, btVector3(0, 0, 0),
                                                              btVector3(0, 0, 0), btMatrix3x3::getIdentity(),
                                                              btMatrix3x3::getIdentity());
      // Bullet holds qA' + ratio qB' = 0 and qA + ratio qB = target.
      gear->setGearRatio(-cp.multiplier);
      gear->setRelativePositionTarget(cp.offset);
      gear->setErp(options.constraint_erp);
      add_constraint(std::move(gear));
      ++stats.gear_constraints;
    } else {
      auto row = std::make_unique<CouplingConstraint>(mb.get(), model, data, c, options.constraint_erp);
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
        con = std::make_unique<btMultiBodyFixedConstraint>(mb.get(), link(lc.body_b), nullptr, to_bt(Eigen::Vector3d(X_CbJ.translation())),
                                                           to_bt(Eigen::Vector3d(lc.X_AF.translation())),
                                                           to_bt(Eigen::Matrix3d(X_CbJ.linear())),
                                                           to_bt(Eigen::Matrix3d(lc.X_AF.linear())));
      else
        con = std::make_unique<btMultiBodyPoint2Point>(mb.get(), link(lc.body_b), nullptr,
                                                       to_bt(Eigen::Vector3d(X_CbJ.translation())),
                                                       to_bt(Eigen::Vector3d(lc.X_AF.translation())));
      add_constraint(std::move(con));
    } else {
      const Eigen::Isometry3d X_CaF = X_BC[lc.body_a].inverse() * lc.X_AF;
      std::unique_ptr<btMultiBodyConstraint> con;
      if (lc.fixed)
        con = std::make_unique<btMultiBodyFixedConstraint>(mb.get(), link(lc.body_a), mb.get(), link(lc.body_b),
                                                           to_bt(Eigen::Vector3d(X_CaF.translation())),
                                                           to_bt(Eigen::Vector3d(X_CbJ.translation())),
                                                           to_bt(Eigen::Matrix3d(X_CaF.linear())),
                                                           to_bt(Eigen::Matrix3d(X_CbJ.linear())));
      else
        con = std::make_unique<btMultiBodyPoint2Point>(mb.get(), link(lc.body_a), mb.get(), link(lc.body_b),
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
    auto limit = std::make_unique<JointLimitConstraint>(mb.get(), link(j.body), lower, upper);
    add_constraint(std::move(limit));
    ++stats.limit_constraints;
  }
  // Coulomb friction: a row that asks for rest, with at most the friction's impulse. It sticks the
  // joint while the other forces stay below the friction and slides it against the friction
  // otherwise, implicitly (a torque -friction sign(v) would chatter about rest).
  for (const JointInfo& j : model.joints) {
    if (!(j.friction > 0)) continue;
    auto row = std::make_unique<btMultiBodyJointMotor>(mb.get(), link(j.body), 0.0, j.friction * options.dt);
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
  loss_BG = Eigen::MatrixXd::Zero(nv_all, nv);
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
  // The robot stands on the ground: its links do not collide with it, unless asked to.
  world->addRigidBody(ground.get(), kGroundGroup, kObjectGroup | (options.ground_touches_robot ? kRobotGroup : 0));
}

World::World(const Model& model, const WorldOptions& options) : impl_(std::make_unique<Impl>(model, options)) {
  Impl& s = *impl_;
  if (!(options.dt > 0) || !std::isfinite(options.dt))
    throw Error("simulation: dt must be positive, got " + format_number(options.dt));
  if (!options.gravity.allFinite()) throw Error("simulation: gravity must be finite");
  s.world = std::make_unique<btMultiBodyDynamicsWorld>(&s.dispatcher, &s.broadphase, &s.solver, &s.config);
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
  s.add_colliders();
  s.add_constraints();
  s.set_up_losses();
  s.add_ground();
  s.q_all = Eigen::VectorXd::Zero(model.nq_all);
  s.v_all = Eigen::VectorXd::Zero(model.nv_all);
  s.tau = Eigen::VectorXd::Zero(model.nv);
  s.tau_link = Eigen::VectorXd::Zero(model.nv);
  s.motor_q = Eigen::VectorXd::Zero(static_cast<int>(model.motors.size()));
  s.motor_v = s.motor_q;
  s.scratch_omega.resize(model.bodies.size() + model.motors.size() + 1);
  s.scratch_vel.resize(model.bodies.size() + model.motors.size() + 1);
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
  s.world->removeMultiBody(s.mb.get());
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
      s.mb.get(), s.link(body), o.body.get(), to_bt(Eigen::Vector3d(X_CO.translation())), btVector3(0, 0, 0),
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
  auto con = std::make_unique<btMultiBodyPoint2Point>(s.mb.get(), s.link(body_a), s.mb.get(), s.link(body_b),
                                                      to_bt(Eigen::Vector3d(s.X_BC[body_a].inverse() * p_A)),
                                                      to_bt(Eigen::Vector3d(s.X_BC[body_b].inverse() * p_B_held)));
  s.add_constraint(std::move(con));
  s.point_closures.push_back({body_a, body_b, p_A, p_B_held});
  ++s.stats.closure_constraints;
  return static_cast<int>(s.model.closures.size() + s.point_closures.size()) - 1;
}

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
    s.mb->setJointPos(s.link(j.body), s.data.q_all[j.iq_all]);
    s.mb->setJointVel(s.link(j.body), v_all[j.iv_all]);
  }
  // Springs relaxed: each motor where its link is.
  for (size_t k = 0; k < m.motors.size(); ++k) {
    const JointInfo& j = m.joints[m.motors[k]];
    s.mb->setJointPos(s.motor_link(static_cast<int>(k)), s.data.q_all[j.iq_all]);
    s.mb->setJointVel(s.motor_link(static_cast<int>(k)), v_all[j.iv_all]);
  }
  s.mb->forwardKinematics(s.scratch_q, s.scratch_m);
  s.mb->updateCollisionObjectWorldTransforms(s.scratch_q, s.scratch_m);
  s.read_state();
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
    s.mb->setJointPos(s.motor_link(k), theta[k]);
    s.mb->setJointVel(s.motor_link(k), theta_dot[k]);
  }
  s.mb->forwardKinematics(s.scratch_q, s.scratch_m);
  s.mb->updateCollisionObjectWorldTransforms(s.scratch_q, s.scratch_m);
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
    q_all[j.iq_all] = mb->getJointPos(link(j.body));
    v_all[j.iv_all] = mb->getJointVel(link(j.body));
  }
  for (int k = 0; k < motor_q.size(); ++k) {
    motor_q[k] = mb->getJointPos(motor_link(k));
    motor_v[k] = mb->getJointVel(motor_link(k));
  }
}

// The floating root's coordinates (position, quaternion w x y z of its joint motion) and body
// twist (configuration.hpp) to Bullet's base: the pose of its inertia frame C, the velocity of its
// centre of mass and the angular velocity, both in world axes.
void World::Impl::set_base_state(const JointInfo& j, const double* q, const double* v) {
  const Body& b = model.bodies[j.body];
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
    Eigen::Matrix3d rx;
    rx << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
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
  mb->clearForcesAndTorques();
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
    mb->addJointTorque(motor_link(k), tau[j.iv] - spring);
  }
  if (has_losses) add_loss_torques();
  for (const JointInfo& j : model.joints) {
    if (j.type != JointType::Floating) {
      mb->addJointTorque(link(j.body), tau_all_applied[j.iv_all]);
      continue;
    }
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
      const Eigen::MatrixXd& G = loss_data.dqall_dq;
      loss_BG.noalias() = armature_all.asDiagonal() * G;
      loss_Mr.noalias() -= G.transpose().lazyProduct(loss_BG);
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
    loss_BG.noalias() = damping_all.asDiagonal() * G;
    loss_M.noalias() += dt * G.transpose().lazyProduct(loss_BG);  // coefficient-wise: few coordinates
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
  mb->useRK4Integration(false);
  world->stepSimulation(options.dt, 0, options.dt);
  for (const JointInfo& j : model.joints) {
    ff_a_all[j.iv_all] = (mb->getJointVel(link(j.body)) - v_all[j.iv_all]) / options.dt;
    mb->setJointPos(link(j.body), q_all[j.iq_all]);
    mb->setJointVel(link(j.body), v_all[j.iv_all]);
  }
  mb->forwardKinematics(scratch_q, scratch_m);
  mb->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  gather_q(model, q_all, ff_q);
  detail::rnea_all(model, ff_data, ff_q, v_all, ff_a_all, options.gravity);
  mb->clearForcesAndTorques();
  for (const JointInfo& j : model.joints) mb->addJointTorque(link(j.body), ff_data.tau_all[j.iv_all]);
  for (const auto& c : constraints) world->removeMultiBodyConstraint(c.get());
  mb->useRK4Integration(true);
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
    if (j.iq < 0) mb->setJointPos(link(j.body), data.q_all[j.iq_all]);
  mb->forwardKinematics(scratch_q, scratch_m);
  mb->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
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

double World::energy() const {
  Impl& s = *impl_;
  // Bullet's own link velocities (index 0 the base, then the links), in each link's frame, from
  // link caches brought up to the present joint positions first.
  s.mb->forwardKinematics(s.scratch_q, s.scratch_m);
  s.mb->compTreeLinkVelocities(s.scratch_omega.data(), s.scratch_vel.data());
  const Eigen::Vector3d g = s.options.gravity;
  double e = 0;
  for (int i = 0; i < static_cast<int>(s.model.bodies.size()); ++i) {
    const Eigen::Vector3d w = to_eigen(s.scratch_omega[s.link(i) + 1]), v = to_eigen(s.scratch_vel[s.link(i) + 1]);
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

World::Momentum World::momentum() const {
  Impl& s = *impl_;
  s.mb->forwardKinematics(s.scratch_q, s.scratch_m);
  s.mb->compTreeLinkVelocities(s.scratch_omega.data(), s.scratch_vel.data());
  Momentum out;
  double total = 0;
  const int n = static_cast<int>(s.model.bodies.size());
  for (int i = 0; i < n; ++i) {
    out.com += s.mass[i] * to_eigen(s.link_transform(i).getOrigin());
    total += s.mass[i];
  }
  if (total > 0) out.com /= total;
  for (int i = 0; i < n; ++i) {
    // Bullet's velocities are in each link's inertia frame, at its centre of mass.
    const btTransform X = s.link_transform(i);
    const Eigen::Matrix3d R = to_eigen(X).linear();
    const Eigen::Vector3d w = to_eigen(s.scratch_omega[s.link(i) + 1]), v = R * to_eigen(s.scratch_vel[s.link(i) + 1]);
    out.p += s.mass[i] * v;
    out.L += (to_eigen(X.getOrigin()) - out.com).cross(s.mass[i] * v) + R * s.inertia[i].cwiseProduct(w);
  }
  return out;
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
btMultiBody* WorldAccess::multibody(World& world) { return world.impl_->mb.get(); }

}  // namespace klimt::sim
