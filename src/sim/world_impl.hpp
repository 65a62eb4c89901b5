// The inside of sim::World (world.cpp: building the world; world_step.cpp: state, stepping and
// what is read back): shared by the two files, not part of the public API.
//
// Bullet places each link at its centre of mass with principal axes (frame C); klimt's body
// frame B sits on the joint axis. X_BC (per body) converts between them.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyFixedConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Cholesky>
#include <memory>
#include <string>
#include <vector>

#include "klimt/sim.hpp"
#include "model/checks.hpp"
#include "sim/constraints.hpp"
#include "sim/kept_pairs.hpp"
#include "sim/shapes.hpp"

namespace klimt::sim::world_detail {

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

inline btVector3 to_bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d to_eigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
inline btQuaternion to_bt_quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}
inline btMatrix3x3 to_bt(const Eigen::Matrix3d& R) {
  return btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}
inline btTransform to_bt(const Eigen::Isometry3d& X) {
  return btTransform(to_bt_quat(X.linear()), to_bt(Eigen::Vector3d(X.translation())));
}
inline Eigen::Isometry3d to_eigen(const btTransform& X) {
  const btQuaternion q = X.getRotation();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  out.translation() = to_eigen(X.getOrigin());
  return out;
}

// Bullet's multibody world that can leave out collision detection: where nothing can touch
// anything (one robot, no objects, no self-collision, the ground apart from the robot) it finds
// no pair, yet updating the colliders' bounding boxes and the broadphase cost a third of a step
// (the Panda with its hand: 7.8 -> 5.3 us). The colliders stay (constraints take their islands).
class DynamicsWorld : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;
  bool detect_collisions = true;
  void performDiscreteCollisionDetection() override {
    if (detect_collisions) btMultiBodyDynamicsWorld::performDiscreteCollisionDetection();
  }
};

// Bullet's group and mask test, and then the pairs of a robot's own links that self-collision
// leaves out (World::Impl::self_ignore, body a * bodies + body b).
struct SelfCollisionFilter : btOverlapFilterCallback {
  const std::vector<char>* ignore = nullptr;
  int bodies = 0;
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    if (!(p0->m_collisionFilterGroup & p1->m_collisionFilterMask) || !(p1->m_collisionFilterGroup & p0->m_collisionFilterMask))
      return false;
    const auto* a = static_cast<const btCollisionObject*>(p0->m_clientObject);
    const auto* b = static_cast<const btCollisionObject*>(p1->m_clientObject);
    if (a->getUserIndex2() != kKindLink || b->getUserIndex2() != kKindLink || !ignore) return true;
    return !(*ignore)[static_cast<size_t>(a->getUserIndex()) * bodies + b->getUserIndex()];
  }
};

// The independent coordinates from all of them (a floating joint's seven at once). No allocation.
inline void gather_q(const Model& m, const Eigen::VectorXd& q_all, Eigen::Ref<Eigen::VectorXd> q) {
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    q.segment(j.iq, j.nq) = q_all.segment(j.iq_all, j.nq);
  }
}

}  // namespace klimt::sim::world_detail

namespace klimt::sim {

// Only world.cpp and world_step.cpp include this header: its helpers are theirs.
using namespace world_detail;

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
  Eigen::MatrixXd loss_M, loss_Mr;
  Eigen::LLT<Eigen::MatrixXd> loss_llt, loss_llt_r;
  Eigen::VectorXd loss_e, loss_x;
  // Coulomb friction rows and the joints they act on (see add_loss_torques).
  std::vector<std::pair<btMultiBodyJointMotor*, int>> friction_rows;

  btDefaultCollisionConfiguration config;
  Dispatcher dispatcher{&config};
  std::unique_ptr<KeptPairs> kept_pairs;  // the link pairs' algorithms (gone before the dispatcher)
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  std::unique_ptr<DynamicsWorld> world;
  ShapeStore shapes;
  std::vector<char> self_ignore;  // pairs of bodies left out of self-collision (both orders)
  SelfCollisionFilter self_filter;

  // One Bullet multibody per tree of bodies under the world (a robot with what is mounted on it),
  // or per set of trees that couplings join.
  // Each has a base of its own, fixed at the world origin (its root bodies hang from it by their
  // b_att) or, for a floating root, that body itself, so any number of robots, fixed or free,
  // share a world and collide as separate multibodies.
  struct Tree {
    std::unique_ptr<btMultiBody> mb;
    int floating_root = -1;  // the body that is the moving base, or -1: a fixed base
    int roots = 0;           // bodies attached to the world (robots joined by a coupling)
    int links = 0;           // Bullet links: its bodies but a floating root, then its motors
    std::vector<btVector3> omega, vel;  // compTreeLinkVelocities' workspace (base first)
    std::vector<int> bodies;            // the model's bodies in it
    // A free tree's momentum as it must be (keep_free_momentum): known once measured.
    bool momentum_known = false;
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), L = Eigen::Vector3d::Zero();
  };
  std::vector<Tree> trees;
  int floating_trees = 0;                    // the collision group bits of the free trees
  BodyLinks where;                            // each body's tree and Bullet link
  std::vector<int> motor_tree, motor_links;  // each elastic joint's motor: its tree and link
  btMultiBody* mb_of(int body) const { return trees[where.tree[body]].mb.get(); }
  int link(int body) const { return where.link[body]; }
  btMultiBody* motor_mb(int k) const { return trees[motor_tree[k]].mb.get(); }
  int motor_link(int k) const { return motor_links[k]; }
  btTransform link_transform(int body) const {
    btMultiBody* mb = mb_of(body);
    return link(body) < 0 ? mb->getBaseWorldTransform() : mb->getLink(link(body)).m_cachedWorldTransform;
  }
  // Bullet's link transforms (and the colliders') brought up to the joint positions just set.
  void update_transforms() {
    for (Tree& t : trees) {
      t.mb->forwardKinematics(scratch_q, scratch_m);
      t.mb->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
    }
  }
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<Eigen::Isometry3d> X_BC;  // inertia frame in the body frame
  std::vector<double> mass;             // as simulated
  std::vector<int> all_bodies;          // 0 .. n-1: momentum() of them all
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
  void add_motors();
  void check_springs() const;
  void add_colliders();
  void set_up_self_collision();
  void keep_self_pairs();
  void ignore_loop(int body_a, int body_b);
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
  // Bullet's link velocities, per tree (Tree::omega, vel); omega and velocity read them by body.
  void link_velocities();
  // The momentum of some bodies from Bullet's link states (after link_velocities()), their mass,
  // and their rotational inertia about their centre of mass (world axes).
  World::Momentum momentum_of(const std::vector<int>& bodies, double& total, Eigen::Matrix3d& I_c) const;
  bool pushed_from_outside(int tree);
  void keep_free_momentum();
  Eigen::Vector3d omega(int body) const { return to_eigen(trees[where.tree[body]].omega[link(body) + 1]); }
  Eigen::Vector3d velocity(int body) const { return to_eigen(trees[where.tree[body]].vel[link(body) + 1]); }
  void collect_contacts();
  std::string collider_name(const btCollisionObject* object) const;
};

}  // namespace klimt::sim
